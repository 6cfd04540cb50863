//! The sampled digital controller: the loop as it runs on a train.
//!
//! At every controller sample t_k = k·T_s (T_s = `controller.period_s`, a whole multiple of
//! `sim.dt_s`) the controller
//! 1. measures the absolute speeds and positions through the [`Sensors`] and forms the
//!    measured error state X_m = [x_m − x_r + (i−1)S, v_m − v_r] (with
//!    `controller.encoder_model`, from its estimate from the count instead, [`encoder`]);
//! 2. reads d̂_k = P_k + L X_m from its [`dobc::DiscreteObserver`] (the type embedded users
//!    run, not a copy of it; for n = 2, 3, 4, 6 its fixed-size, allocation-free twin
//!    [`dobc::FixedDiscreteObserver`], which `dobc` tests to agree with it bit for bit);
//! 3. computes u = (u_e − d̂_k)/ρ̂ + K X_m (paper eq. 20) and passes it through its own
//!    [`Limiter`] (rate, traction, power, brake); with `controller.drive_model` using
//!    `"feedforward"`, u_e is replaced by the force asked of the modelled drive ahead of time
//!    ([`feedforward`]);
//! 4. sends the command; `controller.delay_samples` = d delays it by d whole samples, so the
//!    drive receives the command of sample k − d (the first command before that);
//! 5. steps the observer over [t_k, t_{k+1}] with X_m and w_m = ρ̂ ⊙ u_sent − u_e(t_k) held
//!    (the command actually sent, after the limiter and the delay, which the controller knows).
//!    With `controller.drive_model` using `"observer"`, w_m = ρ̂ ⊙ F̄ − u_e(t_k) instead, F̄
//!    the mean over the period of the force the drive is modelled to apply
//!    ([`dobc::DriveModel`], fed the command of each sample; its dead time includes the
//!    controller's delay). The oracle strategy is given the truth e = d̂_k − d(t_k) at the
//!    sample instant (d then counts what the model misses).
//!    (`actuators.controller_knows_limits = false` builds w_m from the command before the
//!    limiter instead, to show the windup that this avoids.)
//!
//! Between samples the command is held (zero-order hold) and the plant alone is integrated by
//! RK4 at `sim.dt_s`, its force coming from the [`Drive`] (dead time and lag, unknown to the
//! controller). Metrics and traces see every grid point t = j·dt, with the truth d computed
//! from the plant's acceleration there and d̂ the controller's latest estimate.
//!
//! Two loops share the controller ([`Controller`]: everything that happens at a sample) and
//! differ in the grid part: the slice loop here ([`run_slice`]) for any n, and [`lanes`], for
//! the unit counts of the dispatch's table (`runner/dispatch.rs`): unit count known at compile
//! time, every grid signal in a fixed-size array, the fixed-size plant, W runs side by side
//! (W = 1 for a single run, 4 for batched runs). Both do the same operations in the same
//! order, so they give the same bits (`tests/fixed_instances.rs` compares them for single
//! runs, `tests/batch.rs` for batched ones). The dispatch picks the loop; nothing here imports
//! the loops below it.
//!
//! Work buffers are allocated once per run; the step loop allocates nothing.

mod encoder;
mod feedforward;
pub(in crate::runner) mod lanes;
pub(crate) mod standalone;

use dobc::{DiscreteObserver, DriveModel, FixedDiscreteObserver};
use encoder::EncoderEstimate;
use feedforward::DriveFeedforward;
use train_model::{Reference, TrainModel};

use super::{Prepared, RunOutcome, RunSpec, StrategyKind};
use crate::blocks::actuators::{ActuatorsParams, Drive, Limiter};
use crate::blocks::disturbance::Disturbance;
use crate::blocks::drive_model::DriveModelParams;
use crate::blocks::sensors::{Sensors, SensorsParams};
use crate::kernel::arr;
use crate::kernel::slice::SlicePlant;
use crate::metrics::trace::{TraceRecorder, TraceSample};
use crate::metrics::{DeploymentAccumulator, MetricsAccumulator};
use crate::runner::drive_gain::DriveLaw;

/// The controller's observer: the slice form, or the fixed-size form when n is known at
/// compile time (the same arithmetic, bit for bit). One per run, on the stack: the size
/// difference of the variants does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone)]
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

