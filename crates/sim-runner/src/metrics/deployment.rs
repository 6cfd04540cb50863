//! Metrics of a deployed controller (sampled controller, sensors, actuators): stopping error,
//! time in saturation, jerk and control effort, overall and per unit.
//!
//! Reported only by runs with a `controller`, `sensors` or `actuators` block (absent
//! otherwise, so the reports of the ideal loop keep their keys). On the grid t_k = k·dt:
//! - `stop_error_m`: x̃_i at t = T (the grid sample nearest to T); `stop_error_end_m` the same
//!   at the end of the run when the run lasts past T. Overall: unit 1's (the berth mark refers
//!   to the front). ATO's usual tolerance is ±0.30 m ([`ATO_TOLERANCE_M`]).
//! - `saturated_s`: total length of the grid intervals [t_k, t_{k+1}) over which the
//!   controller's limiter changed the command of the unit; overall, of any unit.
//! - `jerk_mps3`: RMS and max |·| of (a_i(t_k) − a_i(t_{k−1}))/dt, a_i = v̇_i the unit's
//!   acceleration right after t_k (so a zero-order-hold step of the command shows as one jerk
//!   spike unless an actuator lag smooths it); overall: unit 1's.
//! - `effort_rms_n`: RMS of the force command the drives apply (after limits, lag and dead
//!   time, before ρ) over the samples; overall, over all units and samples.

pub(crate) mod lanes;

use serde::{Deserialize, Serialize};

/// ATO's usual stopping tolerance at the berth mark \[m\].
pub const ATO_TOLERANCE_M: f64 = 0.30;

/// RMS and maximum of |jerk| \[m/s³\].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JerkStats {
    /// Root mean square.
    pub rms: f64,
    /// Maximum absolute value.
    pub max: f64,
}

/// The deployment metrics of one unit or (overall) of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Deployment {
    /// Position error at T \[m\].
    pub stop_error_m: f64,
    /// Position error at the end of the run when it lasts past T \[m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_error_end_m: Option<f64>,
    /// Time the limiter was active \[s\].
    pub saturated_s: f64,
    /// Jerk statistics.
    pub jerk_mps3: JerkStats,
    /// RMS of the applied force command \[N\].
    pub effort_rms_n: f64,
}

#[derive(Clone, Copy, Debug, Default)]
struct Unit {
    stop: f64,
    sat_s: f64,
    a_prev: f64,
    j2: f64,
    j_max: f64,
    f2: f64,
}

/// Streaming accumulator of [`Deployment`] (no allocation after `new`).
#[derive(Clone, Debug)]
pub struct DeploymentAccumulator {
    units: Vec<Unit>,
    t_stop: f64,
    dt: f64,
    inv_dt: f64,
    samples: u64,
    any_sat_s: f64,
    stop_seen: bool,
    t_last: f64,
}

impl DeploymentAccumulator {
    /// For `n` units, a target arrival time `t_stop` = T and the grid step `dt`.
    pub fn new(n: usize, t_stop: f64, dt: f64) -> Self {
        Self {
            units: vec![Unit::default(); n],
            t_stop,
            dt,
            inv_dt: 1.0 / dt,
            samples: 0,
            any_sat_s: 0.0,
            stop_seen: false,
            t_last: f64::NAN,
        }
    }

    /// The sample at grid time `t`: position errors, accelerations v̇, applied forces, and
    /// whether each unit's command is saturated over [t, t + dt).
    #[inline(always)]
    pub fn push(
        &mut self,
        t: f64,
        x_err: &[f64],
        accel: &[f64],
        force: &[f64],
        saturated: &[bool],
    ) {
        let n = self.units.len();
        let units = &mut self.units[..n];
        let (x_err, accel, force, saturated) =
            (&x_err[..n], &accel[..n], &force[..n], &saturated[..n]);
        // The first sample has no jerk: its "previous" acceleration is itself.
        let first = self.samples == 0;
        let mut any = false;
        for i in 0..n {
            let u = &mut units[i];
            let a_prev = if first { accel[i] } else { u.a_prev };
            let j = (accel[i] - a_prev) * self.inv_dt;
            u.j2 += j * j;
            u.j_max = u.j_max.max(j.abs());
            u.a_prev = accel[i];
            u.f2 += force[i] * force[i];
            if saturated[i] {
                u.sat_s += self.dt;
                any = true;
            }
        }
        if !self.stop_seen && t >= self.t_stop - 0.5 * self.dt {
            for (u, &x) in units.iter_mut().zip(x_err) {
                u.stop = x;
            }
            self.stop_seen = true;
        }
        if any {
            self.any_sat_s += self.dt;
        }
        self.samples += 1;
        self.t_last = t;
    }

    /// The last sample's interval does not extend the run: its saturation is not counted.
    fn unit(&self, u: &Unit, last_sat: bool, x_end: f64) -> Deployment {
        let s = self.samples as f64;
        let past = self.t_last > self.t_stop + 0.5 * self.dt;
        Deployment {
            stop_error_m: if self.stop_seen { u.stop } else { f64::NAN },
            stop_error_end_m: past.then_some(x_end),
            saturated_s: u.sat_s - if last_sat { self.dt } else { 0.0 },
            jerk_mps3: JerkStats {
                rms: (u.j2 / (s - 1.0).max(1.0)).sqrt(),
                max: u.j_max,
            },
            effort_rms_n: (u.f2 / s).sqrt(),
        }
    }

    /// Overall and per-unit metrics. `last_saturated`: the saturation flags of the last sample
    /// pushed (its interval lies past the run's end and is taken back out); `x_end`: the
    /// position errors of the last sample.
    pub fn finish(&self, last_saturated: &[bool], x_end: &[f64]) -> (Deployment, Vec<Deployment>) {
        let per: Vec<Deployment> = self
            .units
            .iter()
            .zip(last_saturated)
            .zip(x_end)
            .map(|((u, &l), &x)| self.unit(u, l, x))
            .collect();
        let any_last = last_saturated.iter().any(|&b| b);
        let n = self.units.len() as f64;
        let s = self.samples as f64;
        let mut all = per[0].clone();
        all.saturated_s = self.any_sat_s - if any_last { self.dt } else { 0.0 };
        all.effort_rms_n = (self.units.iter().map(|u| u.f2).sum::<f64>() / (s * n)).sqrt();
        (all, per)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed() {
        let mut a = DeploymentAccumulator::new(2, 2.0, 1.0);
        // t, x̃, a, F, saturated
        a.push(0.0, &[0.0, 0.0], &[0.0, 0.0], &[3.0, 0.0], &[true, false]);
        a.push(1.0, &[0.1, 0.2], &[2.0, 0.0], &[4.0, 0.0], &[false, true]);
        a.push(2.0, &[-0.2, 0.3], &[1.0, 0.0], &[0.0, 0.0], &[true, false]);
        let (all, per) = a.finish(&[true, false], &[-0.2, 0.3]);
        assert_eq!(all.stop_error_m, -0.2);
        assert_eq!(per[1].stop_error_m, 0.3);
        assert_eq!(all.stop_error_end_m, None);
        // Jerks of unit 1: 2, −1.
        assert!((all.jerk_mps3.rms - (2.5f64).sqrt()).abs() < 1e-15);
        assert_eq!(all.jerk_mps3.max, 2.0);
        assert_eq!(per[0].saturated_s, 1.0);
        assert_eq!(per[1].saturated_s, 1.0);
        assert_eq!(all.saturated_s, 2.0);
        assert!((per[0].effort_rms_n - (25.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((all.effort_rms_n - (25.0f64 / 6.0).sqrt()).abs() < 1e-15);
    }
}
