//! Clarabel glue: the packed problem to `DefaultSolver`, and the answer back.

use super::expr::Var;
use super::problem::LmiProblem;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use faer::Mat;
use serde::{Deserialize, Serialize};

/// Which sparse LDLᵀ factorisation Clarabel uses for its KKT system.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LinearSolver {
    /// faer's supernodal LDLᵀ (Clarabel feature `faer-sparse`), multi-threaded.
    #[default]
    Faer,
    /// QDLDL, single-threaded (Clarabel's default without `faer-sparse`).
    Qdldl,
    /// Clarabel's choice from the fill-in of the ordering.
    Auto,
}

/// Which interior-point method solves an LMI problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SdpMethod {
    /// `synthesize` picks: the normal-equations method for the min-gain objective from
    /// n = [`NORMAL_EQUATIONS_MIN_N`](crate::NORMAL_EQUATIONS_MIN_N) units on (with Clarabel
    /// as the fallback should it not reach Clarabel's criteria), Clarabel otherwise
    /// (docs/synthesis.md#normal-equations).
    #[default]
    Auto,
    /// Always Clarabel.
    Clarabel,
    /// Always the normal-equations method ([`LmiProblem::solve_normal_equations`]), no fallback.
    NormalEquations,
}

/// The Clarabel settings this crate exposes (the rest keep Clarabel's defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverOptions {
    /// Which method solves the LMI (the settings below apply to both where they make sense:
    /// `max_iter`, `tol` and `verbose` to either, the rest to Clarabel only).
    pub method: SdpMethod,
    /// KKT factorisation.
    pub linear_solver: LinearSolver,
    /// Threads for the faer factorisation (0 = rayon's default). Results do not depend on it.
    pub threads: u32,
    /// Clarabel's chordal decomposition of sparse PSD cones.
    pub chordal_decomposition: bool,
    /// Iteration limit.
    pub max_iter: u32,
    /// Clarabel's `tol_gap_abs`, `tol_gap_rel` and `tol_feas` (the normal-equations method uses
    /// the same tests, docs/synthesis.md#normal-equations).
    pub tol: f64,
    /// Print the solver's iteration log.
    pub verbose: bool,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            method: SdpMethod::Auto,
            linear_solver: LinearSolver::Faer,
            threads: 0,
            chordal_decomposition: true,
            max_iter: 200,
            tol: 1e-8,
            verbose: false,
        }
    }
}

impl SolverOptions {
    /// The corresponding Clarabel settings.
    pub fn settings(&self) -> DefaultSettings<f64> {
        let method = match self.linear_solver {
            LinearSolver::Faer => "faer",
            LinearSolver::Qdldl => "qdldl",
            LinearSolver::Auto => "auto",
        };
        DefaultSettingsBuilder::default()
            .verbose(self.verbose)
            .max_iter(self.max_iter)
            .tol_gap_abs(self.tol)
            .tol_gap_rel(self.tol)
            .tol_feas(self.tol)
            .direct_solve_method(method.to_string())
            .max_threads(self.threads)
            .chordal_decomposition_enable(self.chordal_decomposition)
            .build()
            .expect("every field set above is valid")
    }
}

/// The solver's answer (Clarabel's or the normal-equations method's): the scalar unknowns
/// and the solver's figures.
#[derive(Clone, Debug)]
pub struct LmiSolution {
    /// All scalar unknowns.
    pub x: Vec<f64>,
    /// The status, in Clarabel's terms.
    pub status: SolverStatus,
    /// Primal objective.
    pub objective: f64,
    /// Dual objective.
    pub objective_dual: f64,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Solve time (s) (setup and solve).
    pub solve_time_s: f64,
    /// Primal residual.
    pub r_prim: f64,
    /// Dual residual.
    pub r_dual: f64,
}

impl LmiSolution {
    /// Whether the solver reported `Solved` (full accuracy).
    pub fn is_solved(&self) -> bool {
        self.status == SolverStatus::Solved
    }

    /// Value of a matrix variable.
    pub fn value(&self, v: Var) -> Mat<f64> {
        Mat::from_fn(v.rows, v.cols, |i, j| self.x[v.scalar_index(i, j)])
    }
}

/// Errors from Clarabel's set-up (never from the solve itself: see [`LmiSolution::status`]).
#[derive(Debug, thiserror::Error)]
#[error("Clarabel rejected the problem: {0}")]
pub struct SetupError(pub String);

impl LmiProblem {
    /// Clarabel's data `(q, A, b, cones)`, in `min qᵀx s.t. b − A·x ∈ K`.
    pub fn clarabel_data(&self) -> (Vec<f64>, CscMatrix<f64>, Vec<f64>, Vec<SupportedConeT<f64>>) {
        let m: usize = self.constraints.iter().map(|c| c.b.len()).sum();
        let nnz: usize = self.constraints.iter().map(|c| c.a.len()).sum();
        let (mut I, mut J, mut V) = (
            Vec::with_capacity(nnz),
            Vec::with_capacity(nnz),
            Vec::with_capacity(nnz),
        );
        let mut b = Vec::with_capacity(m);
        let mut cones = Vec::with_capacity(self.constraints.len());
        for c in &self.constraints {
            let off = b.len();
            for &(r, k, v) in &c.a {
                I.push(off + r);
                J.push(k);
                V.push(v);
            }
            b.extend_from_slice(&c.b);
            cones.push(if c.dim == 1 {
                SupportedConeT::NonnegativeConeT(1)
            } else {
                SupportedConeT::PSDTriangleConeT(c.dim)
            });
        }
        let A = CscMatrix::new_from_triplets(m, self.n_scalars, I, J, V);
        (self.q.clone(), A, b, cones)
    }

    /// Solves with Clarabel. Any status is returned; check [`LmiSolution::status`].
    pub fn solve(&self, opts: &SolverOptions) -> Result<LmiSolution, SetupError> {
        self.solve_with(opts.settings())
    }

    /// Solves with the normal-equations interior-point method (docs/synthesis.md#normal-equations):
    /// same problem, same stopping criteria as Clarabel (`opts.tol` on the relative residuals
    /// and the gap), but each Newton system is reduced to the unknowns, so the cost of an
    /// iteration grows with the number of unknowns, not with the sixth power of the largest
    /// cone. Returns `Solved`, `MaxIterations` or `NumericalError`; it does not certify
    /// infeasibility (use [`LmiProblem::solve`] for that).
    pub fn solve_normal_equations(&self, opts: &SolverOptions) -> LmiSolution {
        super::ipm::solve_normal(self, opts)
    }

    /// Solves with explicit Clarabel settings.
    pub fn solve_with(&self, settings: DefaultSettings<f64>) -> Result<LmiSolution, SetupError> {
        let (q, A, b, cones) = self.clarabel_data();
        let P = CscMatrix::zeros((self.n_scalars, self.n_scalars));
        let mut solver = DefaultSolver::new(&P, &q, &A, &b, &cones, settings)
            .map_err(|e| SetupError(e.to_string()))?;
        solver.solve();
        let s = &solver.solution;
        Ok(LmiSolution {
            x: s.x.clone(),
            status: s.status,
            objective: s.obj_val,
            objective_dual: s.obj_val_dual,
            iterations: s.iterations,
            solve_time_s: s.solve_time,
            r_prim: s.r_prim,
            r_dual: s.r_dual,
        })
    }
}
