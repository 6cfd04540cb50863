//! The causal strategy carries `ζ = B⁺X̂ ∈ ℝ^m` instead of the full predictor `X̂ ∈ ℝ^nx`.
//! Reference: the full-predictor formula (`docs/observer.md`, section "The causal surrogate"), written out densely here,
//!
//! ```text
//! X̂̇ = A X + B(w_m + d̂) + ℓ(X − X̂),   ê = −ℓ·B⁺(X − X̂),   X̂(0) = X(0),
//! ```
//!
//! integrated beside the same plant with the same RK4. The reduction is exact (ζ̇ = B⁺X̂̇ and
//! RK4 commutes with the linear map B⁺), so the two d̂ trajectories agree to rounding.

use crate::common;

use common::rk4_step;
use dobc::{Observer, Strategy};
use faer::{Mat, Side};

/// splitmix64: a fixed, dependency-free stream of uniforms in [−1, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    fn mat(&mut self, r: usize, c: usize) -> Mat<f64> {
        Mat::from_fn(r, c, |_, _| self.next())
    }
}

struct Plant {
    A: Mat<f64>,
    B: Mat<f64>,
    L: Mat<f64>,
    Bplus: Mat<f64>,
}

/// Dense random `A` (shifted to be stable), dense `B`, and `L = T·B⁺ + R(I − B B⁺)` so that
/// `L·B = T` (diagonal part in [1, 3], random strictly upper part: Hurwitz, non-normal) while
/// `L` itself is dense and has a part outside the row space of `B⁺`.
fn random_plant(rng: &mut Rng, nx: usize, m: usize) -> Plant {
    let A = rng.mat(nx, nx) - Mat::<f64>::identity(nx, nx) * (nx as f64 * 0.6);
    let B = rng.mat(nx, m) + Mat::from_fn(nx, m, |i, j| if i == j + 1 { 2.0 } else { 0.0 });
    let BtB = B.transpose() * &B;
    let llt = BtB.llt(Side::Lower).expect("random B has full column rank");
    let Bplus = faer::linalg::solvers::Solve::solve(&llt, B.transpose().to_owned());
    let T = Mat::from_fn(m, m, |i, j| match i.cmp(&j) {
        std::cmp::Ordering::Equal => 2.0 + rng.next(),
        std::cmp::Ordering::Less => rng.next(),
        std::cmp::Ordering::Greater => 0.0,
    });
    let R = rng.mat(m, nx);
    let proj = Mat::<f64>::identity(nx, nx) - &B * &Bplus;
    let L = &T * &Bplus + &R * &proj;
    Plant { A, B, L, Bplus }
}

fn matvec(M: &Mat<f64>, x: &[f64], out: &mut [f64]) {
    for (i, o) in out.iter_mut().enumerate() {
        *o = (0..M.ncols()).map(|j| M[(i, j)] * x[j]).sum();
    }
}

/// Disturbance and modeled input: sums of sinusoids and a smoothed step, per channel.
fn signals(i: usize, t: f64) -> (f64, f64) {
    let s = i as f64;
    let d = 1.5 * (1.3 * t + s).sin() + 4.0 / (1.0 + (-(t - 1.0 - 0.3 * s) * 12.0).exp());
    let w = 0.8 * (2.1 * t - s).cos();
    (d, w)
}

/// Full-predictor causal IDOBC, state `[P, X̂]` (`nx + m`), dense, straight from the formula.
fn full_derivative(
    p: &Plant,
    (c, delta, ell): (f64, f64, f64),
    z: &[f64],
    X: &[f64],
    w: &[f64],
    dz: &mut [f64],
) {
    let (nx, m) = (p.A.nrows(), p.B.ncols());
    let (P, Xh) = z.split_at(m);
    let (dP, dXh) = dz.split_at_mut(m);
    let mut LX = vec![0.0; m];
    matvec(&p.L, X, &mut LX);
    let d_hat: Vec<f64> = (0..m).map(|i| P[i] + LX[i]).collect();
    let eps: Vec<f64> = (0..nx).map(|i| X[i] - Xh[i]).collect();
    let mut e_hat = vec![0.0; m];
    matvec(&p.Bplus, &eps, &mut e_hat);
    let mut AX = vec![0.0; nx];
    matvec(&p.A, X, &mut AX);
    let LB = &p.L * &p.B;
    // Ṗ = −LB·P − LB·L·X − L·(A X + B w_m) − c·sat(ê/δ)
    let Bw: Vec<f64> = (0..nx)
        .map(|i| (0..m).map(|j| p.B[(i, j)] * w[j]).sum())
        .collect();
    let AXBw: Vec<f64> = (0..nx).map(|i| AX[i] + Bw[i]).collect();
    let mut L_AXBw = vec![0.0; m];
    matvec(&p.L, &AXBw, &mut L_AXBw);
    for i in 0..m {
        let ehat = -ell * e_hat[i];
        let lb: f64 = (0..m).map(|j| LB[(i, j)] * (P[j] + LX[j])).sum();
        dP[i] = -lb - L_AXBw[i] - c * (ehat / delta).clamp(-1.0, 1.0);
    }
    // X̂̇ = A X + B(w_m + d̂) + ℓ(X − X̂)
    for i in 0..nx {
        let b: f64 = (0..m).map(|j| p.B[(i, j)] * (w[j] + d_hat[j])).sum();
        dXh[i] = AX[i] + b + ell * eps[i];
    }
}

