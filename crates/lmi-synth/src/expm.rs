//! The matrix exponential, for the sampled drive-aware model (docs/synthesis.md#drive-aware).

use faer::Mat;
use faer::linalg::solvers::Solve;

/// e^M by scaling and squaring with the diagonal Padé approximant of degree 13 (Higham 2005,
/// "The scaling and squaring method for the matrix exponential revisited"): M is scaled by
/// 2^−s so that ‖M/2^s‖₁ ≤ θ₁₃ = 5.37, where the approximant is exact to double precision,
/// then squared s times. For the small, well-scaled matrices of a sampled train model
/// (‖M‖ of a few units) s is 0 or 1.
///
/// ```
/// use faer::mat;
/// let e = lmi_synth::expm(&mat![[0.0, 1.0], [-1.0, 0.0]]); // rotation by 1 rad
/// assert!((e[(0, 0)] - 1f64.cos()).abs() < 1e-15 && (e[(0, 1)] - 1f64.sin()).abs() < 1e-15);
/// ```
///
/// # Panics
/// If `M` is not square.
pub fn expm(M: &Mat<f64>) -> Mat<f64> {
    let n = M.nrows();
    assert_eq!(n, M.ncols(), "expm of a {}×{} matrix", n, M.ncols());
    const B: [f64; 14] = [
        64764752532480000.0,
        32382376266240000.0,
        7771770303897600.0,
        1187353796428800.0,
        129060195264000.0,
        10559470521600.0,
        670442572800.0,
        33522128640.0,
        1323241920.0,
        40840800.0,
        960960.0,
        16380.0,
        182.0,
        1.0,
    ];
    const THETA13: f64 = 5.371920351148152;
    let norm1 = (0..n)
        .map(|j| (0..n).map(|i| M[(i, j)].abs()).sum::<f64>())
        .fold(0.0f64, f64::max);
    let s = if norm1 > THETA13 {
        (norm1 / THETA13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let A = M * faer::Scale(2f64.powi(-s));
    let I = Mat::<f64>::identity(n, n);
    let A2 = &A * &A;
    let A4 = &A2 * &A2;
    let A6 = &A4 * &A2;
    let U = &A
        * (&A6 * (&A6 * faer::Scale(B[13]) + &A4 * faer::Scale(B[11]) + &A2 * faer::Scale(B[9]))
            + &A6 * faer::Scale(B[7])
            + &A4 * faer::Scale(B[5])
            + &A2 * faer::Scale(B[3])
            + &I * faer::Scale(B[1]));
    let V = &A6 * (&A6 * faer::Scale(B[12]) + &A4 * faer::Scale(B[10]) + &A2 * faer::Scale(B[8]))
        + &A6 * faer::Scale(B[6])
        + &A4 * faer::Scale(B[4])
        + &A2 * faer::Scale(B[2])
        + &I * faer::Scale(B[0]);
    // r = (V − U)⁻¹ (V + U).
    let mut r = (&V - &U).partial_piv_lu().solve(&V + &U);
    for _ in 0..s {
        r = &r * &r;
    }
    r
}

/// (e^{A h}, ∫₀ʰ e^{A s} ds · B): the zero-order-hold discretisation over `h`, from one
/// exponential of the block matrix [[A, B], [0, 0]]·h (Van Loan).
pub(crate) fn zoh(A: &Mat<f64>, B: &Mat<f64>, h: f64) -> (Mat<f64>, Mat<f64>) {
    let (nx, nu) = (A.nrows(), B.ncols());
    let M = Mat::from_fn(nx + nu, nx + nu, |i, j| match (i < nx, j < nx) {
        (true, true) => A[(i, j)] * h,
        (true, false) => B[(i, j - nx)] * h,
        _ => 0.0,
    });
    let E = expm(&M);
    (
        E.submatrix(0, 0, nx, nx).to_owned(),
        E.submatrix(0, nx, nx, nu).to_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_and_nilpotent_cases_are_exact_to_rounding() {
        let d = Mat::from_fn(
            3,
            3,
            |i, j| if i == j { [-3.0, 0.5, -40.0][i] } else { 0.0 },
        );
        let e = expm(&d);
        for i in 0..3 {
            let x = [-3.0f64, 0.5, -40.0][i].exp();
            assert!(
                // ‖M‖ = 40 takes three squarings, each doubling the relative error.
                (e[(i, i)] - x).abs() <= 1e-13 * x,
                "{i}: {}",
                e[(i, i)]
            );
        }
        // e^{[[0, t], [0, 0]]} = [[1, t], [0, 1]]; the ZOH of a double integrator.
        let a = Mat::from_fn(2, 2, |i, j| if (i, j) == (0, 1) { 1.0 } else { 0.0 });
        let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
        let (phi, gamma) = zoh(&a, &b, 0.02);
        // To a few ulps of each entry.
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-15 * y.abs();
        assert!(
            close(phi[(0, 1)], 0.02) && close(phi[(0, 0)], 1.0),
            "{phi:?}"
        );
        assert!(
            close(gamma[(0, 0)], 2e-4) && close(gamma[(1, 0)], 0.02),
            "{gamma:?}"
        );
        assert!(phi[(1, 0)] == 0.0 && close(phi[(1, 1)], 1.0), "{phi:?}");
    }

    #[test]
    fn squaring_for_large_norms() {
        // Rotation by 20 rad needs s = 2 squarings.
        let m = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => 20.0,
            (1, 0) => -20.0,
            _ => 0.0,
        });
        let e = expm(&m);
        assert!((e[(0, 0)] - 20f64.cos()).abs() < 1e-13, "{}", e[(0, 0)]);
        assert!((e[(0, 1)] - 20f64.sin()).abs() < 1e-13, "{}", e[(0, 1)]);
    }
}
