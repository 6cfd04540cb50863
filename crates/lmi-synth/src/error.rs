//! Typed outcomes of a synthesis that gives no K.

use crate::lmi::{LmiError, LmiSolution, SetupError};
use crate::verify::{Verification, VerifyError};
use serde::{Deserialize, Serialize};

/// Clarabel's figures at the end of a solve.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SolverReport {
    /// Clarabel's status (`Solved`, `PrimalInfeasible`, …).
    pub status: String,
    /// Iterations.
    pub iterations: u32,
    /// Primal residual.
    pub r_prim: f64,
    /// Dual residual.
    pub r_dual: f64,
    /// Primal objective.
    pub objective: f64,
    /// Dual objective.
    pub objective_dual: f64,
    /// Solve time (s).
    pub solve_time_s: f64,
}

impl From<&LmiSolution> for SolverReport {
    fn from(s: &LmiSolution) -> Self {
        Self {
            status: format!("{:?}", s.status),
            iterations: s.iterations,
            r_prim: s.r_prim,
            r_dual: s.r_dual,
            objective: s.objective,
            objective_dual: s.objective_dual,
            solve_time_s: s.solve_time_s,
        }
    }
}

/// Why `synthesize` returned no gain.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// An argument is out of its domain.
    #[error("invalid input `{field}`: {reason}")]
    InvalidInput {
        /// The offending field or argument.
        field: String,
        /// What was found and what was expected.
        reason: String,
    },
    /// The robust problem has more vertices than allowed.
    #[error(
        "robust synthesis over {count} vertices exceeds the limit of {limit} (2^(n+1) grows fast; raise `max_vertices` or fix some ρ̂)"
    )]
    TooManyVertices {
        /// Vertices requested.
        count: u128,
        /// The limit.
        limit: usize,
    },
    /// Clarabel found the LMI infeasible: no certificate exists at this λ, margin and objective.
    #[error("the LMI is infeasible (Clarabel status {}, {} iterations, residuals {:.3e}/{:.3e})", .report.status, .report.iterations, .report.r_prim, .report.r_dual)]
    Infeasible {
        /// Clarabel's figures.
        report: SolverReport,
    },
    /// The solver (Clarabel, or the normal-equations method when asked for explicitly) stopped
    /// without a full-accuracy solution.
    #[error("the SDP solver did not solve the LMI (status {}, {} iterations, residuals {:.3e}/{:.3e})", .report.status, .report.iterations, .report.r_prim, .report.r_dual)]
    SolverFailed {
        /// Clarabel's figures.
        report: SolverReport,
    },
    /// Clarabel said solved, but the certificate fails the f64 check in the caller's coordinates.
    #[error("certificate failed verification: λmax(Ω) = {:.3e} (needs < −{:.1e}), λmin(H1) = {:.3e}, λmin(H2) = {:.3e}, max Re eig = {:.3e}", .verification.omega_max_eig, .verification.omega_tolerance, .verification.H1_min_eig, .verification.H2_min_eig, .verification.gain.closed_loop_max_real_eig)]
    VerificationFailed {
        /// Clarabel's figures.
        report: SolverReport,
        /// What the check found.
        verification: Box<Verification>,
    },
    /// The LMI could not be formed.
    #[error(transparent)]
    Lmi(#[from] LmiError),
    /// Clarabel rejected the problem data.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// Verification linear algebra failed.
    #[error(transparent)]
    Verify(#[from] VerifyError),
}