/// `init(X0, z)`.
type Init<'a> = &'a dyn Fn(&[f64], &mut [f64]);
/// `deriv(z, X, w_m, dz)`.
type Deriv<'a> = &'a dyn Fn(&[f64], &[f64], &[f64], &mut [f64]);
/// `d_hat(z, X, d̂)`.
type DHat<'a> = &'a dyn Fn(&[f64], &[f64], &mut [f64]);

/// Joint RK4 of the plant and one observer form; returns `d̂(t_k)` for every step.
fn run(
    p: &Plant,
    nz: usize,
    init: Init<'_>,
    deriv: Deriv<'_>,
    d_hat: DHat<'_>,
    X0: &[f64],
) -> Vec<Vec<f64>> {
    let (nx, m) = (p.A.nrows(), p.B.ncols());
    let mut y = vec![0.0; nx + nz];
    y[..nx].copy_from_slice(X0);
    init(X0, &mut y[nx..]);
    let mut f = |t: f64, y: &[f64], dy: &mut [f64]| {
        let (X, z) = y.split_at(nx);
        let (dX, dz) = dy.split_at_mut(nx);
        let (d, w): (Vec<f64>, Vec<f64>) = (0..m).map(|i| signals(i, t)).unzip();
        deriv(z, X, &w, dz);
        matvec(&p.A, X, dX);
        for i in 0..nx {
            dX[i] += (0..m).map(|j| p.B[(i, j)] * (w[j] + d[j])).sum::<f64>();
        }
    };
    let h = 1e-3;
    let mut s = vec![0.0; 5 * (nx + nz)];
    let mut out = Vec::new();
    for k in 0..3000 {
        let mut dh = vec![0.0; m];
        d_hat(&y[nx..], &y[..nx], &mut dh);
        out.push(dh);
        rk4_step(&mut f, k as f64 * h, h, &mut y, &mut s);
    }
    out
}

#[test]
fn reduced_predictor_gives_the_full_predictor_d_hat() {
    let mut rng = Rng(0x5EED_D0BC);
    for (case, (nx, m)) in [
        (2, 1),
        (3, 1),
        (4, 2),
        (5, 2),
        (6, 3),
        (7, 3),
        (8, 4),
        (5, 5),
    ]
    .into_iter()
    .enumerate()
    {
        let p = random_plant(&mut rng, nx, m);
        let (c, delta, ell) = (3.0, 0.05, 15.0);
        let strategy = Strategy::IdobcCausal { c, delta, ell };
        let obs = Observer::new(p.A.as_ref(), p.B.as_ref(), p.L.as_ref(), strategy).unwrap();
        assert_eq!(obs.state_len(), 2 * m);
        let X0: Vec<f64> = (0..nx).map(|_| rng.next()).collect();
        // Layout z = [P, ζ] with ζ(0) = B⁺X(0).
        let mut z0 = vec![f64::NAN; obs.state_len()];
        obs.init(&X0, &mut z0);
        let mut zeta0 = vec![0.0; m];
        matvec(&p.Bplus, &X0, &mut zeta0);
        for (a, b) in z0[m..].iter().zip(&zeta0) {
            assert!(
                (a - b).abs() <= 1e-14 * b.abs().max(1.0),
                "ζ(0) = {a}, B⁺X(0) = {b}"
            );
        }

        let reduced = run(
            &p,
            obs.state_len(),
            &|X0, z| obs.init(X0, z),
            &|z, X, w, dz| obs.derivative(z, X, w, None, dz),
            &|z, X, d| obs.d_hat(z, X, d),
            &X0,
        );
        let full_init = |X0: &[f64], z: &mut [f64]| {
            let (P, Xh) = z.split_at_mut(m);
            matvec(&p.L, X0, P);
            P.iter_mut().for_each(|v| *v = -*v);
            Xh.copy_from_slice(X0);
        };
        let full_d_hat = |z: &[f64], X: &[f64], d: &mut [f64]| {
            matvec(&p.L, X, d);
            for i in 0..m {
                d[i] += z[i];
            }
        };
        let full = run(
            &p,
            m + nx,
            &full_init,
            &|z, X, w, dz| full_derivative(&p, (c, delta, ell), z, X, w, dz),
            &full_d_hat,
            &X0,
        );
        // TDOBC on the same plant: the switching term must matter, or the comparison would
        // not test the predictor at all.
        let tdobc =
            Observer::new(p.A.as_ref(), p.B.as_ref(), p.L.as_ref(), Strategy::Tdobc).unwrap();
        let plain = run(
            &p,
            tdobc.state_len(),
            &|X0, z| tdobc.init(X0, z),
            &|z, X, w, dz| tdobc.derivative(z, X, w, None, dz),
            &|z, X, d| tdobc.d_hat(z, X, d),
            &X0,
        );

        let scale = full.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        let diff = |a: &[Vec<f64>], b: &[Vec<f64>]| {
            a.iter()
                .flatten()
                .zip(b.iter().flatten())
                .fold(0.0f64, |acc, (x, y)| acc.max((x - y).abs()))
        };
        let rel = diff(&reduced, &full) / scale;
        let switching = diff(&plain, &full) / scale;
        println!(
            "case {case} (nx = {nx}, m = {m}): reduced vs full {rel:.2e}, vs TDOBC {switching:.2e}"
        );
        assert!(scale > 1.0, "case {case}: d̂ stayed tiny ({scale})");
        assert!(
            switching > 1e-3,
            "case {case}: switching term had no effect ({switching})"
        );
        assert!(
            rel <= 1e-12,
            "case {case}: reduced predictor deviates by {rel:.3e} relative"
        );
    }
}
