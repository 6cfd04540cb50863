//! The Lyapunov equation `(LB)ᵀΦ + Φ(LB) = Q` of Theorem 1 (`docs/observer.md`, section "Theorem 1").

use crate::{ObserverError, validate};
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{Mat, MatRef};

/// Largest `n` solved through the Kronecker form (an `n²×n²` LU); above it the matrix sign
/// function iteration (O(n³) per iteration) is used.
pub const KRONECKER_MAX_N: usize = 24;

/// Relative residual above which a computed solution is rejected as a typed error.
const RESIDUAL_TOL: f64 = 1e-9;

/// Solves `(LB)ᵀΦ + Φ(LB) = Q` for `Φ`, for any `LB` with `−LB` Hurwitz (not only diagonal
/// ones). `Q` may be any `n×n` matrix; a symmetric `Q` gives a symmetric `Φ`, and a positive
/// definite one a positive definite `Φ`.
///
/// Method: the Kronecker form `(I⊗(LB)ᵀ + (LB)ᵀ⊗I) vec Φ = vec Q` with a partially pivoted
/// LU for `n ≤` [`KRONECKER_MAX_N`], else the matrix sign function iteration for
/// `F Φ + Φ Fᵀ + Q = 0`, `F = −(LB)ᵀ`. Either way the relative residual
/// `‖(LB)ᵀΦ + Φ(LB) − Q‖_F / (‖Q‖_F + 2‖LB‖_F‖Φ‖_F)` is checked to be below `1e-9`.
///
/// ```
/// use faer::mat;
/// let LB = mat![[2.0, 1.0], [0.0, 3.0]];
/// let Q = mat![[1.0, 0.0], [0.0, 1.0]];
/// let Phi = dobc::lyapunov(LB.as_ref(), Q.as_ref()).unwrap();
/// let R = LB.transpose() * &Phi + &Phi * &LB - &Q;
/// assert!(R.norm_max() < 1e-12);
/// ```
pub fn lyapunov(LB: MatRef<'_, f64>, Q: MatRef<'_, f64>) -> Result<Mat<f64>, ObserverError> {
    validate::non_empty("LB", LB)?;
    let n = LB.nrows();
    validate::shape("LB", LB, n, n)?;
    validate::shape("Q", Q, n, n)?;
    validate::finite("LB", LB)?;
    validate::finite("Q", Q)?;
    validate::hurwitz(LB)?;
    let Phi = if n <= KRONECKER_MAX_N {
        kronecker(LB, Q)
    } else {
        sign_iteration(LB, Q)?
    };
    let residual = relative_residual(LB, Q, Phi.as_ref());
    if residual.is_nan() || residual > RESIDUAL_TOL {
        return Err(ObserverError::Lyapunov {
            reason: format!("relative residual {residual:e} exceeds {RESIDUAL_TOL:e}"),
        });
    }
    Ok(Phi)
}

/// `‖(LB)ᵀΦ + Φ(LB) − Q‖_F / (‖Q‖_F + 2‖LB‖_F‖Φ‖_F)`.
pub fn relative_residual(LB: MatRef<'_, f64>, Q: MatRef<'_, f64>, Phi: MatRef<'_, f64>) -> f64 {
    let R = LB.transpose() * Phi + Phi * LB - Q;
    R.norm_l2() / (Q.norm_l2() + 2.0 * LB.norm_l2() * Phi.norm_l2())
}

