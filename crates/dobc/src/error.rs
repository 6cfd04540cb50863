//! Typed errors of the crate.

/// Everything that can go wrong when building an observer, solving the Lyapunov equation
/// or computing the ISS bound. Every variant names the offending input.
///
/// Without the `std` feature the variants that carry a `String` (the Lyapunov solver's and
/// the positive-definiteness check's, both `std`-only) are absent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ObserverError {
    /// A matrix has the wrong shape.
    #[error("matrix {name} must be {expected_rows}×{expected_cols}, got {rows}×{cols}")]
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
    #[error(
        "matrix {name} is empty ({rows}×{cols}); the plant needs at least one state and one channel"
    )]
    Empty {
        /// Which matrix.
        name: &'static str,
        /// Actual number of rows.
        rows: usize,
        /// Actual number of columns.
        cols: usize,
    },
    /// A matrix entry is NaN or infinite.
    #[error("matrix {name} has a non-finite entry {value} at ({row}, {col})")]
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
    #[error("matrix {name} has the entry {value:e} at ({row}, {col}), out of the range of {float}")]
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
    #[error(
        "parameter {name} = {value:e} gives a gain out of the range of {float} (it must stay finite and nonzero there)"
    )]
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
    #[error("parameter {name} = {value} is invalid: expected {expected}")]
    InvalidParameter {
        /// Which parameter (`"c"`, `"delta"`, `"ell"`, `"eps"`, `"vartheta"`).
        name: &'static str,
        /// The value given.
        value: f64,
        /// What was expected, e.g. `"a finite number > 0"`.
        expected: &'static str,
    },
    /// `B` does not have full column rank, so neither `L·B` can be invertible nor `B⁺` exist.
    #[error(
        "B ({rows}×{cols}) does not have full column rank: smallest singular value {sigma_min:e}, largest {sigma_max:e}"
    )]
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
    #[error(
        "−L·B is not Hurwitz: L·B has the eigenvalue {re} {im:+}i with non-positive real part (all must be > 0)"
    )]
    NotHurwitz {
        /// Real part of the offending eigenvalue of `L·B`.
        re: f64,
        /// Imaginary part of the offending eigenvalue of `L·B`.
        im: f64,
    },
    /// `Q` is not symmetric positive definite.
    #[cfg(feature = "std")]
    #[error("matrix Q must be symmetric positive definite: {reason}")]
    NotPositiveDefinite {
        /// What failed (asymmetry or the smallest eigenvalue).
        reason: String,
    },
    /// An eigenvalue or singular value decomposition did not converge.
    #[error("the {what} decomposition of {name} did not converge")]
    Decomposition {
        /// Which decomposition (`"eigenvalue"`, `"singular value"`).
        what: &'static str,
        /// Of which matrix.
        name: &'static str,
    },
    /// A slice passed to a checked method has the wrong length.
    #[error("slice {name} has length {len}, expected {expected}")]
    SliceLength {
        /// Which argument.
        name: &'static str,
        /// Its length.
        len: usize,
        /// The expected length.
        expected: usize,
    },
    /// `IdobcOracle` was evaluated by a checked method without the true error `e_true`.
    #[error("the IdobcOracle strategy needs e_true = d̂ − d from the simulator's truth, got None")]
    MissingOracleError,
    /// The Lyapunov equation has no (finite, symmetric positive definite) solution.
    #[cfg(feature = "std")]
    #[error("the Lyapunov equation (LB)ᵀΦ + Φ(LB) = Q could not be solved: {reason}")]
    Lyapunov {
        /// Why.
        reason: String,
    },
}
