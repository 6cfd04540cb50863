//! Residuals of the Lyapunov solver on random non-diagonal, non-normal Hurwitz matrices.

use dobc::{KRONECKER_MAX_N, lyapunov, relative_residual};
use faer::{Mat, Side};
use proptest::prelude::*;

/// `LB = S T S⁻¹`, `T` block upper triangular with 2×2 blocks `[[a, r], [−r, b]]` (a, b > 0:
/// eigenvalues with positive real part, complex when r is large) and a random upper part;
/// `S = I + 0.3 R` makes it dense and far from normal.
fn hurwitz(n: usize, diag: &[f64], rot: &[f64], up: &[f64], r: &[f64]) -> Mat<f64> {
    let T = Mat::from_fn(n, n, |i, j| {
        if i == j {
            diag[i]
        } else if j == i + 1 && i % 2 == 0 {
            rot[i]
        } else if j > i {
            up[i * n + j]
        } else if i == j + 1 && j % 2 == 0 {
            -rot[j]
        } else {
            0.0
        }
    });
    let S = Mat::from_fn(
        n,
        n,
        |i, j| if i == j { 1.0 } else { 0.0 } + 0.3 * r[i * n + j],
    );
    let Si = faer::linalg::solvers::DenseSolveCore::inverse(&S.partial_piv_lu());
    &S * &T * &Si
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn residual_is_small_and_phi_positive_definite(
        n in 1usize..=8,
        diag in prop::collection::vec(0.1..5.0f64, 8),
        rot in prop::collection::vec(-3.0..3.0f64, 8),
        up in prop::collection::vec(-2.0..2.0f64, 64),
        r in prop::collection::vec(-1.0..1.0f64, 64),
        q in prop::collection::vec(-1.0..1.0f64, 64),
    ) {
        let LB = hurwitz(n, &diag, &rot, &up, &r);
        // A random symmetric positive definite Q = RᵀR + 0.1 I.
        let R = Mat::from_fn(n, n, |i, j| q[i * n + j]);
        let Q = R.transpose() * &R + Mat::<f64>::identity(n, n) * 0.1;
        let Phi = lyapunov(LB.as_ref(), Q.as_ref()).unwrap();
        let res = relative_residual(LB.as_ref(), Q.as_ref(), Phi.as_ref());
        prop_assert!(res < 1e-12, "relative residual {res}");
        let asym = (&Phi - Phi.transpose()).norm_l2() / Phi.norm_l2();
        prop_assert!(asym < 1e-10, "asymmetry {asym}");
        let eig = Phi.self_adjoint_eigenvalues(Side::Lower).unwrap();
        prop_assert!(eig[0] > 0.0, "Φ not positive definite: {eig:?}");
    }
}

#[test]
fn large_n_uses_the_sign_iteration_and_still_solves() {
    let n = KRONECKER_MAX_N + 6;
    let s = |k: usize| ((k * 7919 % 1000) as f64 / 500.0) - 1.0;
    let diag: Vec<f64> = (0..n).map(|i| 0.3 + 2.0 * (s(i) + 1.0)).collect();
    let rot: Vec<f64> = (0..n).map(|i| 1.5 * s(i + 100)).collect();
    let up: Vec<f64> = (0..n * n).map(|i| s(i + 200)).collect();
    let r: Vec<f64> = (0..n * n).map(|i| 0.5 * s(i + 300)).collect();
    let LB = hurwitz(n, &diag, &rot, &up, &r);
    let Q = Mat::<f64>::identity(n, n);
    let Phi = lyapunov(LB.as_ref(), Q.as_ref()).unwrap();
    let res = relative_residual(LB.as_ref(), Q.as_ref(), Phi.as_ref());
    assert!(res < 1e-11, "relative residual {res}");
}