/// The run's constants, common to both loops.
struct Setup<'a> {
    n: usize,
    dt: f64,
    steps: u64,
    /// Grid steps per controller sample.
    m: u64,
    /// The plant, with the run's ρ.
    plant: SlicePlant<'a>,
    rho_hat: Vec<f64>,
    oracle: bool,
}

impl<'a> Setup<'a> {
    fn new(p: &'a Prepared, spec: &RunSpec) -> Self {
        let s = &p.scenario;
        let (model, rho_hat) = p.plant_for(spec.rho.as_deref());
        Self {
            n: s.n(),
            dt: s.sim.dt_s,
            steps: p.steps,
            m: s.period_steps(),
            plant: SlicePlant::new(model, p.error_model.A.as_ref()),
            rho_hat,
            oracle: spec.strategy == StrategyKind::IdobcOracle,
        }
    }
}

/// The sampled controller: sensors, observer, control law, limiter and the delay line of its
/// commands. Its signals change at samples only; both loops read them between samples.
#[derive(Clone)]
struct Controller<'a, const N: usize, const NX: usize> {
    n: usize,
    period: f64,
    delay: usize,
    K: &'a [f64],
    rho_hat: Vec<f64>,
    inv_rho_hat: Vec<f64>,
    obs: Obs<N, NX>,
    sensors: Sensors,
    limiter: Limiter,
    knows_limits: bool,
    /// Index of the next sample.
    k: usize,
    x_true: Vec<f64>,
    v_true: Vec<f64>,
    x_m: Vec<f64>,
    v_m: Vec<f64>,
    /// The measured error state X_m, held for the observer step.
    X_m: Vec<f64>,
    d_hat: Vec<f64>,
    u: Vec<f64>,
    u_raw: Vec<f64>,
    sat: Vec<bool>,
    /// Commands of the last d + 1 samples (ring, sample-major), after and before the limiter.
    sent_ring: Vec<f64>,
    raw_ring: Vec<f64>,
    /// The command the drive receives (of sample k − d) and the observer's w_m.
    u_sent: Vec<f64>,
    w_m: Vec<f64>,
    /// Grid steps per sample and the grid step, for the sample's time t_k = (k·m)·dt (the
    /// loops' own t at that grid point).
    m: u64,
    dt: f64,
    /// `controller.drive_model` with `"feedforward"`: the feed-forward asked of the drive
    /// ahead of time, into `u_ff` (the law's u_e); None: the law uses u_e(t_k).
    ff: Option<DriveFeedforward<'a>>,
    u_ff: Vec<f64>,
    /// `controller.drive_model` with `"observer"`: the modelled drive, fed the command of each
    /// sample (its dead time includes the controller's delay); w_m is then built from the
    /// mean modelled force over the period.
    drive: Option<DriveModel>,
    /// F̂ at the latest sample (the command sent without a drive model).
    f_hat: Vec<f64>,
    /// `controller.drive_model` with `"gain"`: the predictive law, and the model of the force
    /// F̃ of the feedback part ũ of the command (fed ũ = u_lim − u_ff of each sample).
    law: Option<&'a DriveLaw>,
    fb: Option<DriveModel>,
    /// The feed-forward part u_ff = (u_e − d̂)/ρ̂ of the command, and ũ.
    u_ff_part: Vec<f64>,
    u_fb: Vec<f64>,
    /// `controller.encoder_model`: the estimate that replaces the counted positions (and,
    /// with a window, the speeds) before anything reads them.
    enc: Option<EncoderEstimate>,
}

