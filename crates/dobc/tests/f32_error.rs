//! The `f32` fixed-size observer against the `f64` one, fed the same samples, on the paper
//! case (n = 3) and on a 4-unit chain, for every strategy: the bound on
//! `max |d̂_f32 − d̂_f64| / max |d|` that `docs/embedding.md` (section "f32 or f64") states.
//! Also runs with `--no-default-features` (arrays only).
//!
//! The plant is the linear error model `Ẋ = A X + B w + B d` under a decentralised PD law and
//! the `f64` observer's estimate, `w = K X − d̂_f64`, integrated by RK4 between samples
//! (30 s: 30 000 samples of 1 ms, and 300 000 of 0.1 ms); `d` is the paper's additional resistance (a constant force per unit)
//! plus its sinusoidal disturbance `5·10³·sin(5 + 0.05 t)` N, switched on from 10 s to 20 s
//! (the paper's 60 s to 70 s, moved so that the run is short), and the measured X carries a
//! small deterministic noise. The `f32` observer sees the same measurements rounded to `f32`
//! and the same `w_m`; it does not drive the plant, so the two estimates differ only by
//! rounding.

use crate::common;
use common::{chain_A, chain_B, chain_L, noise, strategies, train_damping, train_mass};
use dobc::{FixedDiscreteObserver, FixedMatrices, FixedObserver, Strategy};

/// The length of every run [s].
const DURATION: f64 = 30.0;
/// Paper case, section 4: cruise speed of the trapezoid (v* of the linear model).
const V_CRUISE: f64 = 17.718;
const G: f64 = 9.8;

/// A chain of `N` units (`NX = 2N`, X = [x̃, ṽ]) as the other tests build it
/// ([`common::chain_A`]): masses, `A`, `B`, `L = 3·10⁴·[0, I]` and `B⁺ = [0, diag(m)]`.
struct Chain<const N: usize, const NX: usize> {
    mass: [f64; N],
    A: [[f64; NX]; NX],
    B: [[f64; N]; NX],
}

impl<const N: usize, const NX: usize> Chain<N, NX> {
    /// `A = [[0, I], [−κM⁻¹T, −diag(b)]]` with `T` the path Laplacian.
    fn new(mass: [f64; N], damping: [f64; N]) -> Self {
        Self {
            mass,
            A: core::array::from_fn(|i| {
                core::array::from_fn(|j| chain_A(N, i, j, |r| mass[r], |r| damping[r]))
            }),
            B: core::array::from_fn(|i| core::array::from_fn(|j| chain_B(N, i, j, |r| mass[r]))),
        }
    }

    fn matrices(&self) -> FixedMatrices<N, NX> {
        let L = core::array::from_fn(|i| core::array::from_fn(|j| chain_L(N, i, j)));
        let Bplus = core::array::from_fn(|i| {
            core::array::from_fn(|j| if j == N + i { self.mass[i] } else { 0.0 })
        });
        FixedMatrices::from_plant(&self.A, &self.B, &L, &Bplus)
    }

    /// The lumped disturbance: minus the paper's additional resistance
    /// (`d_c + d_r + d_t`, track of section 4) and, from 10 s to 20 s, minus `O(t)`.
    fn d(&self, t: f64) -> [f64; N] {
        let alpha = 2.0 * core::f64::consts::PI / 3.0;
        let theta = 0.5_f64.to_radians();
        let o = if (10.0..=20.0).contains(&t) {
            5e3 * (5.0 + 0.1 * 0.5 * t).sin()
        } else {
            0.0
        };
        core::array::from_fn(|i| {
            let mg = self.mass[i] * G;
            let fa = 10.5 * alpha * mg / 1e6 + mg * theta.sin() + 1.3e-4 * 5e3 * mg / 1e3;
            -fa - o
        })
    }

    /// `Ẋ = A X + B (w + d)`.
    fn f(&self, X: &[f64; NX], w: &[f64; N], d: &[f64; N]) -> [f64; NX] {
        core::array::from_fn(|i| {
            let mut s = 0.0;
            for j in 0..NX {
                s += self.A[i][j] * X[j];
            }
            if i >= N {
                s += self.B[i][i - N] * (w[i - N] + d[i - N]);
            }
            s
        })
    }
}

/// How the `f32` observer gets its measurement.
#[derive(Clone, Copy, Debug)]
enum Frame {
    /// The error state X formed in `f64` (or exactly, from integer encoder counts), then
    /// rounded to `f32`.
    Error,
    /// Positions and speeds carried as absolute `f32` values (the train `km` along the line at
    /// `17.7 m/s`), the reference subtracted in `f32`.
    Absolute,
}

