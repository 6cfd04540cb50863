//! The grid part of the sampled loop of [`super`] with the unit count fixed at compile time,
//! for W runs at once, one per SIMD lane: W = 4 for the batched runs of `runner/batch`
//! (`docs/performance.md#batched-sampled`), W = 1 for a single run ([`run_one`], which also
//! records traces).
//!
//! The grid part, which costs the most (four plant evaluations per step, the disturbance, the
//! truth d and e, the metrics), runs on component-major lanes (`X[c][l]` = state `c` of lane
//! `l`) in fixed-size arrays passed by value: the reference and the feed-forward once per time
//! for every lane, each matrix entry applied to all lanes, the disturbance per lane through the
//! scalar code (the batched continuous loop's [`PlantLanes`]). At a controller sample each lane
//! has its own [`Controller`] (sensors with their own noise streams, encoder model, observer),
//! the very code of the slice loop, which measures and estimates; a plain controller's command
//! (law, limiter, delay line, w_m) is then computed for every lane at once ([`CommandLanes`]),
//! and the observers' RK4 step over the period runs on the lanes for W = 4 on AVX2
//! ([`step_observers_avx`]: every lane's state in one register per component, each lane the
//! bits of its own step; not for the robust strategy, whose noise measurement is each
//! run's). The drives and the deployment metrics, which work at every grid step, run on
//! lanes too ([`DriveLanes`], [`DeploymentLanes`]). Each lane performs the operations of
//! [`super::run_slice`] in the same order (no fused multiply-add, no reassociation), which
//! makes it bit-identical to the slice run (`tests/fixed_instances.rs`, `tests/batch.rs`).
//!
//! A lane whose sample turns non-finite stops at the step where the slice run stops: its
//! metrics, deployment metrics and saturation flags are taken then. From that step on, and for
//! the padding lanes of a partial batch from the start, a lane is idle: its state is held at
//! X = 0 under zero force, and its controller and drive are no longer stepped.

mod command;

use super::{Controller, Obs, Setup, outcome};
use crate::blocks::actuators::lanes::DriveLanes;
use crate::blocks::actuators::{ActuatorsParams, Drive};
use crate::blocks::disturbance::Disturbance;
use crate::kernel::dim::Fixed;
use crate::metrics::MetricsAccumulator;
use crate::metrics::deployment::DeploymentAccumulator;
use crate::metrics::deployment::lanes::DeploymentLanes;
use crate::metrics::lanes::MetricsLanes;
use crate::metrics::trace::{TraceRecorder, TraceSample};
use crate::runner::batch::{PlantLanes, bad_sample};
use crate::runner::{Prepared, RunOutcome, RunSpec};
use command::CommandLanes;
#[cfg(target_arch = "x86_64")]
use dobc::{F64x4, StepKind};

/// One run's controller, and what it leaves when it stops.
struct Lane<'a, const N: usize, const NX: usize> {
    ctl: Controller<'a, N, NX>,
    /// The metrics, deployment metrics and time at which the run diverged.
    diverged: Option<(MetricsAccumulator, DeploymentAccumulator, f64)>,
    x_last: [f64; N],
}

/// Lane `l` of the first K component-major rows.
#[inline(always)]
fn column<const K: usize, const W: usize>(rows: &[[f64; W]], l: usize) -> [f64; K] {
    std::array::from_fn(|c| rows[c][l])
}

#[inline(always)]
fn set_column<const K: usize, const W: usize>(rows: &mut [[f64; W]; K], l: usize, v: &[f64]) {
    for c in 0..K {
        rows[c][l] = v[c];
    }
}

#[inline(always)]
fn axpy<const NX: usize, const W: usize>(
    x: &[[f64; W]; NX],
    h: f64,
    k: &[[f64; W]; NX],
) -> [[f64; W]; NX] {
    let mut out = [[0.0; W]; NX];
    for c in 0..NX {
        for l in 0..W {
            out[c][l] = x[c][l] + h * k[c][l];
        }
    }
    out
}

