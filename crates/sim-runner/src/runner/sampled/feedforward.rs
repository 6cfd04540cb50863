//! Feed-forward through the modelled drive (`controller.drive_model` with `"feedforward"`,
//! `docs/deployment.md#feedforward`).
//!
//! The command of sample k reaches the drive's lag D_i = d·T_s + L̂_i later (the controller's
//! `delay_samples` d, then the modelled dead time L̂_i) and is held there for one period. For
//! the lag τ̂·Ḟ = c − F, held input c over a period gives F(t + T_s) = a·F(t) + (1 − a)·c with
//! a = e^{−T_s/τ̂}. Asking for
//!
//! c_k = (u_e(t_k + D + T_s) − a·u_e(t_k + D)) / (1 − a)
//!
//! makes F = u_e at t_k + D + T_s whenever F = u_e at t_k + D: the drive then applies the
//! feed-forward u_e on time, at every sample, and not only after the feedback has seen the
//! error. This is the exact zero-order-hold inverse of the lag; for T_s → 0 it tends to the
//! continuous inverse u_e + τ̂·u̇_e, evaluated at t_k + D + T_s/2 (the hold's half-sample lag).

use train_model::{Profile, TrainModel};

/// The feed-forward of a sampled controller that models its drive.
#[derive(Clone)]
pub(super) struct DriveFeedforward<'a> {
    model: &'a TrainModel,
    profile: &'a Profile,
    accel: bool,
    period: f64,
    /// D_i = d·T_s + L̂_i \[s\].
    lead: Vec<f64>,
    /// a_i = e^{−T_s/τ̂_i}.
    a: Vec<f64>,
    /// 1/(1 − a_i).
    gain: Vec<f64>,
    /// Every unit has the same lead: two feed-forward evaluations per sample instead of 2n.
    uniform: bool,
    now: Vec<f64>,
    next: Vec<f64>,
}

impl<'a> DriveFeedforward<'a> {
    /// For units with modelled lags `tau` and dead times `delay` \[s\], a controller of period
    /// `period` with `delay_samples` samples of its own delay.
    pub(super) fn new(
        model: &'a TrainModel,
        profile: &'a Profile,
        accel: bool,
        period: f64,
        delay_samples: usize,
        tau: &[f64],
        delay: &[f64],
    ) -> Self {
        let n = tau.len();
        let lead: Vec<f64> = delay
            .iter()
            .map(|l| delay_samples as f64 * period + l)
            .collect();
        let a: Vec<f64> = tau.iter().map(|t| (-period / t).exp()).collect();
        Self {
            model,
            profile,
            accel,
            period,
            uniform: lead.iter().all(|&l| l == lead[0]),
            lead,
            gain: a.iter().map(|a| 1.0 / (1.0 - a)).collect(),
            a,
            now: vec![0.0; n],
            next: vec![0.0; n],
        }
    }

    fn u_e(&self, t: f64, out: &mut [f64]) {
        let r = self.profile.sample(t);
        self.model.feedforward(r.v, r.a, self.accel, out);
    }

    /// The feed-forward c of the sample at `t` into `out` (allocation-free).
    #[inline]
    pub(super) fn eval(&mut self, t: f64, out: &mut [f64]) {
        let n = self.a.len();
        let (mut now, mut next) = (
            std::mem::take(&mut self.now),
            std::mem::take(&mut self.next),
        );
        if self.uniform {
            let t0 = t + self.lead[0];
            self.u_e(t0, &mut now);
            self.u_e(t0 + self.period, &mut next);
            for i in 0..n {
                out[i] = (next[i] - self.a[i] * now[i]) * self.gain[i];
            }
        } else {
            for i in 0..n {
                let t0 = t + self.lead[i];
                self.u_e(t0, &mut now);
                let u0 = now[i];
                self.u_e(t0 + self.period, &mut now);
                out[i] = (now[i] - self.a[i] * u0) * self.gain[i];
            }
        }
        (self.now, self.next) = (now, next);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::scenario::Scenario;

    /// Through the exact lag, the asked force arrives as u_e at every sample D later (the
    /// paper case's three units and profile).
    #[test]
    fn the_lag_delivers_u_e_on_time() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.json");
        let s = Scenario::load(std::path::Path::new(path)).expect("scenarios/paper.json");
        let p = crate::runner::prepare(&s).expect("the paper case prepares");
        let (model, profile) = (&p.model, &p.profile);
        let (period, tau) = (0.02, [0.3, 0.3, 0.5]);
        let delay = [0.1, 0.1, 0.04];
        let mut ff = DriveFeedforward::new(model, profile, true, period, 1, &tau, &delay);
        let mut c = [0.0; 3];
        let mut f = [0.0; 3];
        let mut u = [0.0; 3];
        for i in 0..3 {
            let lead = period + delay[i];
            let mut u0 = [0.0; 3];
            ff.u_e(lead, &mut u0);
            f[i] = u0[i];
        }
        for k in 0..2000 {
            let t = k as f64 * period;
            ff.eval(t, &mut c);
            for i in 0..3 {
                let a = (-period / tau[i]).exp();
                f[i] = a * f[i] + (1.0 - a) * c[i];
                ff.u_e(t + period + delay[i] + period, &mut u);
                assert!(
                    (f[i] - u[i]).abs() < 1e-6 * u[i].abs().max(1.0),
                    "k {k}, unit {i}"
                );
            }
        }
    }
}
