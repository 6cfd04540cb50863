//! The grid part of the sampled loop of [`super`] with the unit count fixed at compile time.
//!
//! Every grid signal (state, RK4 stages, reference, feed-forward, O(t), the truth) lives in a
//! fixed-size array passed by value, the plant is the [`FixedPlant`] and every short loop
//! unrolls; the controller's held signals (d̂, the command sent, w_m) are copied into arrays
//! at each sample. The controller itself ([`Controller`]) is the slice loop's, with the
//! fixed-size observer. The operations and their order are those of
//! [`super::run_slice_body`], so the results are bit-identical (`tests/fixed_instances.rs`).

use train_model::Reference;
use train_model::model::FixedPlant;

use super::{Controller, Setup, arr, outcome};
use crate::blocks::actuators::{ActuatorsParams, Drive};
use crate::blocks::disturbance::Disturbance;
use crate::metrics::trace::{TraceRecorder, TraceSample};
use crate::metrics::{DeploymentAccumulator, MetricsAccumulator};
use crate::runner::{Prepared, RunOutcome, RunSpec};

/// Reference, feed-forward and external force at one time.
#[derive(Clone, Copy)]
struct AtTime<const N: usize> {
    r: Reference,
    u_e: [f64; N],
    o: [f64; N],
}

/// One plant evaluation: dX/dt, and the absolute speeds and accelerations behind it.
struct Eval<const N: usize, const NX: usize> {
    dX: [f64; NX],
    v: [f64; N],
    dv: [f64; N],
}

/// The plant side with `N` units and `NX = 2N` states.
struct Kernel<'a, const N: usize, const NX: usize> {
    plant: FixedPlant<'a, N>,
    profile: &'a train_model::Profile,
    dist: Disturbance,
    accel: bool,
    offset: [f64; N],
    a_v: [[f64; NX]; N],
    rho: [f64; N],
    masses: [f64; N],
}

impl<const N: usize, const NX: usize> Kernel<'_, N, NX> {
    #[inline(always)]
    fn at(&self, t: f64) -> AtTime<N> {
        let r = self.profile.sample(t);
        let u_e = self.plant.feedforward(r.v, r.a, self.accel);
        let mut o = [0.0; N];
        self.dist.eval(t, &mut o);
        AtTime { r, u_e, o }
    }

    /// dX/dt at X under the force `f` (as the slice loop's `Plant::rhs`).
    #[inline(always)]
    fn rhs(&self, at: &AtTime<N>, X: &[f64; NX], f: &[f64; N]) -> Eval<N, NX> {
        let r = at.r;
        let (mut x, mut v) = ([0.0; N], [0.0; N]);
        for i in 0..N {
            x[i] = X[i] + r.x - self.offset[i];
            v[i] = X[N + i] + r.v;
        }
        let dv = self.plant.acceleration(&x, &v, f, &at.o);
        let mut dX = [0.0; NX];
        for i in 0..N {
            dX[i] = v[i] - r.v;
            dX[N + i] = dv[i] - r.a;
        }
        Eval { dX, v, dv }
    }
}

/// Runs one strategy with the sampled controller, `N` units, `NX = 2N`.
pub(in crate::runner) fn run<const N: usize, const NX: usize>(
    p: &Prepared,
    spec: &RunSpec,
    rec: Option<&mut TraceRecorder>,
) -> RunOutcome {
    #[cfg(target_arch = "x86_64")]
    if p.isa() >= crate::base::isa::Isa::Avx2 {
        // SAFETY: the CPU supports AVX (a Prepared's instruction set is one the CPU runs).
        return unsafe { run_avx::<N, NX>(p, spec, rec) };
    }
    run_body::<N, NX>(p, spec, rec)
}

/// [`run_body`] compiled with AVX (no FMA, so every operation rounds as in the SSE2 build).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn run_avx<const N: usize, const NX: usize>(
    p: &Prepared,
    spec: &RunSpec,
    rec: Option<&mut TraceRecorder>,
) -> RunOutcome {
    run_body::<N, NX>(p, spec, rec)
}

