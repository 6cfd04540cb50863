//! Typed errors of the crate.
//!
//! `Display` and `Error` are written by hand rather than derived: a derive macro would bring a
//! proc-macro stack (syn, quote) into every build of the `no_std` core, firmware included
//! (docs/embedding.md#dependencies).

use core::fmt;

/// Everything that can go wrong when building an observer, solving the Lyapunov equation
/// or computing the ISS bound. Every variant names the offending input.
///
/// Without the `std` feature the variants that carry a `String` (the Lyapunov solver's and
/// the positive-definiteness check's, both `std`-only) are absent.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ObserverError {
    /// A matrix has the wrong shape.
    Dimension {
        /// Which matrix (`"A"`, `"B"`, `"L"`, `"LB"`, `"Q"`).
        name: &'static str,
        /// Expected number of rows.
        expected_rows: usize,
        /// Expected number of columns.
        expected_cols: usize,
        /// Actual number of rows.
        rows: usize,
        /// Actual number of columns.
        cols: usize,
    },
    /// A matrix has no rows or no columns.
    Empty {
        /// Which matrix.
        name: &'static str,
        /// Actual number of rows.
        rows: usize,
        /// Actual number of columns.
        cols: usize,
    },
    /// A matrix entry is NaN or infinite.
    NonFiniteEntry {
        /// Which matrix.
        name: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The entry.
        value: f64,
    },
    /// A matrix entry, finite in `f64`, overflows the float type of a
    /// [`FixedObserver`](crate::FixedObserver) (`f32`: beyond about `±3.4e38`).
    EntryNotRepresentable {
        /// Which matrix.
        name: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The entry (`f64`).
        value: f64,
        /// The observer's float type (`"f32"`).
        float: &'static str,
    },
    /// A strategy parameter gives a gain (`c`, `1/δ`, `ℓ`, `ℓ/δ`, `g·ℓ`, `τ`) that is finite
    /// and nonzero in `f64` but overflows or rounds to zero in the float type of a
    /// [`FixedObserver`](crate::FixedObserver).
    ParameterNotRepresentable {
        /// Which parameter (`"c"`, `"delta"`, `"ell"`, `"ell/delta"`, `"noise_gain·ell"`,
        /// `"noise_tau_s"`).
        name: &'static str,
        /// Its value (`f64`).
        value: f64,
        /// The observer's float type (`"f32"`).
        float: &'static str,
    },
    /// A scalar parameter is out of its range.
    InvalidParameter {
        /// Which parameter (`"c"`, `"delta"`, `"ell"`, `"eps"`, `"vartheta"`).
        name: &'static str,
        /// The value given.
        value: f64,
        /// What was expected, e.g. `"a finite number > 0"`.
        expected: &'static str,
    },
    /// `B` does not have full column rank, so neither `L·B` can be invertible nor `B⁺` exist.
    RankDeficient {
        /// Rows of B (nx).
        rows: usize,
        /// Columns of B (m).
        cols: usize,
        /// Smallest singular value of B.
        sigma_min: f64,
        /// Largest singular value of B.
        sigma_max: f64,
    },
    /// `−L·B` is not Hurwitz: an eigenvalue of `L·B` has a real part ≤ 0.
    NotHurwitz {
        /// Real part of the offending eigenvalue of `L·B`.
        re: f64,
        /// Imaginary part of the offending eigenvalue of `L·B`.
        im: f64,
    },
    /// `Q` is not symmetric positive definite.
    #[cfg(feature = "std")]
    NotPositiveDefinite {
        /// What failed (asymmetry or the smallest eigenvalue).
        reason: String,
    },
    /// An eigenvalue or singular value decomposition did not converge.
    Decomposition {
        /// Which decomposition (`"eigenvalue"`, `"singular value"`).
        what: &'static str,
        /// Of which matrix.
        name: &'static str,
    },
    /// A slice passed to a checked method has the wrong length.
    SliceLength {
        /// Which argument.
        name: &'static str,
        /// Its length.
        len: usize,
        /// The expected length.
        expected: usize,
    },
    /// `IdobcOracle` was evaluated by a checked method without the true error `e_true`.
    MissingOracleError,
    /// The Lyapunov equation has no (finite, symmetric positive definite) solution.
    #[cfg(feature = "std")]
    Lyapunov {
        /// Why.
        reason: String,
    },
}