pub(crate) fn kronecker(LB: MatRef<'_, f64>, Q: MatRef<'_, f64>) -> Mat<f64> {
    let n = LB.nrows();
    // Column-major vec: vec(AᵀΦ + ΦA) = (I⊗Aᵀ + Aᵀ⊗I) vec Φ, so row (i, j) couples
    // Φ[k, j] with A[k, i] and Φ[i, l] with A[l, j].
    let mut K = Mat::<f64>::zeros(n * n, n * n);
    for j in 0..n {
        for i in 0..n {
            let row = i + n * j;
            for k in 0..n {
                K[(row, k + n * j)] += LB[(k, i)];
                K[(row, i + n * k)] += LB[(k, j)];
            }
        }
    }
    let q = Mat::<f64>::from_fn(n * n, 1, |r, _| Q[(r % n, r / n)]);
    let x = K.partial_piv_lu().solve(q);
    Mat::from_fn(n, n, |i, j| x[(i + n * j, 0)])
}

/// Roberts' sign function iteration for `F Φ + Φ Fᵀ + Q = 0` with `F = −(LB)ᵀ` Hurwitz:
/// `F_{k+1} = (F_k + F_k⁻¹)/2 → −I`, `Q_{k+1} = (Q_k + F_k⁻¹ Q_k F_k⁻ᵀ)/2 → 2Φ`.
pub(crate) fn sign_iteration(
    LB: MatRef<'_, f64>,
    Q: MatRef<'_, f64>,
) -> Result<Mat<f64>, ObserverError> {
    let n = LB.nrows();
    let mut F = -LB.transpose().to_owned();
    let mut C = Q.to_owned();
    for _ in 0..100 {
        let Fi = F.partial_piv_lu().inverse();
        let C_next = (&C + &Fi * &C * Fi.transpose()) * 0.5;
        let F_next = (&F + &Fi) * 0.5;
        let change = (&F_next - &F).norm_l2() / F_next.norm_l2();
        F = F_next;
        C = C_next;
        if !change.is_finite() {
            break;
        }
        if change < 1e-14 * (n as f64).sqrt() {
            return Ok(C * 0.5);
        }
    }
    Err(ObserverError::Lyapunov {
        reason: "the sign function iteration did not converge in 100 iterations".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_closed_form() {
        let lam = [0.5, 2.0, 7.0];
        let LB = Mat::from_fn(3, 3, |i, j| if i == j { lam[i] } else { 0.0 });
        let Q = Mat::from_fn(3, 3, |i, j| if i == j { 2.0 } else { 0.3 });
        let Phi = lyapunov(LB.as_ref(), Q.as_ref()).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let exact = Q[(i, j)] / (lam[i] + lam[j]);
                assert!((Phi[(i, j)] - exact).abs() < 1e-14 * exact.abs().max(1.0));
            }
        }
    }

    #[test]
    fn kronecker_and_sign_iteration_agree() {
        let n = 6;
        // Non-normal: positive diagonal plus a strong upper triangle and a rotation block.
        let LB = Mat::from_fn(n, n, |i, j| match (i, j) {
            (0, 1) => 1.5,
            (1, 0) => -1.5,
            _ if i == j => 0.4 + i as f64,
            _ if j > i => 0.7 * ((i * 3 + j) as f64).sin(),
            _ => 0.0,
        });
        let Q = Mat::from_fn(n, n, |i, j| if i == j { 1.0 + i as f64 } else { 0.1 });
        let a = kronecker(LB.as_ref(), Q.as_ref());
        let b = sign_iteration(LB.as_ref(), Q.as_ref()).unwrap();
        assert!(relative_residual(LB.as_ref(), Q.as_ref(), a.as_ref()) < 1e-14);
        assert!(relative_residual(LB.as_ref(), Q.as_ref(), b.as_ref()) < 1e-12);
        assert!((&a - &b).norm_l2() < 1e-10 * a.norm_l2());
    }

    #[test]
    fn rejects_non_hurwitz() {
        let LB = faer::mat![[1.0, 0.0], [0.0, -0.1]];
        let Q = Mat::<f64>::identity(2, 2);
        let err = lyapunov(LB.as_ref(), Q.as_ref()).unwrap_err();
        assert!(
            matches!(err, ObserverError::NotHurwitz { re, .. } if re == -0.1),
            "{err}"
        );
    }
}
