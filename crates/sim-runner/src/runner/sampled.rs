//! The sampled digital controller: the loop as it runs on a train.
//!
//! At every controller sample t_k = k·T_s (T_s = `controller.period_s`, a whole multiple of
//! `sim.dt_s`) the controller
//! 1. measures the absolute speeds and positions through the [`Sensors`] and forms the
//!    measured error state X_m = [x_m − x_r + (i−1)S, v_m − v_r];
//! 2. reads d̂_k = P_k + L X_m from its [`dobc::DiscreteObserver`] (the type embedded users
//!    run, not a copy of it; for n = 2, 3, 4, 6 its fixed-size, allocation-free twin
//!    [`dobc::FixedDiscreteObserver`], which `dobc` tests to agree with it bit for bit);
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

use dobc::{DiscreteObserver, FixedDiscreteObserver};
use train_model::model::FixedPlant;
use train_model::{Reference, TrainModel};

use super::{Prepared, RunOutcome, RunSpec, StrategyKind};
use crate::actuators::{ActuatorsParams, Drive, Limiter};
use crate::disturbance::Disturbance;
use crate::metrics::{DeploymentAccumulator, MetricsAccumulator};
use crate::sensors::{Sensors, SensorsParams};
use crate::trace::{TraceRecorder, TraceSample};

/// A work buffer: a `Vec` for any n, or an array when the size is known at compile time (it
/// then lives on the stack and its short loops unroll).
trait Buf: AsRef<[f64]> + AsMut<[f64]> {
    fn zeros(len: usize) -> Self;
}

impl Buf for Vec<f64> {
    fn zeros(len: usize) -> Self {
        vec![0.0; len]
    }
}

impl<const K: usize> Buf for [f64; K] {
    fn zeros(len: usize) -> Self {
        debug_assert_eq!(len, K);
        [0.0; K]
    }
}

/// The controller's observer: the slice form, or the fixed-size form when n is known at
/// compile time (the same arithmetic, bit for bit). One per run, on the stack: the size
/// difference of the variants does not matter.
#[allow(clippy::large_enum_variant)]
enum Obs<const N: usize, const NX: usize> {
    Slice(DiscreteObserver),
    Fixed(FixedDiscreteObserver<N, NX>),
}

impl<const N: usize, const NX: usize> Obs<N, NX> {
    #[inline(always)]
    fn estimate(&mut self, X: &[f64], d_hat: &mut [f64]) {
        match self {
            Obs::Slice(o) => d_hat.copy_from_slice(o.estimate(X)),
            Obs::Fixed(o) => d_hat[..N].copy_from_slice(&o.estimate(&arr(X))),
        }
    }

    #[inline(always)]
    fn step(&mut self, dt: f64, X: &[f64], w_m: &[f64], e: Option<&[f64]>) {
        match self {
            Obs::Slice(o) => {
                o.step(dt, X, w_m, e);
            }
            Obs::Fixed(o) => {
                let e = e.map(arr::<N>);
                o.step(dt, &arr(X), &arr(w_m), e.as_ref());
            }
        }
    }
}

#[inline(always)]
fn arr<const K: usize>(v: &[f64]) -> [f64; K] {
    let mut a = [0.0; K];
    a.copy_from_slice(&v[..K]);
    a
}

/// Reference, feed-forward and external force at one time.
struct AtTime<B> {
    r: Reference,
    u_e: B,
    o: B,
}

/// The plant side: model, reference and disturbance, with the right-hand side of the error
/// state under a given force. `N` is the unit count when known at compile time (0: the run's
/// n), as in the continuous loop: short loops unroll and the fixed-size plant is used.
struct Plant<'a, const N: usize> {
    n: usize,
    model: &'a TrainModel,
    fixed: Option<FixedPlant<'a, N>>,
    profile: &'a train_model::Profile,
    dist: Disturbance,
    accel: bool,
    offset: Vec<f64>,
}