impl fmt::Display for ObserverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Dimension {
                name,
                expected_rows,
                expected_cols,
                rows,
                cols,
            } => write!(
                f,
                "matrix {name} must be {expected_rows}×{expected_cols}, got {rows}×{cols}"
            ),
            Self::Empty { name, rows, cols } => write!(
                f,
                "matrix {name} is empty ({rows}×{cols}); the plant needs at least one state and one channel"
            ),
            Self::NonFiniteEntry {
                name,
                row,
                col,
                value,
            } => write!(
                f,
                "matrix {name} has a non-finite entry {value} at ({row}, {col})"
            ),
            Self::EntryNotRepresentable {
                name,
                row,
                col,
                value,
                float,
            } => write!(
                f,
                "matrix {name} has the entry {value:e} at ({row}, {col}), out of the range of {float}"
            ),
            Self::ParameterNotRepresentable { name, value, float } => write!(
                f,
                "parameter {name} = {value:e} gives a gain out of the range of {float} (it must stay finite and nonzero there)"
            ),
            Self::InvalidParameter {
                name,
                value,
                expected,
            } => write!(
                f,
                "parameter {name} = {value} is invalid: expected {expected}"
            ),
            Self::RankDeficient {
                rows,
                cols,
                sigma_min,
                sigma_max,
            } => write!(
                f,
                "B ({rows}×{cols}) does not have full column rank: smallest singular value {sigma_min:e}, largest {sigma_max:e}"
            ),
            Self::NotHurwitz { re, im } => write!(
                f,
                "−L·B is not Hurwitz: L·B has the eigenvalue {re} {im:+}i with non-positive real part (all must be > 0)"
            ),
            #[cfg(feature = "std")]
            Self::NotPositiveDefinite { reason } => write!(
                f,
                "matrix Q must be symmetric positive definite: {reason}"
            ),
            Self::Decomposition { what, name } => write!(
                f,
                "the {what} decomposition of {name} did not converge"
            ),
            Self::SliceLength {
                name,
                len,
                expected,
            } => write!(f, "slice {name} has length {len}, expected {expected}"),
            Self::MissingOracleError => f.write_str(
                "the IdobcOracle strategy needs e_true = d̂ − d from the simulator's truth, got None",
            ),
            #[cfg(feature = "std")]
            Self::Lyapunov { reason } => write!(
                f,
                "the Lyapunov equation (LB)ᵀΦ + Φ(LB) = Q could not be solved: {reason}"
            ),
        }
    }
}

impl core::error::Error for ObserverError {}

#[cfg(test)]
mod tests {
    // The test harness links std even when the crate is built without its `std` feature.
    extern crate std;
    use super::ObserverError;
    use std::string::ToString;

    fn check(e: &ObserverError, expected: &str) {
        assert_eq!(e.to_string(), expected);
    }

    /// The messages name the field and the value, with the number formats users see.
    #[test]
    fn messages_name_the_field_and_the_value() {
        check(
            &ObserverError::Dimension {
                name: "A",
                expected_rows: 2,
                expected_cols: 2,
                rows: 3,
                cols: 2,
            },
            "matrix A must be 2×2, got 3×2",
        );
        check(
            &ObserverError::NotHurwitz { re: -0.5, im: 2.0 },
            "−L·B is not Hurwitz: L·B has the eigenvalue -0.5 +2i with non-positive real part (all must be > 0)",
        );
        check(
            &ObserverError::ParameterNotRepresentable {
                name: "c",
                value: 1e300,
                float: "f32",
            },
            "parameter c = 1e300 gives a gain out of the range of f32 (it must stay finite and nonzero there)",
        );
        check(
            &ObserverError::MissingOracleError,
            "the IdobcOracle strategy needs e_true = d̂ − d from the simulator's truth, got None",
        );
    }
}
