//! The reference plant of dobc's embedded check: the same closed loop, stepped the same way, on
//! the host, on each bare-metal target and in wasm, so that the estimates can be compared bit
//! for bit (`cargo xtask embedded`, docs/embedding.md).
//!
//! Two plants: the mass–spring–damper of dobc's `tests/fixed_core.rs` (m = 1, nx = 2) and a
//! chain of four masses (m = 4, nx = 8, the chain form dobc stores banded). At every sample:
//! measure `X` with a small deterministic noise, read `d̂ = estimate(X_meas)`, apply
//! `w = −d̂` (disturbance compensation), step the observer, and advance the plant by one RK4
//! step of `Ẋ = A X + B (w + d)`. The disturbance `d` steps from `d0` to `d1` half-way.
//!
//! Everything is IEEE `+ − × ÷` in a fixed order (no FMA, no libm; the noise is formed from
//! integers exactly), so every target must produce the same bits.
//!
//! The `f32` rows ([`run_f32`]) run the same loop, driven by the `f64` observer as above, with
//! an `f32` observer beside it fed the same samples rounded to `f32` (as
//! `crates/dobc/tests/f32_error.rs` does): its estimates differ from the `f64` ones by rounding
//! alone, and the run records `max |d̂_f32 − d̂_f64| / max |d|` (docs/embedding.md, section
//! "How far f32 is from f64"). Its bits must be the host's too: `f32` arithmetic is IEEE as well.
#![no_std]
#![allow(non_snake_case)]
// Index loops, as dobc writes its kernels: the order of the operations is the point.
#![allow(clippy::needless_range_loop)]

use dobc::{
    FixedDiscreteObserver, FixedMatrices, FixedObserver, ObserverError, Real, StepKind, Strategy,
};

/// The sampling period, s.
pub const DT: f64 = 1e-3;
/// Samples per run (5 s at 1 kHz).
pub const STEPS: u32 = 5000;
/// Amplitude of the measurement noise on each state: large enough that the robust strategy
/// widens its boundary layers (`g·ℓ·σ̂ > δ`), so that its estimates differ from the causal ones.
pub const NOISE: f64 = 2e-3;
/// Bound on `|d̂ − d|` over the last tenth of a run (the noise passes through `L`: about
/// `0.016` for these plants): the observer has settled on `d1` after the step of about 1 to 2.
pub const SETTLED_TOL: f64 = 0.05;

/// The three realizable strategies the check steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// [`Strategy::Tdobc`].
    Tdobc,
    /// [`Strategy::IdobcCausal`] with `c = 0.2, δ = 0.05, ℓ = 20`.
    Causal,
    /// [`Strategy::IdobcRobust`] with the causal parameters, noise gain 2 and `τ = 1 s`.
    Robust,
}

impl Kind {
    /// Every kind, in the order of the reports.
    pub const ALL: [Kind; 3] = [Kind::Tdobc, Kind::Causal, Kind::Robust];

    /// The observer strategy.
    pub fn strategy(self) -> Strategy {
        match self {
            Kind::Tdobc => Strategy::Tdobc,
            Kind::Causal => Strategy::IdobcCausal {
                c: 0.2,
                delta: 0.05,
                ell: 20.0,
            },
            Kind::Robust => Strategy::IdobcRobust {
                c: 0.2,
                delta: 0.05,
                ell: 20.0,
                noise_gain: 2.0,
                noise_tau_s: 1.0,
            },
        }
    }

    /// The kind of [`Kind::strategy`], for [`FixedDiscreteObserver::step_only`].
    pub fn step_kind(self) -> StepKind {
        match self {
            Kind::Tdobc => StepKind::Tdobc,
            Kind::Causal => StepKind::Causal,
            Kind::Robust => StepKind::Robust,
        }
    }