impl<'a, const N: usize, const NX: usize> Controller<'a, N, NX> {
    /// `N` = n when the fixed-size observer is to be tried, 0 for the slice observer.
    fn new(p: &'a Prepared, spec: &RunSpec, setup: &Setup<'_>, act: &ActuatorsParams) -> Self {
        let s = &p.scenario;
        let n = setup.n;
        let nx = 2 * n;
        let delay = s
            .controller
            .as_ref()
            .map_or(0, |c| c.delay_samples as usize);
        let X0 = vec![0.0; nx];
        let observer = &p.observers[spec.strategy.index()];
        let obs = match observer.fixed::<N, NX>() {
            Some(f) if N != 0 => Obs::Fixed(FixedDiscreteObserver::new(f, &arr(&X0))),
            _ => Obs::Slice(DiscreteObserver::new(observer.clone(), &X0)),
        };
        let x0: Vec<f64> = setup.plant.offset.iter().map(|o| -o).collect();
        let default_sensors = SensorsParams::default();
        let sensors = Sensors::new(
            s.sensors.as_ref().unwrap_or(&default_sensors),
            n,
            &x0,
            spec.seed,
        );
        let zero = || vec![0.0; n];
        let period = setup.m as f64 * setup.dt;
        let drive_model: Option<&DriveModelParams> =
            s.controller.as_ref().and_then(|c| c.drive_model.as_ref());
        let ff = drive_model.filter(|d| d.uses().feedforward).map(|d| {
            let tau: Vec<f64> = (0..n).map(|i| d.tau(i)).collect();
            let lead: Vec<f64> = (0..n).map(|i| d.delay(i)).collect();
            DriveFeedforward::new(
                &p.model,
                &p.profile,
                s.sim.feedforward_accel,
                period,
                delay,
                &tau,
                &lead,
            )
        });
        Self {
            n,
            period,
            delay,
            K: &p.K,
            inv_rho_hat: setup.rho_hat.iter().map(|r| 1.0 / r).collect(),
            rho_hat: setup.rho_hat.clone(),
            obs,
            sensors,
            limiter: Limiter::new(act, n),
            knows_limits: act.controller_knows_limits.unwrap_or(true),
            k: 0,
            x_true: zero(),
            v_true: zero(),
            x_m: zero(),
            v_m: zero(),
            X_m: vec![0.0; nx],
            d_hat: zero(),
            u: zero(),
            u_raw: zero(),
            sat: vec![false; n],
            sent_ring: vec![0.0; (delay + 1) * n],
            raw_ring: vec![0.0; (delay + 1) * n],
            u_sent: zero(),
            w_m: zero(),
            m: setup.m,
            dt: setup.dt,
            ff,
            u_ff: zero(),
            drive: p.drive_observer.clone(),
            f_hat: zero(),
            law: p.drive_law.as_ref(),
            fb: p.drive_law.as_ref().map(|l| l.model.clone()),
            u_ff_part: zero(),
            u_fb: zero(),
            enc: s
                .controller
                .as_ref()
                .and_then(|c| c.encoder_model.as_ref())
                .map(|e| EncoderEstimate::new(e, n, period)),
        }
    }

    /// The sample at the grid point whose true error state is `X`, with the reference `r`
    /// and feed-forward `u_e` there: measure, estimate, control, limit, delay. Leaves d̂_k,
    /// u_sent and w_m in the fields. Returns the first command at the first sample, where the
    /// caller starts the drive (`Drive::start`), None afterwards.
    #[inline(always)]
    fn sample(&mut self, X: &[f64], r: Reference, u_e: &[f64], offset: &[f64]) -> Option<&[f64]> {
        self.measure(X, r, offset);
        self.control(r, u_e, offset)
    }

    /// The sensors' reading of the true error state `X` into `x_m`, `v_m`.
    #[inline(always)]
    fn measure(&mut self, X: &[f64], r: Reference, offset: &[f64]) {
        let n = self.n;
        for i in 0..n {
            self.x_true[i] = X[i] + r.x - offset[i];
            self.v_true[i] = X[n + i] + r.v;
        }
        self.sensors.measure(
            &self.x_true,
            &self.v_true,
            self.period,
            &mut self.x_m,
            &mut self.v_m,
        );
    }

    /// Whether the command after the estimate is the plain one, u = (u_e − d̂)/ρ̂ + K X_m,
    /// limited and delayed, with w_m from the command sent: no drive model of any use (no
    /// feed-forward, drive observer or predictive law). [`lanes::CommandLanes`] runs that part
    /// for W controllers at once.
    fn plain(&self) -> bool {
        self.ff.is_none() && self.drive.is_none() && self.law.is_none()
    }

    /// The positions and speeds the controller uses ([`used`]).
    #[inline(always)]
    fn used(&self) -> (&[f64], &[f64]) {
        used(&self.enc, &self.x_m, &self.v_m)
    }