/// Steps the observers of every live lane at a sample on four-run AVX registers
/// ([`dobc::FixedObserver::step_lanes`]: each lane the bits of its own `step`), when the plant
/// runs on them (W = 4, AVX2) and every live lane has the fixed observer of one design (every
/// spec of a batch has the same strategy); false, with nothing stepped, otherwise (and for the
/// robust strategy, whose noise measurement is each run's own), for the caller to step each
/// lane itself. The oracle is given the truth `e`. A lane that no longer runs, or a
/// padding lane, computes on zeros, and its observer is left alone.
#[inline(always)]
fn step_observers_avx<const N: usize, const NX: usize, const W: usize>(
    plant: &PlantLanes<'_, N, NX, W>,
    lanes: &mut [Lane<'_, N, NX>],
    live: &[bool; W],
    e: &[[f64; W]; N],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if let Some(avx) = plant.avx {
        let Some(first) = (0..lanes.len()).find(|&l| live[l]) else {
            return false;
        };
        let Obs::Fixed(o) = &lanes[first].ctl.obs else {
            return false;
        };
        let (obs, dt) = (o.observer(), lanes[first].ctl.period);
        let kind = StepKind::of(&obs.strategy());
        if kind == StepKind::Robust {
            return false;
        }
        let (mut P, mut zeta) = ([[0.0; 4]; N], [[0.0; 4]; N]);
        let (mut X, mut w_m, mut e4) = ([[0.0; 4]; NX], [[0.0; 4]; N], [[0.0; 4]; N]);
        for (l, lane) in lanes.iter().enumerate() {
            if !live[l] {
                continue;
            }
            let Obs::Fixed(o) = &lane.ctl.obs else {
                return false;
            };
            for i in 0..N {
                (P[i][l], zeta[i][l]) = (o.p()[i], o.zeta()[i]);
                (w_m[i][l], e4[i][l]) = (lane.ctl.w_m[i], e[i][l]);
            }
            for c in 0..NX {
                X[c][l] = lane.ctl.X_m[c];
            }
        }
        let four = |a: &[[f64; 4]; N]| -> [F64x4; N] { std::array::from_fn(|i| avx.load(&a[i])) };
        let (mut P4, mut zeta4) = (four(&P), four(&zeta));
        let X4: [F64x4; NX] = std::array::from_fn(|c| avx.load(&X[c]));
        let e4 = four(&e4);
        let e4 = (kind == StepKind::Oracle).then_some(&e4);
        let stepped = obs.step_lanes(kind, dt, &mut P4, &mut zeta4, &X4, &four(&w_m), e4);
        debug_assert!(stepped);
        let (P, zeta) = (P4.map(F64x4::store), zeta4.map(F64x4::store));
        for (l, lane) in lanes.iter_mut().enumerate() {
            if !live[l] {
                continue;
            }
            let ctl = &mut lane.ctl;
            let Obs::Fixed(o) = &mut ctl.obs else {
                unreachable!("every live lane was checked above");
            };
            let (p, z): ([f64; N], [f64; N]) = (
                std::array::from_fn(|i| P[i][l]),
                std::array::from_fn(|i| zeta[i][l]),
            );
            o.set_state(&p, &z, &super::arr(&ctl.X_m));
        }
        return true;
    }
    let _ = (plant, lanes, live, e);
    false
}

/// Runs one strategy with the sampled controller, `N` units, `NX = 2N`: the instance W = 1.
pub(in crate::runner) fn run_one<const N: usize, const NX: usize>(
    p: &Prepared,
    spec: &RunSpec,
    rec: Option<&mut TraceRecorder>,
) -> RunOutcome {
    let dist = [p.disturbance(spec.seed)];
    let specs = std::slice::from_ref(spec);
    #[cfg(target_arch = "x86_64")]
    if p.isa() >= crate::base::isa::Isa::Avx2 {
        // SAFETY: the CPU supports AVX (a Prepared's instruction set is one the CPU runs).
        return unsafe { run_one_avx::<N, NX>(p, specs, &dist, rec) };
    }
    run::<N, NX, 1>(p, specs, &dist, rec).remove(0)
}

/// [`run_one`] compiled with AVX (no FMA, so every operation rounds as in the SSE2 build).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn run_one_avx<const N: usize, const NX: usize>(
    p: &Prepared,
    specs: &[RunSpec],
    dist: &[Disturbance],
    rec: Option<&mut TraceRecorder>,
) -> RunOutcome {
    run::<N, NX, 1>(p, specs, dist, rec).remove(0)
}