impl<const N: usize> Plant<'_, N> {
    #[inline(always)]
    fn at<B: Buf>(&self, t: f64, out: &mut AtTime<B>) {
        out.r = self.profile.sample(t);
        match &self.fixed {
            Some(fp) if N != 0 => {
                let u_e = fp.feedforward(out.r.v, out.r.a, self.accel);
                out.u_e.as_mut()[..N].copy_from_slice(&u_e);
            }
            _ => self
                .model
                .feedforward(out.r.v, out.r.a, self.accel, out.u_e.as_mut()),
        }
        self.dist.eval(t, out.o.as_mut());
    }

    /// dX/dt at X under the force `f`; leaves the absolute state in `abs` and its derivative
    /// in `ds`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn rhs<B: Buf>(
        &self,
        t: f64,
        at: &AtTime<B>,
        X: &[f64],
        f: &[f64],
        abs: &mut [f64],
        ds: &mut [f64],
        dX: &mut [f64],
    ) {
        let n = if N == 0 { self.n } else { N };
        let r = at.r;
        let (X, dX, f, o) = (&X[..2 * n], &mut dX[..2 * n], &f[..n], &at.o.as_ref()[..n]);
        let (abs, ds, offset) = (&mut abs[..2 * n], &mut ds[..2 * n], &self.offset[..n]);
        for i in 0..n {
            abs[i] = X[i] + r.x - offset[i];
            abs[n + i] = X[n + i] + r.v;
        }
        match &self.fixed {
            Some(fp) if N != 0 => {
                let (mut sx, mut sv, mut u, mut oo) = ([0.0; N], [0.0; N], [0.0; N], [0.0; N]);
                sx.copy_from_slice(&abs[..N]);
                sv.copy_from_slice(&abs[N..2 * N]);
                u.copy_from_slice(&f[..N]);
                oo.copy_from_slice(&o[..N]);
                let dv = fp.acceleration(&sx, &sv, &u, &oo);
                ds[..N].copy_from_slice(&sv);
                ds[N..2 * N].copy_from_slice(&dv);
            }
            _ => self.model.derivative(t, abs, f, o, ds),
        }
        for i in 0..n {
            dX[i] = ds[i] - r.v;
            dX[n + i] = ds[n + i] - r.a;
        }
    }
}

/// Runs one strategy of a prepared scenario with the sampled controller.
pub(super) fn run(p: &Prepared, spec: &RunSpec, rec: Option<&mut TraceRecorder>) -> RunOutcome {
    match p.scenario.n() {
        2 => run_n::<2, 4, [f64; 2], [f64; 4]>(p, spec, rec),
        3 => run_n::<3, 6, [f64; 3], [f64; 6]>(p, spec, rec),
        4 => run_n::<4, 8, [f64; 4], [f64; 8]>(p, spec, rec),
        6 => run_n::<6, 12, [f64; 6], [f64; 12]>(p, spec, rec),
        _ => run_n::<0, 0, Vec<f64>, Vec<f64>>(p, spec, rec),
    }
}

/// `N` units (0: any), `NX` = 2N, buffers of n (`BN`) and 2n (`BX`) numbers.
fn run_n<const N: usize, const NX: usize, BN: Buf, BX: Buf>(
    p: &Prepared,
    spec: &RunSpec,
    rec: Option<&mut TraceRecorder>,
) -> RunOutcome {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX (checked just above).
        return unsafe { run_avx::<N, NX, BN, BX>(p, spec, rec) };
    }
    run_body::<N, NX, BN, BX>(p, spec, rec)
}

/// [`run_body`] compiled with AVX (no FMA, so every operation rounds as in the SSE2 build).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn run_avx<const N: usize, const NX: usize, BN: Buf, BX: Buf>(
    p: &Prepared,
    spec: &RunSpec,
    rec: Option<&mut TraceRecorder>,
) -> RunOutcome {
    run_body::<N, NX, BN, BX>(p, spec, rec)
}