    /// The name in reports: `tdobc`, `causal`, `robust`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Tdobc => "tdobc",
            Kind::Causal => "causal",
            Kind::Robust => "robust",
        }
    }

    /// The kind of a report name.
    pub fn from_name(name: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// A linear plant `Ẋ = A X + B (w + d)` with the observer's gain `L` and `B⁺`, in `f64` (the
/// reference) or, for the `f32` images, rounded to `f32` ([`Plant::to`]).
#[derive(Debug, Clone)]
pub struct Plant<const M: usize, const NX: usize, T: Real = f64> {
    /// State matrix.
    pub A: [[T; NX]; NX],
    /// Input matrix (the disturbance is matched).
    pub B: [[T; M]; NX],
    /// Observer gain.
    pub L: [[T; NX]; M],
    /// A left inverse of `B`.
    pub Bplus: [[T; NX]; M],
    /// The disturbance over the first half of a run.
    pub d0: [T; M],
    /// The disturbance over the second half.
    pub d1: [T; M],
}

/// `ẋ = v, m v̇ = −k x − b v + w + d` with m = 2, k = 1, b = 3 and `L·B = 4`. A `const fn`,
/// so that an image can form its observer's matrices at compile time ([`Plant::matrices`]).
pub const fn mass_spring() -> Plant<1, 2> {
    let (m, k, b) = (2.0, 1.0, 3.0);
    Plant {
        A: [[0.0, 1.0], [-k / m, -b / m]],
        B: [[0.0], [1.0 / m]],
        L: [[0.0, 4.0 * m]],
        Bplus: [[0.0, m]],
        d0: [1.5],
        d1: [-0.75],
    }
}

/// Four masses in a chain, coupled by springs and held by a spring to a wall at each end,
/// `X = [positions, speeds]`, each with its own force; `L·B = 4 I`. A `const fn` (`while`
/// loops), as [`mass_spring`].
pub const fn chain4() -> Plant<4, 8> {
    let m = [1.0, 1.5, 2.0, 1.2];
    let (k, b, l) = (10.0, 3.0, 4.0);
    let mut A = [[0.0; 8]; 8];
    let mut B = [[0.0; 4]; 8];
    let mut L = [[0.0; 8]; 4];
    let mut Bplus = [[0.0; 8]; 4];
    let mut i = 0;
    while i < 4 {
        A[i][4 + i] = 1.0;
        A[4 + i][i] = -2.0 * k / m[i];
        if i > 0 {
            A[4 + i][i - 1] = k / m[i];
        }
        if i < 3 {
            A[4 + i][i + 1] = k / m[i];
        }
        A[4 + i][4 + i] = -b / m[i];
        B[4 + i][i] = 1.0 / m[i];
        L[i][4 + i] = l * m[i];
        Bplus[i][4 + i] = m[i];
        i += 1;
    }
    Plant {
        A,
        B,
        L,
        Bplus,
        d0: [1.5, -0.5, 0.8, 0.2],
        d1: [-0.3, 0.9, 0.1, -1.1],
    }
}

impl<const M: usize, const NX: usize> Plant<M, NX> {
    /// The observer of `kind` for this plant, with its matrices formed by
    /// [`FixedMatrices::from_plant`].
    pub fn observer(&self, kind: Kind) -> Result<FixedObserver<M, NX>, ObserverError> {
        self.observer_in(kind)
    }

    /// The same observer in `f32` ([`FixedObserver::from_f64`]: the `f64` matrices and gains
    /// rounded once).
    pub fn observer_f32(&self, kind: Kind) -> Result<FixedObserver<M, NX, f32>, ObserverError> {
        self.observer_in(kind)
    }

    /// The observer of `kind` in `T` ([`FixedObserver::from_f64`]; for `f64` that is
    /// [`FixedObserver::new`]).
    pub fn observer_in<T: Real>(
        &self,
        kind: Kind,
    ) -> Result<FixedObserver<M, NX, T>, ObserverError> {
        FixedObserver::from_f64(kind.strategy(), &self.matrices())
    }

    /// The observer's matrices ([`FixedMatrices::from_plant`], a `const fn`).
    pub const fn matrices(&self) -> FixedMatrices<M, NX> {
        FixedMatrices::from_plant(&self.A, &self.B, &self.L, &self.Bplus)
    }

    /// The plant with every entry rounded to `T` once.
    pub fn to<T: Real>(&self) -> Plant<M, NX, T> {
        Plant {
            A: self.A.map(|r| r.map(T::from_f64)),
            B: self.B.map(|r| r.map(T::from_f64)),
            L: self.L.map(|r| r.map(T::from_f64)),
            Bplus: self.Bplus.map(|r| r.map(T::from_f64)),
            d0: self.d0.map(T::from_f64),
            d1: self.d1.map(T::from_f64),
        }
    }
}

impl<const M: usize, const NX: usize, T: Real> Plant<M, NX, T> {
    /// `max_i |d_i|` over a run (both halves).
    pub fn d_max(&self) -> T {
        let mut m = T::ZERO;
        for i in 0..M {
            m = m.max(self.d0[i].abs()).max(self.d1[i].abs());
        }
        m
    }

    /// The disturbance at sample `k` of a run of `steps`.
    pub fn d(&self, k: u32, steps: u32) -> [T; M] {
        if k < steps / 2 { self.d0 } else { self.d1 }
    }

    fn f(&self, X: &[T; NX], u: &[T; M]) -> [T; NX] {
        let mut dx = [T::ZERO; NX];
        for i in 0..NX {
            let mut s = T::ZERO;
            for j in 0..NX {
                s += self.A[i][j] * X[j];
            }
            for j in 0..M {
                s += self.B[i][j] * u[j];
            }
            dx[i] = s;
        }
        dx
    }

    /// One classical RK4 step of `Ẋ = A X + B u` with `u` held.
    pub fn rk4(&self, X: &mut [T; NX], u: &[T; M], dt: T) {
        let at = |h: T, k: &[T; NX]| {
            let mut y = *X;
            for i in 0..NX {
                y[i] += h * k[i];
            }
            y
        };
        let (half, two) = (T::from_f64(0.5), T::from_f64(2.0));
        let k1 = self.f(X, u);
        let k2 = self.f(&at(half * dt, &k1), u);
        let k3 = self.f(&at(half * dt, &k2), u);
        let k4 = self.f(&at(dt, &k3), u);
        let h6 = dt / T::from_f64(6.0);
        for i in 0..NX {
            X[i] += h6 * (k1[i] + two * k2[i] + two * k3[i] + k4[i]);
        }
    }
}

/// A deterministic noise in `[−NOISE, NOISE)`: a 64-bit LCG, its top 53 bits turned into a
/// float exactly (an integer below 2⁵³, then powers of two).
#[derive(Debug, Clone)]
pub struct Noise(u64);

impl Noise {
    /// The sequence of `seed`.
    pub fn new(seed: u64) -> Self {
        Noise(seed)
    }

    /// The next value.
    pub fn sample(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (self.0 >> 11) as f64 * (1.0 / 9007199254740992.0); // [0, 1)
        (2.0 * u - 1.0) * NOISE
    }
}

/// A 64-bit FNV-1a-style hash over whole words: the fingerprint of every estimate of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BitsHash(pub u64);

impl BitsHash {
    /// The empty hash.
    pub const fn new() -> Self {
        BitsHash(0xcbf2_9ce4_8422_2325)
    }

    /// Adds the bits of each value (an `f32` as the `f64` it converts to exactly).
    pub fn add<T: Real>(&mut self, v: &[T]) {
        for x in v {
            self.0 = (self.0 ^ x.to_f64().to_bits()).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

impl Default for BitsHash {
    fn default() -> Self {
        Self::new()
    }
}

/// What a run leaves for the comparison.
#[derive(Debug, Clone)]
pub struct Outcome<const M: usize, T: Real = f64> {
    /// The hash of every estimate, in order: `estimate(X_meas)` before and `step`'s result after
    /// each sample's step.
    pub hash: BitsHash,
    /// The last estimate.
    pub d_hat: [T; M],
    /// `max |d̂ − d|` over the last tenth of the run.
    pub settled_err: f64,
    /// `f32` runs: `max |d̂_f32 − d̂_f64|` over every estimate of the run and every channel,
    /// over [`Plant::d_max`]; 0 for `f64` runs.
    pub rel_err: f64,
}

impl<const M: usize, T: Real> Outcome<M, T> {
    /// The observer settled on the disturbance ([`SETTLED_TOL`]).
    pub fn settled(&self) -> bool {
        self.settled_err < SETTLED_TOL
    }
}

/// Runs the reference loop for `steps` samples with the observer of `kind`. `step` is what
/// advances the observer (`ob.step(dt, X, w_m, None)`; a firmware wraps it to count
/// instructions). Returns the observer too, for the stack measurement that follows.
pub fn run<const M: usize, const NX: usize>(
    plant: &Plant<M, NX>,
    kind: Kind,
    steps: u32,
    mut step: impl FnMut(&mut FixedDiscreteObserver<M, NX>, f64, &[f64; NX], &[f64; M]) -> [f64; M],
) -> Result<(Outcome<M>, FixedDiscreteObserver<M, NX>), ObserverError> {
    let mut X = [0.0; NX];
    let mut ob = FixedDiscreteObserver::new(plant.observer(kind)?, &X);
    let mut noise = Noise::new(0x5eed_0000 + M as u64);
    let mut hash = BitsHash::new();
    let mut settled_err = 0.0f64;
    let mut Xm = [0.0; NX];
    for k in 0..steps {
        for i in 0..NX {
            Xm[i] = X[i] + noise.sample();
        }
        let d_hat = ob.estimate(&Xm);
        hash.add(&d_hat);
        let d = plant.d(k, steps);
        if k >= steps - steps / 10 {
            for i in 0..M {
                settled_err = settled_err.max((d_hat[i] - d[i]).abs());
            }
        }
        let mut w = [0.0; M];
        let mut u = [0.0; M];
        for i in 0..M {
            w[i] = -d_hat[i];
            u[i] = w[i] + d[i];
        }
        let next = step(&mut ob, DT, &Xm, &w);
        hash.add(&next);
        plant.rk4(&mut X, &u, DT);
    }
    let d_hat = ob.d_hat();
    Ok((
        Outcome {
            hash,
            d_hat,
            settled_err,
            rel_err: 0.0,
        },
        ob,
    ))
}

/// `worst` and `max_i |a_i − b_i|`, the larger.
fn max_diff<const M: usize>(worst: f64, a: &[f32; M], b: &[f64; M]) -> f64 {
    let mut w = worst;
    for i in 0..M {
        w = w.max((a[i] as f64 - b[i]).abs());
    }
    w
}

/// The `f32` row of `kind`: the loop of [`run`], driven by the `f64` observer, with the `f32`
/// observer ([`Plant::observer_f32`]) fed the same measurements and `w_m`, each rounded to
/// `f32`. `step` advances the `f32` observer (`ob.step(dt, X, w_m, None)`). The outcome's hash
/// and estimates are the `f32` observer's, and its `rel_err` is its distance to the `f64`
/// observer over the whole run (every `estimate` and `step` result), relative to the largest
/// `|d|`.
pub fn run_f32<const M: usize, const NX: usize>(
    plant: &Plant<M, NX>,
    kind: Kind,
    steps: u32,
    mut step: impl FnMut(&mut FixedDiscreteObserver<M, NX, f32>, f32, &[f32; NX], &[f32; M]) -> [f32; M],
) -> Result<(Outcome<M, f32>, FixedDiscreteObserver<M, NX, f32>), ObserverError> {
    let mut X = [0.0; NX];
    let mut ob = FixedDiscreteObserver::new(plant.observer(kind)?, &X);
    let mut ob32 = FixedDiscreteObserver::new(plant.observer_f32(kind)?, &[0.0f32; NX]);
    let mut noise = Noise::new(0x5eed_0000 + M as u64);
    let mut hash = BitsHash::new();
    let (mut settled_err, mut worst) = (0.0f64, 0.0f64);
    let mut Xm = [0.0; NX];
    let mut Xm32 = [0.0f32; NX];
    for k in 0..steps {
        for i in 0..NX {
            Xm[i] = X[i] + noise.sample();
            Xm32[i] = Xm[i] as f32;
        }
        let d_hat = ob.estimate(&Xm);
        let d_hat32 = ob32.estimate(&Xm32);
        hash.add(&d_hat32);
        worst = max_diff(worst, &d_hat32, &d_hat);
        let d = plant.d(k, steps);
        if k >= steps - steps / 10 {
            for i in 0..M {
                settled_err = settled_err.max((d_hat32[i] as f64 - d[i]).abs());
            }
        }
        let mut w = [0.0; M];
        let mut w32 = [0.0f32; M];
        let mut u = [0.0; M];
        for i in 0..M {
            w[i] = -d_hat[i];
            w32[i] = w[i] as f32;
            u[i] = w[i] + d[i];
        }
        let next = ob.step(DT, &Xm, &w, None);
        let next32 = step(&mut ob32, DT as f32, &Xm32, &w32);
        hash.add(&next32);
        worst = max_diff(worst, &next32, &next);
        plant.rk4(&mut X, &u, DT);
    }
    let d_hat = ob32.d_hat();
    Ok((
        Outcome {
            hash,
            d_hat,
            settled_err,
            rel_err: worst / plant.d_max(),
        },
        ob32,
    ))
}

/// The part of a report line that the host compares: `m=.. strategy=.. float=f64|f32 hash=..
/// d_hat=..,.. settled_err=.. rel_err=..`, every float as the bits of its `f64` value in
/// hexadecimal (so that no target's float formatting is involved; an `f32` converts to `f64`
/// exactly).
pub fn write_row<const M: usize, T: Real>(
    out: &mut impl core::fmt::Write,
    kind: Kind,
    o: &Outcome<M, T>,
) -> core::fmt::Result {
    write!(
        out,
        "m={} strategy={} float={} hash={:016x} d_hat=",
        M,
        kind.name(),
        T::NAME,
        o.hash.0
    )?;
    for (i, v) in o.d_hat.iter().enumerate() {
        write!(
            out,
            "{}{:016x}",
            if i == 0 { "" } else { "," },
            v.to_f64().to_bits()
        )?;
    }
    write!(
        out,
        " settled_err={:016x} rel_err={:016x}",
        o.settled_err.to_bits(),
        o.rel_err.to_bits()
    )
}
