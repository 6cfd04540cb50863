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
#![no_std]
#![allow(non_snake_case)]
// Index loops, as dobc writes its kernels: the order of the operations is the point.
#![allow(clippy::needless_range_loop)]

use dobc::{FixedDiscreteObserver, FixedMatrices, FixedObserver, ObserverError, Strategy};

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

/// A linear plant `Ẋ = A X + B (w + d)` with the observer's gain `L` and `B⁺`.
#[derive(Debug, Clone)]
pub struct Plant<const M: usize, const NX: usize> {
    /// State matrix.
    pub A: [[f64; NX]; NX],
    /// Input matrix (the disturbance is matched).
    pub B: [[f64; M]; NX],
    /// Observer gain.
    pub L: [[f64; NX]; M],
    /// A left inverse of `B`.
    pub Bplus: [[f64; NX]; M],
    /// The disturbance over the first half of a run.
    pub d0: [f64; M],
    /// The disturbance over the second half.
    pub d1: [f64; M],
}

/// `ẋ = v, m v̇ = −k x − b v + w + d` with m = 2, k = 1, b = 3 and `L·B = 4`.
pub fn mass_spring() -> Plant<1, 2> {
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
/// `X = [positions, speeds]`, each with its own force; `L·B = 4 I`.
pub fn chain4() -> Plant<4, 8> {
    let m = [1.0, 1.5, 2.0, 1.2];
    let (k, b, l) = (10.0, 3.0, 4.0);
    let mut A = [[0.0; 8]; 8];
    let mut B = [[0.0; 4]; 8];
    let mut L = [[0.0; 8]; 4];
    let mut Bplus = [[0.0; 8]; 4];
    for i in 0..4 {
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
        let mats = FixedMatrices::from_plant(&self.A, &self.B, &self.L, &self.Bplus);
        FixedObserver::new(kind.strategy(), &mats)
    }

    /// The disturbance at sample `k` of a run of `steps`.
    pub fn d(&self, k: u32, steps: u32) -> [f64; M] {
        if k < steps / 2 { self.d0 } else { self.d1 }
    }

    fn f(&self, X: &[f64; NX], u: &[f64; M]) -> [f64; NX] {
        let mut dx = [0.0; NX];
        for i in 0..NX {
            let mut s = 0.0;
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
    pub fn rk4(&self, X: &mut [f64; NX], u: &[f64; M], dt: f64) {
        let at = |h: f64, k: &[f64; NX]| {
            let mut y = *X;
            for i in 0..NX {
                y[i] += h * k[i];
            }
            y
        };
        let k1 = self.f(X, u);
        let k2 = self.f(&at(0.5 * dt, &k1), u);
        let k3 = self.f(&at(0.5 * dt, &k2), u);
        let k4 = self.f(&at(dt, &k3), u);
        for i in 0..NX {
            X[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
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

    /// Adds the bits of each value.
    pub fn add(&mut self, v: &[f64]) {
        for x in v {
            self.0 = (self.0 ^ x.to_bits()).wrapping_mul(0x0000_0100_0000_01b3);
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
pub struct Outcome<const M: usize> {
    /// The hash of every estimate, in order: `estimate(X_meas)` before and `step`'s result after
    /// each sample's step.
    pub hash: BitsHash,
    /// The last estimate.
    pub d_hat: [f64; M],
    /// `max |d̂ − d|` over the last tenth of the run.
    pub settled_err: f64,
}

impl<const M: usize> Outcome<M> {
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
        },
        ob,
    ))
}

/// The part of a report line that the host compares: `m=.. strategy=.. float=f64 hash=..
/// d_hat=..,.. settled_err=..`, every float as its bits in hexadecimal (so that no target's
/// float formatting is involved).
pub fn write_row<const M: usize>(
    out: &mut impl core::fmt::Write,
    kind: Kind,
    o: &Outcome<M>,
) -> core::fmt::Result {
    write!(
        out,
        "m={} strategy={} float=f64 hash={:016x} d_hat=",
        M,
        kind.name(),
        o.hash.0
    )?;
    for (i, v) in o.d_hat.iter().enumerate() {
        write!(out, "{}{:016x}", if i == 0 { "" } else { "," }, v.to_bits())?;
    }
    write!(out, " settled_err={:016x}", o.settled_err.to_bits())
}