#[inline(always)]
fn run_body<const N: usize, const NX: usize, BN: Buf, BX: Buf>(
    p: &Prepared,
    spec: &RunSpec,
    mut rec: Option<&mut TraceRecorder>,
) -> RunOutcome {
    let s = &p.scenario;
    let n = if N == 0 { s.n() } else { N };
    let nx = 2 * n;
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
    let plant = Plant::<N> {
        n,
        model: &model,
        fixed: model.fixed::<N>(),
        profile: &p.profile,
        dist: Disturbance::new(&s.disturbance, n, horizon, spec.seed),
        accel: s.sim.feedforward_accel,
        offset,
    };
    let inv_rho_hat: Vec<f64> = rho_hat.iter().map(|r| 1.0 / r).collect();
    let a_v: Vec<f64> = (n..nx)
        .flat_map(|i| (0..nx).map(move |j| (i, j)))
        .map(|(i, j)| p.error_model.A[(i, j)])
        .collect();
    let K = &p.K[..];
    let oracle = spec.strategy == StrategyKind::IdobcOracle;

    let mut X_b = BX::zeros(nx);
    let observer = &p.observers[spec.strategy.index()];
    let mut obs: Obs<N, NX> = match observer.fixed::<N, NX>() {
        Some(f) if N != 0 => Obs::Fixed(FixedDiscreteObserver::new(f, &arr(X_b.as_ref()))),
        _ => Obs::Slice(DiscreteObserver::new(observer.clone(), X_b.as_ref())),
    };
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
    let knows_limits = act.controller_knows_limits.unwrap_or(true);
    let direct = drive.is_direct();

    let mut acc = MetricsAccumulator::new(n, p.recovery);
    let mut dep = DeploymentAccumulator::new(n, p.profile.duration(), dt);
    if let Some(r) = rec.as_deref_mut() {
        r.start(spec.strategy.as_str(), n, steps as usize + 1);
    }
    let new_at = || AtTime {
        r: Reference {
            x: 0.0,
            v: 0.0,
            a: 0.0,
        },
        u_e: BN::zeros(n),
        o: BN::zeros(n),
    };
    let (mut at0, mut at_h, mut at1) = (new_at(), new_at(), new_at());
    plant.at(0.0, &mut at0);
    // Controller-side signals (changed at samples only).
    let zero = || vec![0.0; n];
    let (mut x_m, mut v_m, mut X_m) = (zero(), zero(), vec![0.0; nx]);
    let (mut x_true, mut v_true) = (zero(), zero());
    let (mut d_hat, mut u, mut w_m) = (zero(), zero(), zero());
    let mut sat = vec![false; n];
    // Commands of the last d + 1 samples (ring, sample-major), after and before the limiter.
    let mut sent_ring = vec![0.0; (delay + 1) * n];
    let mut raw_ring = vec![0.0; (delay + 1) * n];
    let (mut u_sent, mut u_raw) = (zero(), zero());
    // Grid signals.
    let (mut d_b, mut e_b, mut accel_b) = (BN::zeros(n), BN::zeros(n), BN::zeros(n));
    let (mut k1_b, mut k2_b, mut k3_b, mut k4_b) =
        (BX::zeros(nx), BX::zeros(nx), BX::zeros(nx), BX::zeros(nx));
    let (mut tmp_b, mut abs_b, mut ds_b) = (BX::zeros(nx), BX::zeros(nx), BX::zeros(nx));
    let (h2, h6) = (0.5 * dt, dt / 6.0);
    let mut diverged_at_s = None;
    // Grid steps to the next controller sample, and the sample's index.
    let (mut to_sample, mut k) = (0u64, 0usize);
    let mut x_last = vec![0.0; n];
    for j in 0..=steps {
        let t = j as f64 * dt;
        let X = &mut X_b.as_mut()[..nx];
        let (d, e, accel) = (
            &mut d_b.as_mut()[..n],
            &mut e_b.as_mut()[..n],
            &mut accel_b.as_mut()[..n],
        );
        let (k1, k2, k3, k4) = (
            &mut k1_b.as_mut()[..nx],
            &mut k2_b.as_mut()[..nx],
            &mut k3_b.as_mut()[..nx],
            &mut k4_b.as_mut()[..nx],
        );
        let (tmp, abs, ds) = (
            &mut tmp_b.as_mut()[..nx],
            &mut abs_b.as_mut()[..nx],
            &mut ds_b.as_mut()[..nx],
        );
        let sample = to_sample == 0;
        if sample {
            to_sample = m;
            let r = at0.r;
            let u_e = &at0.u_e.as_ref()[..n];
            for i in 0..n {
                x_true[i] = X[i] + r.x - plant.offset[i];
                v_true[i] = X[n + i] + r.v;
            }
            sensors.measure(&x_true, &v_true, period, &mut x_m, &mut v_m);
            for i in 0..n {
                X_m[i] = x_m[i] - r.x + plant.offset[i];
                X_m[n + i] = v_m[i] - r.v;
            }
            obs.estimate(&X_m, &mut d_hat);
            for i in 0..n {
                let row = &K[i * nx..(i + 1) * nx];
                let mut kx = 0.0;
                for c in 0..nx {
                    kx += row[c] * X_m[c];
                }
                u[i] = (u_e[i] - d_hat[i]) * inv_rho_hat[i] + kx;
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
                w_m[i] = rho_hat[i] * seen[old * n + i] - u_e[i];
            }
            k += 1;
        }
        to_sample -= 1;
        let (f0, fh, f1) = if direct {
            (&u_sent[..n], &u_sent[..n], &u_sent[..n])
        } else {
            drive.step(&u_sent);
            drive.forces()
        };
        plant.rhs(t, &at0, X, f0, abs, ds, k1);
        // The truth at t: d = M·(dṽ/dt − [A X]_v) − w_m, e = d̂ − d.
        let mut power = 0.0;
        for i in 0..n {
            let row = &a_v[i * nx..(i + 1) * nx];
            let mut ax = 0.0;
            for c in 0..nx {
                ax += row[c] * X[c];
            }
            d[i] = masses[i] * (k1[n + i] - ax) - w_m[i];
            e[i] = d_hat[i] - d[i];
            power += rho[i] * f0[i] * abs[n + i];
            accel[i] = ds[n + i];
        }
        if sample {
            obs.step(period, &X_m, &w_m, oracle.then_some(&e[..]));
        }
        let check: f64 = power + e.iter().sum::<f64>() + X.iter().sum::<f64>();
        if !check.is_finite() {
            diverged_at_s = Some(t);
            break;
        }
        acc.push(t, &X[..n], &X[n..], e, power);
        dep.push(t, &X[..n], accel, f0, &sat);
        if j == steps {
            x_last.copy_from_slice(&X[..n]);
        }
        if let Some(rec) = rec.as_deref_mut() {
            rec.offer(
                &TraceSample {
                    t,
                    x_r: at0.r.x,
                    v_r: at0.r.v,
                    x_err: &X[..n],
                    v_err: &X[n..],
                    d,
                    d_hat: &d_hat,
                    u: f0,
                    o: at0.o.as_ref(),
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
        axpy(tmp, X, h2, k1);
        plant.rhs(t + h2, &at_h, tmp, fh, abs, ds, k2);
        axpy(tmp, X, h2, k2);
        plant.rhs(t + h2, &at_h, tmp, fh, abs, ds, k3);
        axpy(tmp, X, dt, k3);
        plant.rhs(t1, &at1, tmp, f1, abs, ds, k4);
        for ((x, a), (b, (c, d))) in X
            .iter_mut()
            .zip(&*k1)
            .zip(k2.iter().zip(k3.iter().zip(&*k4)))
        {
            *x += h6 * (a + 2.0 * (b + c) + d);
        }
        std::mem::swap(&mut at0, &mut at1);
    }
    let mut metrics = acc.finish();
    let (all, per) = dep.finish(&sat, &x_last);
    for (um, dm) in metrics.per_unit.iter_mut().zip(per) {
        um.deployment = Some(dm);
    }
    metrics.deployment = Some(all);
    RunOutcome {
        metrics,
        diverged_at_s,
    }
}

#[inline(always)]
fn axpy(out: &mut [f64], x: &[f64], h: f64, k: &[f64]) {
    for ((o, a), b) in out.iter_mut().zip(x).zip(k) {
        *o = a + h * b;
    }
}
