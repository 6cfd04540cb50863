//! Input checks shared by the observer constructor and the ISS bound.

use crate::ObserverError;
#[cfg(feature = "std")]
use faer::{Mat, MatRef, Side};

#[cfg(feature = "std")]
pub(crate) fn shape(
    name: &'static str,
    M: MatRef<'_, f64>,
    rows: usize,
    cols: usize,
) -> Result<(), ObserverError> {
    if M.nrows() != rows || M.ncols() != cols {
        return Err(ObserverError::Dimension {
            name,
            expected_rows: rows,
            expected_cols: cols,
            rows: M.nrows(),
            cols: M.ncols(),
        });
    }
    Ok(())
}

#[cfg(feature = "std")]
pub(crate) fn non_empty(name: &'static str, M: MatRef<'_, f64>) -> Result<(), ObserverError> {
    if M.nrows() == 0 || M.ncols() == 0 {
        return Err(ObserverError::Empty {
            name,
            rows: M.nrows(),
            cols: M.ncols(),
        });
    }
    Ok(())
}

#[cfg(feature = "std")]
pub(crate) fn finite(name: &'static str, M: MatRef<'_, f64>) -> Result<(), ObserverError> {
    for j in 0..M.ncols() {
        for i in 0..M.nrows() {
            let value = M[(i, j)];
            if !value.is_finite() {
                return Err(ObserverError::NonFiniteEntry {
                    name,
                    row: i,
                    col: j,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// `value` must be finite and `> 0` (`strict`) or `≥ 0`.
pub(crate) fn param(name: &'static str, value: f64, strict: bool) -> Result<(), ObserverError> {
    let ok = value.is_finite() && if strict { value > 0.0 } else { value >= 0.0 };
    if ok {
        Ok(())
    } else {
        Err(ObserverError::InvalidParameter {
            name,
            value,
            expected: if strict {
                "a finite number > 0"
            } else {
                "a finite number ≥ 0"
            },
        })
    }
}

#[cfg(feature = "std")]
/// Every eigenvalue of `LB` must have a strictly positive real part, i.e. `−LB` Hurwitz.
pub(crate) fn hurwitz(LB: MatRef<'_, f64>) -> Result<(), ObserverError> {
    let eig = LB.eigenvalues().map_err(|_| ObserverError::Decomposition {
        what: "eigenvalue",
        name: "LB",
    })?;
    // The eigenvalue closest to the imaginary axis is the one worth reporting.
    let worst = eig
        .iter()
        .min_by(|a, b| a.re.total_cmp(&b.re))
        .expect("LB is not empty");
    if worst.re.is_nan() || worst.re <= 0.0 {
        return Err(ObserverError::NotHurwitz {
            re: worst.re,
            im: worst.im,
        });
    }
    Ok(())
}

#[cfg(feature = "std")]
/// Full column rank with the usual numerical-rank tolerance `max(rows, cols)·ε·σ_max`.
pub(crate) fn full_column_rank(B: MatRef<'_, f64>) -> Result<(), ObserverError> {
    let s = B
        .singular_values()
        .map_err(|_| ObserverError::Decomposition {
            what: "singular value",
            name: "B",
        })?;
    let sigma_max = s.first().copied().unwrap_or(0.0);
    let sigma_min = s.last().copied().unwrap_or(0.0);
    let tol = (B.nrows().max(B.ncols()) as f64) * f64::EPSILON * sigma_max;
    if B.nrows() < B.ncols() || sigma_min.is_nan() || sigma_min <= tol {
        return Err(ObserverError::RankDeficient {
            rows: B.nrows(),
            cols: B.ncols(),
            sigma_min,
            sigma_max,
        });
    }
    Ok(())
}

#[cfg(feature = "std")]
/// Left inverse `B⁺ = (BᵀB)⁻¹Bᵀ` of a full-column-rank `B`.
pub(crate) fn left_inverse(B: MatRef<'_, f64>) -> Result<Mat<f64>, ObserverError> {
    let BtB = B.transpose() * B;
    let rank_err = || {
        let s = B.singular_values().unwrap_or_default();
        ObserverError::RankDeficient {
            rows: B.nrows(),
            cols: B.ncols(),
            sigma_min: s.last().copied().unwrap_or(0.0),
            sigma_max: s.first().copied().unwrap_or(0.0),
        }
    };
    let llt = BtB.llt(Side::Lower).map_err(|_| rank_err())?;
    let Bplus = faer::linalg::solvers::Solve::solve(&llt, B.transpose().to_owned());
    Ok(Bplus)
}
