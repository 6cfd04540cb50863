//! The sampled digital controller: the loop as it runs on a train.
//!
//! At every controller sample t_k = k·T_s (T_s = `controller.period_s`, a whole multiple of
//! `sim.dt_s`) the controller
//! 1. measures the absolute speeds and positions through the [`Sensors`] and forms the
//!    measured error state X_m = [x_m − x_r + (i−1)S, v_m − v_r];
//! 2. reads d̂_k = P_k + L X_m from its [`dobc::DiscreteObserver`] (the type embedded users
//!    run, not a copy of it);
//! 3. computes u = (u_e − d̂_k)/ρ̂ + K X_m (paper eq. 20) and passes it through its own
//!    [`Limiter`] (rate, traction, power, brake);
//! 4. sends the command; `controller.delay_samples` = d delays it by d whole samples, so the
//!    drive receives the command of sample k − d (the first command before that);
//! 5. steps the observer over [t_k, t_{k+1}] with X_m and w_m = ρ̂ ⊙ u_sent − u_e(t_k) held
//!    (the command actually sent, after the limiter and the delay, which the controller knows).
//!    The oracle strategy is given the truth e = d̂_k − d(t_k) at the sample instant.
//!    (`actuators.controller_knows_limits = false` builds w_m from the command before the
//!    limiter instead, to show the windup that this avoids.)
//!
//! Between samples the command is held (zero-order hold) and the plant alone is integrated by
//! RK4 at `sim.dt_s`, its force coming from the [`Drive`] (dead time and lag, unknown to the
//! controller). Metrics and traces see every grid point t = j·dt, with the truth d computed
//! from the plant's acceleration there and d̂ the controller's latest estimate.
//!
//! Work buffers are allocated once per run; the step loop allocates nothing.

use std::borrow::Cow;

use dobc::DiscreteObserver;
use train_model::{Reference, TrainModel};

use super::{Prepared, RunOutcome, RunSpec, StrategyKind};
use crate::actuators::{ActuatorsParams, Drive, Limiter};
use crate::disturbance::Disturbance;
use crate::metrics::{DeploymentAccumulator, MetricsAccumulator};
use crate::sensors::{Sensors, SensorsParams};
use crate::trace::{TraceRecorder, TraceSample};

/// Reference, feed-forward and external force at one time.
struct AtTime {
    r: Reference,
    u_e: Vec<f64>,
    o: Vec<f64>,
}

/// The plant side: model, reference and disturbance, with the right-hand side of the error
/// state under a given force.
struct Plant<'a> {
    n: usize,
    model: Cow<'a, TrainModel>,
    profile: &'a train_model::Profile,
    dist: Disturbance,
    accel: bool,
    offset: Vec<f64>,
    abs: Vec<f64>,
    ds: Vec<f64>,
}

impl Plant<'_> {
    fn at(&self, t: f64, out: &mut AtTime) {
        out.r = self.profile.sample(t);
        self.model
            .feedforward(out.r.v, out.r.a, self.accel, &mut out.u_e);
        self.dist.eval(t, &mut out.o);
    }

    /// dX/dt at X under the force `f`; leaves the absolute state in `abs`.
    #[inline]
    fn rhs(&mut self, t: f64, at: &AtTime, X: &[f64], f: &[f64], dX: &mut [f64]) {
        let n = self.n;
        let r = at.r;
        for i in 0..n {
            self.abs[i] = X[i] + r.x - self.offset[i];
            self.abs[n + i] = X[n + i] + r.v;
        }
        self.model.derivative(t, &self.abs, f, &at.o, &mut self.ds);
        for i in 0..n {
            dX[i] = self.ds[i] - r.v;
            dX[n + i] = self.ds[n + i] - r.a;
        }
    }
}