/// The largest `|d̂_f32 − d̂_f64|` over channels and samples, over the largest `|d|`.
fn relative_error<const N: usize, const NX: usize>(
    chain: &Chain<N, NX>,
    s: Strategy,
    frame: Frame,
    dt: f64,
) -> f64 {
    let mats = chain.matrices();
    let mut X = [0.0; NX];
    let mut obs64 = FixedDiscreteObserver::new(FixedObserver::new(s, &mats).unwrap(), &X);
    let f32_obs = FixedObserver::<N, NX, f32>::from_f64(s, &mats).unwrap();
    let mut obs32 = FixedDiscreteObserver::new(f32_obs, &[0.0f32; NX]);
    let (mut worst, mut d_max) = (0.0_f64, 0.0_f64);
    for k in 0..(DURATION / dt).round() as usize {
        let t = k as f64 * dt;
        // Measurement noise: 10 µm and 10 µm/s, deterministic.
        let Xm: [f64; NX] = core::array::from_fn(|i| X[i] + 1e-5 * noise(k, i));
        let X32: [f32; NX] = match frame {
            Frame::Error => Xm.map(|x| x as f32),
            Frame::Absolute => core::array::from_fn(|i| {
                // Unit i's reference: 1 km along the line at the start, 46.6 m behind the
                // unit in front.
                let r = if i < N {
                    1000.0 + V_CRUISE * t - 46.6 * i as f64
                } else {
                    V_CRUISE
                };
                ((r + Xm[i]) as f32) - (r as f32)
            }),
        };
        let d = chain.d(t);
        let dh64 = obs64.estimate(&Xm);
        let dh32 = obs32.estimate(&X32);
        for i in 0..N {
            worst = worst.max((dh32[i] as f64 - dh64[i]).abs());
            d_max = d_max.max(d[i].abs());
        }
        let w: [f64; N] =
            core::array::from_fn(|i| -chain.mass[i] * (Xm[i] + 2.0 * Xm[N + i]) - dh64[i]);
        let e64: [f64; N] = core::array::from_fn(|i| dh64[i] - d[i]);
        let e32: [f32; N] = core::array::from_fn(|i| (dh32[i] as f64 - d[i]) as f32);
        obs64.step(dt, &Xm, &w, Some(&e64));
        obs32.step(dt as f32, &X32, &w.map(|v| v as f32), Some(&e32));
        // The plant: RK4 with w held over the sample, d at the stage times.
        let (dm, d1) = (chain.d(t + 0.5 * dt), chain.d(t + dt));
        let k1 = chain.f(&X, &w, &d);
        let k2 = chain.f(&core::array::from_fn(|i| X[i] + 0.5 * dt * k1[i]), &w, &dm);
        let k3 = chain.f(&core::array::from_fn(|i| X[i] + 0.5 * dt * k2[i]), &w, &dm);
        let k4 = chain.f(&core::array::from_fn(|i| X[i] + dt * k3[i]), &w, &d1);
        for i in 0..NX {
            X[i] += dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        assert!(
            X.iter().all(|x| x.is_finite() && x.abs() < 1.0),
            "{s:?}: X = {X:?}"
        );
    }
    worst / d_max
}

/// The paper case: n = 3, masses (9.58, 9.56, 9.58)·10⁴ kg, `b = 0.0622`, and the front
/// unit's linearised drag `2·M·c·v*/m₁` (`c = 0.00187`).
fn paper() -> Chain<3, 6> {
    let mass = [9.58e4, 9.56e4, 9.58e4];
    let total: f64 = mass.iter().sum();
    let b = 0.0622;
    Chain::new(mass, [b + 2.0 * total * 0.00187 * V_CRUISE / mass[0], b, b])
}

/// Four units: the dobc tests' train-like chain ([`common::chain_plant`]`(4)`).
fn four_units() -> Chain<4, 8> {
    Chain::new(
        core::array::from_fn(train_mass),
        core::array::from_fn(train_damping),
    )
}

/// At 1 ms: `f32` in the error frame stays within `BOUND` of `|d|` for every strategy; absolute
/// `f32` positions cost more, and much more for the strategies with a predictor (its
/// residual `B⁺X − ζ` multiplies the speeds by the masses).
fn check<const N: usize, const NX: usize>(name: &str, chain: &Chain<N, NX>) {
    const BOUND: f64 = 1e-5;
    for s in strategies() {
        let err = relative_error(chain, s, Frame::Error, 1e-3);
        let abs = relative_error(chain, s, Frame::Absolute, 1e-3);
        println!(
            "{name} {}: error frame {err:.3e}, absolute f32 positions {abs:.3e}",
            s.name()
        );
        assert!(err <= BOUND, "{name} {}: {err:e} > {BOUND:e}", s.name());
        let factor = if s.has_predictor() { 100.0 } else { 2.0 };
        assert!(
            abs > factor * err,
            "{name} {}: {abs:e} vs {err:e}",
            s.name()
        );
    }
}

#[test]
fn f32_error_on_the_paper_case() {
    check("paper n = 3", &paper());
}

#[test]
fn f32_error_on_a_four_unit_chain() {
    check("chain n = 4", &four_units());
}

/// At 0.1 ms the same runs lose more to `f32`: each sample rounds the update of `P = d̂ − L X ≈ d`
/// to half an ulp of `|d|`, and the slow observer (`L·B ≈ 0.31 s⁻¹`) sums ten times as many
/// roundings over its time constant. Documented, and bounded here.
#[test]
fn f32_error_grows_with_the_sample_rate() {
    const BOUND: f64 = 2e-4;
    let chain = paper();
    for s in strategies() {
        let fast = relative_error(&chain, s, Frame::Error, 1e-4);
        let slow = relative_error(&chain, s, Frame::Error, 1e-3);
        println!(
            "paper n = 3 {}: 0.1 ms {fast:.3e}, 1 ms {slow:.3e}",
            s.name()
        );
        assert!(fast <= BOUND, "{}: {fast:e} > {BOUND:e}", s.name());
        assert!(fast > 3.0 * slow, "{}: {fast:e} vs {slow:e}", s.name());
    }
}
