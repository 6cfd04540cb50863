//! A small LMI layer over Clarabel's semidefinite cone.
//!
//! Variables are matrices ([`LmiProblem::symmetric`], [`LmiProblem::full`],
//! [`LmiProblem::scalar`]); constraints are symmetric block matrices of affine
//! expressions ([`BlockMatrix`] of [`Expr`]) that must be `⪰ margin·I` or `⪯ −margin·I`;
//! the objective is linear. Each constraint becomes one `PSDTriangleConeT` of Clarabel.

mod assemble;
mod expr;
mod ipm;
pub use ipm::OBJECTIVE_GAP_REL;
mod problem;
mod solve;
pub mod svec;

pub use expr::{Expr, Var, VarKind};
pub use problem::{BlockMatrix, LmiError, LmiProblem, Sense};
pub use solve::{LinearSolver, LmiSolution, SdpMethod, SetupError, SolverOptions};