    /// The part of [`Self::control`] before the law: the encoder model's estimate, X_m and
    /// d̂_k.
    #[inline(always)]
    fn estimate(&mut self, r: Reference, offset: &[f64]) {
        let n = self.n;
        // What the controller uses of its measurements: as measured, or its estimate from the
        // count (x_m and v_m stay the measurements, which traces and the FMU's inputs are).
        if let Some(enc) = &mut self.enc {
            enc.apply(&self.x_m, &self.v_m, offset, r.a);
        }
        let (x_m, v_m) = used(&self.enc, &self.x_m, &self.v_m);
        for i in 0..n {
            self.X_m[i] = x_m[i] - r.x + offset[i];
            self.X_m[n + i] = v_m[i] - r.v;
        }
        self.obs.estimate(&self.X_m, &mut self.d_hat);
    }

    /// The sample from the measured positions and speeds already in `x_m`, `v_m`: estimate,
    /// control, limit, delay (the part of [`Self::sample`] after the sensors, which
    /// [`standalone`] runs on measurements given from outside).
    #[inline(always)]
    fn control(&mut self, r: Reference, u_e: &[f64], offset: &[f64]) -> Option<&[f64]> {
        let n = self.n;
        let nx = 2 * n;
        let (delay, k) = (self.delay, self.k);
        self.estimate(r, offset);
        let v_m = used(&self.enc, &self.x_m, &self.v_m).1;
        let u_law: &[f64] = match &mut self.ff {
            Some(ff) => {
                ff.eval((k as u64 * self.m) as f64 * self.dt, &mut self.u_ff);
                &self.u_ff
            }
            None => u_e,
        };
        match (self.law, &self.fb) {
            (Some(law), Some(fb)) => {
                // ũ[k] = K·Φ_Δ·[X_m; F̃] + Σ_j K·Ψ_j·ũ[k−j] (the predictive law,
                // docs/synthesis.md#drive-aware); F̃ and the ũ history are at rest at k = 0.
                let nz = 3 * n;
                let f_fb = fb.force();
                for i in 0..n {
                    let row = &law.K_z[i * nz..(i + 1) * nz];
                    let mut kz = 0.0;
                    for c in 0..nx {
                        kz += row[c] * self.X_m[c];
                    }
                    for c in 0..n {
                        kz += row[nx + c] * f_fb[c];
                    }
                    self.u_fb[i] = kz;
                }
                for j in 0..law.history {
                    let past = fb.command(j);
                    let Kj = &law.K_past[j * n * n..(j + 1) * n * n];
                    for i in 0..n {
                        let row = &Kj[i * n..(i + 1) * n];
                        let mut kp = 0.0;
                        for c in 0..n {
                            kp += row[c] * past[c];
                        }
                        self.u_fb[i] += kp;
                    }
                }
                for i in 0..n {
                    self.u_ff_part[i] = (u_law[i] - self.d_hat[i]) * self.inv_rho_hat[i];
                    self.u[i] = self.u_ff_part[i] + self.u_fb[i];
                }
            }
            _ => {
                for i in 0..n {
                    let row = &self.K[i * nx..(i + 1) * nx];
                    let mut kx = 0.0;
                    for c in 0..nx {
                        kx += row[c] * self.X_m[c];
                    }
                    self.u[i] = (u_law[i] - self.d_hat[i]) * self.inv_rho_hat[i] + kx;
                }
            }
        }
        self.u_raw.copy_from_slice(&self.u);
        self.limiter
            .apply(&mut self.u, v_m, self.period, &mut self.sat);
        if let Some(fb) = &mut self.fb {
            // What the drive really gets, less the feed-forward part: the feedback part whose
            // force F̃ the law predicts (the limiter's cut counts as feedback; a controller
            // that does not know its limits believes its command unlimited).
            let seen = if self.knows_limits {
                &self.u
            } else {
                &self.u_raw
            };
            for i in 0..n {
                self.u_fb[i] = seen[i] - self.u_ff_part[i];
            }
            if k == 0 {
                fb.start(&self.u_fb);
            }
            fb.step(&self.u_fb);
        }
        let slot = k % (delay + 1);
        if k == 0 {
            for c in 0..=delay {
                self.sent_ring[c * n..(c + 1) * n].copy_from_slice(&self.u);
                self.raw_ring[c * n..(c + 1) * n].copy_from_slice(&self.u_raw);
            }
        } else {
            self.sent_ring[slot * n..(slot + 1) * n].copy_from_slice(&self.u);
            self.raw_ring[slot * n..(slot + 1) * n].copy_from_slice(&self.u_raw);
        }
        // The command of sample k − d is the oldest in the ring, the slot after k's.
        let old = (k + 1) % (delay + 1);
        self.u_sent
            .copy_from_slice(&self.sent_ring[old * n..(old + 1) * n]);
        if let Some(drive) = &mut self.drive {
            let seen = if self.knows_limits {
                &self.u
            } else {
                &self.u_raw
            };
            if k == 0 {
                drive.start(seen);
            }
            self.f_hat.copy_from_slice(drive.force());
            let mean = drive.step(seen);
            for i in 0..n {
                self.w_m[i] = self.rho_hat[i] * mean[i] - u_e[i];
            }
        } else {
            let seen = if self.knows_limits {
                &self.sent_ring
            } else {
                &self.raw_ring
            };
            for i in 0..n {
                self.w_m[i] = self.rho_hat[i] * seen[old * n + i] - u_e[i];
            }
        }
        self.k += 1;
        (k == 0).then_some(&self.u[..])
    }
}