#[inline(always)]
fn run_body<const N: usize, const NX: usize>(
    p: &Prepared,
    spec: &RunSpec,
    mut rec: Option<&mut TraceRecorder>,
) -> RunOutcome {
    debug_assert_eq!(NX, 2 * N);
    let setup = Setup::new(p, spec);
    debug_assert_eq!(setup.n, N);
    let s = &p.scenario;
    let (dt, steps) = (setup.dt, setup.steps);
    let plant = setup.model.fixed::<N>().expect("N is the run's unit count");
    let mut a_v = [[0.0; NX]; N];
    for (i, row) in a_v.iter_mut().enumerate() {
        row.copy_from_slice(&setup.a_v[i * NX..(i + 1) * NX]);
    }
    let kernel = Kernel::<N, NX> {
        plant,
        profile: &p.profile,
        dist: setup.disturbance(p, spec),
        accel: s.sim.feedforward_accel,
        offset: arr(&setup.offset),
        a_v,
        rho: arr(&setup.rho),
        masses: arr(&setup.masses),
    };
    let default_actuators = ActuatorsParams::default();
    let act = s.actuators.as_ref().unwrap_or(&default_actuators);
    let mut ctl = Controller::<N, NX>::new(p, spec, &setup, act);
    let mut drive = Drive::new(act, N, dt);
    let direct = drive.is_direct();

    let mut acc = MetricsAccumulator::new(N, p.recovery);
    let mut dep = DeploymentAccumulator::new(N, p.profile.duration(), dt);
    if let Some(r) = rec.as_deref_mut() {
        r.start(spec.strategy.as_str(), N, steps as usize + 1);
    }
    let mut at0 = kernel.at(0.0);
    let mut X = [0.0; NX];
    // The controller's held signals.
    let (mut d_hat, mut u_sent, mut w_m) = ([0.0; N], [0.0; N], [0.0; N]);
    let (h2, h6) = (0.5 * dt, dt / 6.0);
    let mut diverged_at_s = None;
    // Grid steps to the next controller sample.
    let mut to_sample = 0u64;
    let mut x_last = [0.0; N];
    for j in 0..=steps {
        let t = j as f64 * dt;
        let sample = to_sample == 0;
        if sample {
            to_sample = setup.m;
            if let Some(u0) = ctl.sample(&X, at0.r, &at0.u_e, &setup.offset) {
                drive.start(u0);
            }
            d_hat = arr(&ctl.d_hat);
            u_sent = arr(&ctl.u_sent);
            w_m = arr(&ctl.w_m);
            if let Some(r) = rec.as_deref_mut() {
                r.offer_controller(t, &ctl.x_m, &ctl.v_m, &ctl.u_sent, &ctl.d_hat);
            }
        }
        to_sample -= 1;
        let (f0, fh, f1) = if direct {
            (u_sent, u_sent, u_sent)
        } else {
            drive.step(&u_sent);
            let (f0, fh, f1) = drive.forces();
            (arr(f0), arr(fh), arr(f1))
        };
        let k1 = kernel.rhs(&at0, &X, &f0);
        // The truth at t: d = M·(dṽ/dt − [A X]_v) − w_m, e = d̂ − d.
        let (mut d, mut e) = ([0.0; N], [0.0; N]);
        let mut power = 0.0;
        for i in 0..N {
            let mut ax = 0.0;
            for c in 0..NX {
                ax += kernel.a_v[i][c] * X[c];
            }
            d[i] = kernel.masses[i] * (k1.dX[N + i] - ax) - w_m[i];
            e[i] = d_hat[i] - d[i];
            power += kernel.rho[i] * f0[i] * k1.v[i];
        }
        let accel = k1.dv;
        if sample {
            let e = setup.oracle.then_some(&e[..]);
            ctl.obs.step(ctl.period, &ctl.X_m, &ctl.w_m, e);
        }
        let check: f64 = power + e.iter().sum::<f64>() + X.iter().sum::<f64>();
        if !check.is_finite() {
            diverged_at_s = Some(t);
            break;
        }
        acc.push(t, &X[..N], &X[N..], &e, power);
        dep.push(t, &X[..N], &accel, &f0, &ctl.sat);
        if j == steps {
            x_last.copy_from_slice(&X[..N]);
        }
        if let Some(rec) = rec.as_deref_mut() {
            rec.offer(
                &TraceSample {
                    t,
                    x_r: at0.r.x,
                    v_r: at0.r.v,
                    x_err: &X[..N],
                    v_err: &X[N..],
                    d: &d,
                    d_hat: &d_hat,
                    u: &f0,
                    o: &at0.o,
                    command: &u_sent,
                    f_model: ctl.f_model(),
                },
                j == steps,
            );
        }
        if j == steps {
            break;
        }
        let at_h = kernel.at(t + h2);
        let t1 = (j + 1) as f64 * dt;
        let at1 = kernel.at(t1);
        let k1 = k1.dX;
        let k2 = kernel.rhs(&at_h, &axpy(&X, h2, &k1), &fh).dX;
        let k3 = kernel.rhs(&at_h, &axpy(&X, h2, &k2), &fh).dX;
        let k4 = kernel.rhs(&at1, &axpy(&X, dt, &k3), &f1).dX;
        for c in 0..NX {
            X[c] += h6 * (k1[c] + 2.0 * (k2[c] + k3[c]) + k4[c]);
        }
        at0 = at1;
    }
    outcome(acc, &dep, &ctl.sat, &x_last, diverged_at_s)
}

#[inline(always)]
fn axpy<const NX: usize>(x: &[f64; NX], h: f64, k: &[f64; NX]) -> [f64; NX] {
    let mut out = [0.0; NX];
    for c in 0..NX {
        out[c] = x[c] + h * k[c];
    }
    out
}