/// Runs one strategy of a prepared scenario with the sampled controller.
pub(super) fn run(p: &Prepared, spec: &RunSpec, mut rec: Option<&mut TraceRecorder>) -> RunOutcome {
    let s = &p.scenario;
    let n = s.n();
    let dt = s.sim.dt_s;
    let steps = p.steps;
    let m = s.period_steps();
    let period = m as f64 * dt;
    let delay = s
        .controller
        .as_ref()
        .map_or(0, |c| c.delay_samples as usize);
    let (model, rho_hat) = match &spec.rho {
        Some(rho) => (
            Cow::Owned(TrainModel::new(&s.train, &s.track, rho).expect("validated rho")),
            super::rho_hat_of(s, rho),
        ),
        None => (Cow::Borrowed(&p.model), p.rho_hat.clone()),
    };
    let rho = model.rho().to_vec();
    let masses = model.masses().to_vec();
    let offset: Vec<f64> = (0..n).map(|i| i as f64 * model.spacing()).collect();
    let x0: Vec<f64> = offset.iter().map(|o| -o).collect();
    let horizon = steps as f64 * dt;
    let mut plant = Plant {
        n,
        model,
        profile: &p.profile,
        dist: Disturbance::new(&s.disturbance, n, horizon, spec.seed),
        accel: s.sim.feedforward_accel,
        offset,
        abs: vec![0.0; 2 * n],
        ds: vec![0.0; 2 * n],
    };
    let inv_rho_hat: Vec<f64> = rho_hat.iter().map(|r| 1.0 / r).collect();
    let a_v: Vec<f64> = (n..2 * n)
        .flat_map(|i| (0..2 * n).map(move |j| (i, j)))
        .map(|(i, j)| p.error_model.A[(i, j)])
        .collect();
    let K = &p.K[..];
    let oracle = spec.strategy == StrategyKind::IdobcOracle;

    let mut X = vec![0.0; 2 * n];
    let mut obs = DiscreteObserver::new(p.observers[spec.strategy.index()].clone(), &X);
    let default_sensors = SensorsParams::default();
    let mut sensors = Sensors::new(
        s.sensors.as_ref().unwrap_or(&default_sensors),
        n,
        &x0,
        spec.seed,
    );
    let default_actuators = ActuatorsParams::default();
    let act = s.actuators.as_ref().unwrap_or(&default_actuators);
    let mut limiter = Limiter::new(act, n);
    let mut drive = Drive::new(act, n, dt);

    let mut acc = MetricsAccumulator::new(n, p.recovery);
    let mut dep = DeploymentAccumulator::new(n, p.profile.duration(), dt);
    if let Some(r) = rec.as_deref_mut() {
        r.start(spec.strategy.as_str(), n, steps as usize + 1);
    }
    let zero = || vec![0.0; n];
    let new_at = || AtTime {
        r: Reference {
            x: 0.0,
            v: 0.0,
            a: 0.0,
        },
        u_e: vec![0.0; n],
        o: vec![0.0; n],
    };
    let (mut at0, mut at_h, mut at1) = (new_at(), new_at(), new_at());
    plant.at(0.0, &mut at0);
    let (mut x_m, mut v_m, mut X_m) = (zero(), zero(), vec![0.0; 2 * n]);
    let (mut x_true, mut v_true) = (zero(), zero());
    let (mut d_hat, mut u, mut w_m, mut d, mut e) = (zero(), zero(), zero(), zero(), zero());
    let mut sat = vec![false; n];
    // Commands of the last d + 1 samples (ring, sample-major).
    let mut sent_ring = vec![0.0; (delay + 1) * n];
    let mut raw_ring = vec![0.0; (delay + 1) * n];
    let (mut u_sent, mut u_raw) = (zero(), zero());
    let knows_limits = act.controller_knows_limits.unwrap_or(true);
    let (mut k1, mut k2, mut k3, mut k4) = (
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
    );
    let mut tmp = vec![0.0; 2 * n];
    let mut accel = zero();
    let (h2, h6) = (0.5 * dt, dt / 6.0);
    let mut diverged_at_s = None;
    for j in 0..=steps {
        let t = j as f64 * dt;
        let sample = j % m == 0;
        if sample {
            let k = (j / m) as usize;
            let r = at0.r;
            for i in 0..n {
                x_true[i] = X[i] + r.x - plant.offset[i];
                v_true[i] = X[n + i] + r.v;
            }
            sensors.measure(&x_true, &v_true, period, &mut x_m, &mut v_m);
            for i in 0..n {
                X_m[i] = x_m[i] - r.x + plant.offset[i];
                X_m[n + i] = v_m[i] - r.v;
            }
            d_hat.copy_from_slice(obs.estimate(&X_m));
            for i in 0..n {
                let row = &K[i * 2 * n..(i + 1) * 2 * n];
                let mut kx = 0.0;
                for c in 0..2 * n {
                    kx += row[c] * X_m[c];
                }
                u[i] = (at0.u_e[i] - d_hat[i]) * inv_rho_hat[i] + kx;
            }
            u_raw.copy_from_slice(&u);
            limiter.apply(&mut u, &v_m, period, &mut sat);
            let slot = k % (delay + 1);
            if k == 0 {
                for c in 0..=delay {
                    sent_ring[c * n..(c + 1) * n].copy_from_slice(&u);
                    raw_ring[c * n..(c + 1) * n].copy_from_slice(&u_raw);
                }
                drive.start(&u);
            } else {
                sent_ring[slot * n..(slot + 1) * n].copy_from_slice(&u);
                raw_ring[slot * n..(slot + 1) * n].copy_from_slice(&u_raw);
            }
            // The command of sample k − d is the oldest in the ring, the slot after k's.
            let old = (k + 1) % (delay + 1);
            u_sent.copy_from_slice(&sent_ring[old * n..(old + 1) * n]);
            let seen = if knows_limits { &sent_ring } else { &raw_ring };
            for i in 0..n {
                w_m[i] = rho_hat[i] * seen[old * n + i] - at0.u_e[i];
            }
        }
        drive.step(&u_sent);
        let (f0, fh, f1) = drive.forces();
        plant.rhs(t, &at0, &X, f0, &mut k1);
        // The truth at t: d = M·(dṽ/dt − [A X]_v) − w_m, e = d̂ − d.
        let mut power = 0.0;
        for i in 0..n {
            let row = &a_v[i * 2 * n..(i + 1) * 2 * n];
            let mut ax = 0.0;
            for c in 0..2 * n {
                ax += row[c] * X[c];
            }
            d[i] = masses[i] * (k1[n + i] - ax) - w_m[i];
            e[i] = d_hat[i] - d[i];
            power += rho[i] * f0[i] * plant.abs[n + i];
            accel[i] = plant.ds[n + i];
        }
        if sample {
            obs.step(period, &X_m, &w_m, oracle.then_some(&e[..]));
        }
        let check: f64 = power + e.iter().sum::<f64>() + X.iter().sum::<f64>();
        if !check.is_finite() {
            diverged_at_s = Some(t);
            break;
        }
        acc.push(t, &X[..n], &X[n..], &e, power);
        dep.push(t, &X[..n], &accel, f0, &sat);
        if let Some(rec) = rec.as_deref_mut() {
            rec.offer(
                &TraceSample {
                    t,
                    x_r: at0.r.x,
                    v_r: at0.r.v,
                    x_err: &X[..n],
                    v_err: &X[n..],
                    d: &d,
                    d_hat: &d_hat,
                    u: f0,
                    o: &at0.o,
                },
                j == steps,
            );
        }
        if j == steps {
            break;
        }
        plant.at(t + h2, &mut at_h);
        let t1 = (j + 1) as f64 * dt;
        plant.at(t1, &mut at1);
        for c in 0..2 * n {
            tmp[c] = X[c] + h2 * k1[c];
        }
        plant.rhs(t + h2, &at_h, &tmp, fh, &mut k2);
        for c in 0..2 * n {
            tmp[c] = X[c] + h2 * k2[c];
        }
        plant.rhs(t + h2, &at_h, &tmp, fh, &mut k3);
        for c in 0..2 * n {
            tmp[c] = X[c] + dt * k3[c];
        }
        plant.rhs(t1, &at1, &tmp, f1, &mut k4);
        for c in 0..2 * n {
            X[c] += h6 * (k1[c] + 2.0 * (k2[c] + k3[c]) + k4[c]);
        }
        std::mem::swap(&mut at0, &mut at1);
    }
    let mut metrics = acc.finish();
    let (all, per) = dep.finish(&sat);
    for (um, dm) in metrics.per_unit.iter_mut().zip(per) {
        um.deployment = Some(dm);
    }
    metrics.deployment = Some(all);
    RunOutcome {
        metrics,
        diverged_at_s,
    }
}