/// The positions and speeds a controller uses: its encoder model's estimate `enc` when it has
/// one, else the measurements `x_m`, `v_m`. A function of the fields, not of the controller,
/// so that the controller's other fields stay free to be written beside its result.
#[inline(always)]
fn used<'s>(
    enc: &'s Option<EncoderEstimate>,
    x_m: &'s [f64],
    v_m: &'s [f64],
) -> (&'s [f64], &'s [f64]) {
    match enc {
        Some(enc) => (enc.x(), enc.v()),
        None => (x_m, v_m),
    }
}

impl<const N: usize, const NX: usize> Controller<'_, N, NX> {
    /// F̂ at the latest sample, for traces: empty without a drive model in the observer.
    fn f_model(&self) -> &[f64] {
        if self.drive.is_some() {
            &self.f_hat
        } else {
            &[]
        }
    }
}

/// Reference, feed-forward and external force at one time.
struct AtTime {
    r: Reference,
    u_e: Vec<f64>,
    o: Vec<f64>,
}

/// The inputs of the slice loop's plant at one time: reference, feed-forward and disturbance.
struct Inputs<'a> {
    profile: &'a train_model::Profile,
    dist: Disturbance,
    accel: bool,
}

impl Inputs<'_> {
    #[inline(always)]
    fn at(&self, model: &TrainModel, t: f64, out: &mut AtTime) {
        out.r = self.profile.sample(t);
        model.feedforward(out.r.v, out.r.a, self.accel, &mut out.u_e);
        self.dist.eval(t, &mut out.o);
    }
}

/// The slice loop, for any n (the reference of the fixed-size loop,
/// [`Prepared::run_reference`]); the dispatch (`runner/dispatch.rs`) picks it or [`lanes`].
pub(in crate::runner) fn run_slice(
    p: &Prepared,
    spec: &RunSpec,
    rec: Option<&mut TraceRecorder>,
) -> RunOutcome {
    #[cfg(target_arch = "x86_64")]
    if p.isa() >= crate::base::isa::Isa::Avx2 {
        // SAFETY: the CPU supports AVX (a Prepared's instruction set is one the CPU runs).
        return unsafe { run_slice_avx(p, spec, rec) };
    }
    run_slice_body(p, spec, rec)
}

/// [`run_slice_body`] compiled with AVX (no FMA, so every operation rounds as in the SSE2
/// build).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn run_slice_avx(p: &Prepared, spec: &RunSpec, rec: Option<&mut TraceRecorder>) -> RunOutcome {
    run_slice_body(p, spec, rec)
}

