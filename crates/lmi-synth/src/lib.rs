//! Controller-gain synthesis for the IDOBC train controller: Theorem 2 of Zhou, Zhang &
//! Yang (2023) as a linear matrix inequality, solved with Clarabel in pure Rust
//! (see docs/synthesis.md#theorem-2).
//!
//! - [`lmi`]: a small general LMI layer (matrix variables, affine block expressions,
//!   `⪰`/`⪯` constraints with margins) on Clarabel's `PSDTriangleConeT`, and a
//!   normal-equations interior-point method for the same problems
//!   (`LmiProblem::solve_normal_equations`, docs/synthesis.md#normal-equations).
//! - [`theorem2`]: Ω of eq. (23) on that layer, full 6n×6n or the exact 4n×4n reduction.
//! - [`synthesize`]: scaling, solve, map back, f64 verification; typed errors, never an
//!   unverified K.
//! - Objectives ([`Objective`]): the paper's feasibility form, the default minimum gain
//!   (reduced 4n form), and a two-stage design with small cones only for large n
//!   (eliminated LMI for H1, then the Finsler gain by bisection).
//! - [`drive`] and [`predictor`]: the drive-aware design (docs/synthesis.md#drive-aware):
//!   Theorem 2 on the model augmented with the drive's lag, robust over τ̂ by vertices, the
//!   discrete predictor over the dead time, and the sampled closed loop.

// Clarabel's SDP cone calls eight BLAS/LAPACK routines; faer-lapack provides them.
use faer_lapack as _;

pub mod drive;
mod elimination;
mod error;
mod expm;
mod finsler;
pub mod lmi;
mod matrix;
pub mod predictor;
pub mod robust;
pub mod scaling;
mod synth;
pub mod theorem2;
mod verify;

pub use error::{SolverReport, SynthError};
pub use expm::expm;
pub use finsler::FINSLER_SAFETY;
pub use matrix::{Matrix, RaggedRows};
pub use robust::robust_vertices;
pub use synth::{
    DEFAULT_LAMBDA, FormChoice, NORMAL_EQUATIONS_MIN_N, Objective, STAGE1_DECAY_FACTOR, Synthesis,
    SynthesisOptions, synthesize,
};
pub use theorem2::{Form, PlantVertex, Theorem2Data, Theorem2Vars};
pub use verify::{GainVerification, Verification, VerifyError, omega, verify, verify_certificate};