/// Runs `specs` (1 ≤ len ≤ W, one strategy and one ρ override) with the sampled controller,
/// `N` units, `NX = 2N`; `dists` holds one disturbance per lane. Outcome k equals the scalar
/// sampled run of `specs[k]` bit for bit. `rec` (W = 1 only) records the traces.
#[inline(always)]
pub(in crate::runner) fn run<const N: usize, const NX: usize, const W: usize>(
    p: &Prepared,
    specs: &[RunSpec],
    dists: &[Disturbance],
    mut rec: Option<&mut TraceRecorder>,
) -> Vec<RunOutcome> {
    debug_assert_eq!(NX, 2 * N);
    debug_assert!(!specs.is_empty() && specs.len() <= W && dists.len() == W);
    debug_assert!(rec.is_none() || W == 1);
    // Every spec of a batch has the same strategy and ρ override, so one setup serves all.
    let setup = Setup::new(p, &specs[0]);
    let s = &p.scenario;
    let (dt, steps) = (setup.dt, setup.steps);
    let fixed = setup
        .plant
        .model
        .fixed::<N>()
        .expect("N is the run's unit count");
    let plant = PlantLanes::<N, NX, W>::new(p, &setup.plant, fixed, dists);
    let default_actuators = ActuatorsParams::default();
    let act = s.actuators.as_ref().unwrap_or(&default_actuators);
    let mut lanes: Vec<Lane<'_, N, NX>> = specs
        .iter()
        .map(|spec| Lane {
            ctl: Controller::<N, NX>::new(p, spec, &setup, act),
            diverged: None,
            x_last: [0.0; N],
        })
        .collect();
    // Every lane's controller has the design of the first.
    let mut command = CommandLanes::<N, NX, W>::new(&lanes[0].ctl);
    let period = lanes[0].ctl.period;
    let drive = Drive::new(act, N, dt);
    let direct = drive.is_direct();
    let mut drives = DriveLanes::<N, W>::new(&drive).expect("N is the run's unit count");
    let mut dep = DeploymentLanes::<Fixed<N>, W>::new(Fixed, p.profile.duration(), dt);
    // Lanes that still run (padding lanes never do).
    let mut live: [bool; W] = std::array::from_fn(|l| l < specs.len());
    let mut live_count = specs.len();

    let mut acc = MetricsLanes::<Fixed<N>, W>::new(Fixed, p.recovery);
    if let Some(r) = rec.as_deref_mut() {
        r.start(specs[0].strategy.as_str(), N, steps as usize + 1);
    }
    let mut at0 = plant.at(0.0);
    let mut X = [[0.0; W]; NX];
    // The controllers' held signals.
    let (mut d_hat, mut u_sent, mut w_m) = ([[0.0; W]; N], [[0.0; W]; N], [[0.0; W]; N]);
    let mut sat = [[false; W]; N];
    let (h2, h6) = (0.5 * dt, dt / 6.0);
    let mut to_sample = 0u64;
    for j in 0..=steps {
        let t = j as f64 * dt;
        let sample = to_sample == 0;
        if sample {
            to_sample = setup.m;
            // Each lane measures and estimates with its own controller, which also computes
            // its command when it models its drive; a plain controller's command is then one
            // computation for every lane.
            let (mut X_m, mut v_m) = ([[0.0; W]; NX], [[0.0; W]; N]);
            for (l, lane) in lanes.iter_mut().enumerate() {
                if !live[l] {
                    continue;
                }
                let ctl = &mut lane.ctl;
                let X_l: [f64; NX] = column(&X, l);
                if command.is_some() {
                    ctl.measure(&X_l, at0.r, &setup.plant.offset);
                    ctl.estimate(at0.r, &setup.plant.offset);
                    set_column(&mut X_m, l, &ctl.X_m);
                    set_column(&mut v_m, l, ctl.used().1);
                } else if let Some(u0) = ctl.sample(&X_l, at0.r, &at0.u_e, &setup.plant.offset) {
                    drives.start(l, u0);
                }
                set_column(&mut d_hat, l, &ctl.d_hat);
            }
            if let Some(cmd) = &mut command {
                let first = cmd.first();
                let out = cmd.command(&X_m, &d_hat, &v_m, &at0.u_e, period);
                (u_sent, w_m, sat) = (out.u_sent, out.w_m, out.sat);
                for (l, lane) in lanes.iter_mut().enumerate() {
                    if !live[l] {
                        for rows in [&mut u_sent, &mut w_m] {
                            set_column(rows, l, &[0.0; N]);
                        }
                        continue;
                    }
                    if first {
                        drives.start(l, &column::<N, W>(&out.u, l));
                    }
                    let ctl = &mut lane.ctl;
                    ctl.u_sent.copy_from_slice(&column::<N, W>(&u_sent, l));
                    ctl.w_m.copy_from_slice(&column::<N, W>(&w_m, l));
                    for i in 0..N {
                        ctl.sat[i] = sat[i][l];
                    }
                    ctl.k += 1;
                }
            } else {
                for (l, lane) in lanes.iter().enumerate().filter(|&(l, _)| live[l]) {
                    set_column(&mut u_sent, l, &lane.ctl.u_sent);
                    set_column(&mut w_m, l, &lane.ctl.w_m);
                    for i in 0..N {
                        sat[i][l] = lane.ctl.sat[i];
                    }
                }
            }
            if let Some(r) = rec.as_deref_mut().filter(|_| live[0]) {
                let ctl = &lanes[0].ctl;
                r.offer_controller(t, &ctl.x_m, &ctl.v_m, &ctl.u_sent, &ctl.d_hat);
            }
        }
        to_sample -= 1;
        let (mut f0, mut fh, mut f1) = if direct {
            (u_sent, u_sent, u_sent)
        } else {
            drives.step(&u_sent);
            let (a, b, c) = drives.forces();
            (*a, *b, *c)
        };
        if !direct && live_count < W {
            for l in (0..W).filter(|&l| !live[l]) {
                for rows in [&mut f0, &mut fh, &mut f1] {
                    set_column(rows, l, &[0.0; N]);
                }
            }
        }
        let k1 = plant.eval(&at0, &X, &f0);
        let (d, e, power) = plant.truth(&X, &k1, &f0, &w_m, &d_hat);
        if sample && !step_observers_avx(&plant, &mut lanes, &live, &e) {
            for (l, lane) in lanes.iter_mut().enumerate() {
                if !live[l] {
                    continue;
                }
                let ctl = &mut lane.ctl;
                let e_l: [f64; N] = column(&e, l);
                let e_l = setup.oracle.then_some(&e_l[..]);
                ctl.obs.step(ctl.period, &ctl.X_m, &ctl.w_m, e_l);
            }
        }
        let bad = bad_sample(&e, &power, &X);
        for l in 0..specs.len() {
            if bad[l] && live[l] {
                // The scalar loop stops before this sample is recorded.
                lanes[l].diverged = Some((acc.lane(l), dep.lane(l), t));
                live[l] = false;
                live_count -= 1;
                for rows in [&mut d_hat, &mut u_sent, &mut w_m, &mut f0, &mut fh, &mut f1] {
                    set_column(rows, l, &[0.0; N]);
                }
            }
        }
        if live_count == 0 {
            break;
        }
        acc.push(t, &X[..N], &X[N..], &e, &power);
        dep.push(t, &X[..N], &k1.dv, &f0, &sat);
        if let Some(rec) = rec.as_deref_mut() {
            let ctl = &lanes[0].ctl;
            let X: [f64; NX] = column(&X, 0);
            rec.offer(
                &TraceSample {
                    t,
                    x_r: at0.r.x,
                    v_r: at0.r.v,
                    x_err: &X[..N],
                    v_err: &X[N..],
                    d: &column::<N, W>(&d, 0),
                    d_hat: &ctl.d_hat,
                    u: &column::<N, W>(&f0, 0),
                    o: &column::<N, W>(&at0.o, 0),
                    command: &ctl.u_sent,
                    f_model: ctl.f_model(),
                },
                j == steps,
            );
        }
        if j == steps {
            for (l, lane) in lanes.iter_mut().enumerate() {
                lane.x_last = column(&X, l);
            }
            break;
        }
        let at_h = plant.at(t + h2);
        let t1 = (j + 1) as f64 * dt;
        let at1 = plant.at(t1);
        let k1 = k1.dX;
        let k2 = plant.eval(&at_h, &axpy(&X, h2, &k1), &fh).dX;
        let k3 = plant.eval(&at_h, &axpy(&X, h2, &k2), &fh).dX;
        let k4 = plant.eval(&at1, &axpy(&X, dt, &k3), &f1).dX;
        for c in 0..NX {
            for l in 0..W {
                X[c][l] += h6 * (k1[c][l] + 2.0 * (k2[c][l] + k3[c][l]) + k4[c][l]);
            }
        }
        if live_count < W {
            for l in 0..W {
                if !live[l] {
                    set_column(&mut X, l, &[0.0; NX]);
                }
            }
        }
        at0 = at1;
    }
    lanes
        .into_iter()
        .enumerate()
        .map(|(l, lane)| {
            let (m, d, diverged_at_s) = match lane.diverged {
                Some((m, d, t)) => (m, d, Some(t)),
                None => (acc.lane(l), dep.lane(l), None),
            };
            outcome(m, &d, &lane.ctl.sat, &lane.x_last, diverged_at_s)
        })
        .collect()
}