#[inline(always)]
fn run_slice_body(p: &Prepared, spec: &RunSpec, mut rec: Option<&mut TraceRecorder>) -> RunOutcome {
    let mut setup = Setup::new(p, spec);
    let s = &p.scenario;
    let (n, dt, steps) = (setup.n, setup.dt, setup.steps);
    let nx = 2 * n;
    let inputs = Inputs {
        profile: &p.profile,
        dist: p.disturbance(spec.seed),
        accel: s.sim.feedforward_accel,
    };
    let default_actuators = ActuatorsParams::default();
    let act = s.actuators.as_ref().unwrap_or(&default_actuators);
    let mut ctl = Controller::<0, 0>::new(p, spec, &setup, act);
    let mut drive = Drive::new(act, n, dt);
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
        u_e: vec![0.0; n],
        o: vec![0.0; n],
    };
    let (mut at0, mut at_h, mut at1) = (new_at(), new_at(), new_at());
    inputs.at(&setup.plant.model, 0.0, &mut at0);
    let zero = || vec![0.0; nx];
    let mut X = zero();
    // Grid signals.
    let (mut d, mut e) = (vec![0.0; n], vec![0.0; n]);
    let (mut k1, mut k2, mut k3, mut k4) = (zero(), zero(), zero(), zero());
    let mut tmp = zero();
    let (h2, h6) = (0.5 * dt, dt / 6.0);
    let mut diverged_at_s = None;
    // Grid steps to the next controller sample.
    let mut to_sample = 0u64;
    let mut x_last = vec![0.0; n];
    for j in 0..=steps {
        let t = j as f64 * dt;
        let sample = to_sample == 0;
        if sample {
            to_sample = setup.m;
            if let Some(u0) = ctl.sample(&X, at0.r, &at0.u_e, &setup.plant.offset) {
                drive.start(u0);
            }
            if let Some(r) = rec.as_deref_mut() {
                r.offer_controller(t, &ctl.x_m, &ctl.v_m, &ctl.u_sent, &ctl.d_hat);
            }
        }
        to_sample -= 1;
        let (f0, fh, f1) = if direct {
            (&ctl.u_sent[..n], &ctl.u_sent[..n], &ctl.u_sent[..n])
        } else {
            drive.step(&ctl.u_sent);
            drive.forces()
        };
        setup.plant.rhs(t, at0.r, &X, f0, &at0.o, &mut k1);
        // The truth at t: d = M·(dṽ/dt − [A X]_v) − w_m, e = d̂ − d.
        let power = setup
            .plant
            .truth(&X, &k1, f0, &ctl.w_m, &ctl.d_hat, &mut d, &mut e);
        if sample {
            // The observer steps over the period with X_m and w_m held; the oracle is given
            // the truth e at the sample.
            let e = setup.oracle.then_some(&e[..]);
            ctl.obs.step(ctl.period, &ctl.X_m, &ctl.w_m, e);
        }
        let check: f64 = power + e.iter().sum::<f64>() + X.iter().sum::<f64>();
        if !check.is_finite() {
            diverged_at_s = Some(t);
            break;
        }
        acc.push(t, &X[..n], &X[n..], &e, power);
        dep.push(t, &X[..n], &setup.plant.ds[n..], f0, &ctl.sat);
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
                    d: &d,
                    d_hat: &ctl.d_hat,
                    u: f0,
                    o: &at0.o,
                    command: &ctl.u_sent,
                    f_model: ctl.f_model(),
                },
                j == steps,
            );
        }
        if j == steps {
            break;
        }
        inputs.at(&setup.plant.model, t + h2, &mut at_h);
        let t1 = (j + 1) as f64 * dt;
        inputs.at(&setup.plant.model, t1, &mut at1);
        axpy(&mut tmp, &X, h2, &k1);
        setup.plant.rhs(t + h2, at_h.r, &tmp, fh, &at_h.o, &mut k2);
        axpy(&mut tmp, &X, h2, &k2);
        setup.plant.rhs(t + h2, at_h.r, &tmp, fh, &at_h.o, &mut k3);
        axpy(&mut tmp, &X, dt, &k3);
        setup.plant.rhs(t1, at1.r, &tmp, f1, &at1.o, &mut k4);
        for ((x, a), (b, (c, d))) in X.iter_mut().zip(&k1).zip(k2.iter().zip(k3.iter().zip(&k4))) {
            *x += h6 * (a + 2.0 * (b + c) + d);
        }
        std::mem::swap(&mut at0, &mut at1);
    }
    outcome(acc, &dep, &ctl.sat, &x_last, diverged_at_s)
}

/// The run's metrics with the deployment metrics added.
fn outcome(
    acc: MetricsAccumulator,
    dep: &DeploymentAccumulator,
    sat: &[bool],
    x_last: &[f64],
    diverged_at_s: Option<f64>,
) -> RunOutcome {
    let mut metrics = acc.finish();
    let (all, per) = dep.finish(sat, x_last);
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
