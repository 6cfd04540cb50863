//! `synthesize`: Theorem 2 with scaling, solve, map back, verify (docs/synthesis.md#theorem-2).

use crate::elimination::{add_eliminated, rebuild_H3};
use crate::error::{SolverReport, SynthError};
use crate::finsler::finsler_H3;
use crate::lmi::{BlockMatrix, Expr, LmiProblem, SdpMethod, Sense, SolverOptions};
use crate::matrix::Matrix;
use crate::scaling::Scaling;
use crate::theorem2::{Form, PlantVertex, Theorem2Data};
use crate::verify::{Verification, verify_certificate};
use clarabel::solver::SolverStatus;
use faer::{Mat, MatRef, Side};
use serde::{Deserialize, Serialize};

/// λ used by objectives that do not carry their own (see `docs/synthesis.md`).
pub const DEFAULT_LAMBDA: f64 = 1e-5;

/// What the LMI optimises.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Objective {
    /// The paper's Theorem 2: any (H1, H2, H3) with Ω ≺ 0 at this λ (no objective; K is
    /// whatever point the interior-point method stops at).
    Feasibility {
        /// H∞ level λ > 0.
        lambda: f64,
    },
    /// The default: decay rate α, Lyapunov normalisation H1 ⪰ h1_min·I, and minimise γ
    /// subject to [[H1, H3ᵀ], [H3, γI]] ⪰ 0, i.e. K·H1·Kᵀ ⪯ γI, so ‖K‖₂ ≤ √(γ/h1_min).
    /// λ is `SynthesisOptions::lambda` (default [`DEFAULT_LAMBDA`]).
    MinGain {
        /// α ≥ 0 (1/s): Re eig(A + BρK) < −α at every vertex.
        decay_rate: f64,
        /// h1_min > 0, in the caller's (unscaled) coordinates.
        h1_min: f64,
    },
    /// Two stages with small cones only (docs/synthesis.md, section 2.1), for large n:
    /// 1. the eliminated LMI (H3 removed, one 3n cone per vertex) at the decay rate
    ///    [`STAGE1_DECAY_FACTOR`]·α with H1 ⪰ h1_min·I, minimising trace(H1): the smallest
    ///    Lyapunov matrix above the floor (κ(H1) ≤ trace(H1)/h1_min);
    /// 2. H3 = −(σ/2)·B̂ᵀ (Finsler; B̂ the mean Bρ over the vertices), σ the smallest value
    ///    that makes the full Ω_α ⪯ −εI at every vertex at the decay rate α (bisection with
    ///    Cholesky tests in f64) times [`FINSLER_SAFETY`](crate::FINSLER_SAFETY).
    ///
    /// Not the joint optimum of [`Objective::MinGain`]: the gains come out about 3–4×
    /// larger (docs/synthesis.md). λ is `SynthesisOptions::lambda` (default
    /// [`DEFAULT_LAMBDA`]); `Synthesis::objective` reports trace(H1).
    TwoStage {
        /// α > 0 (1/s): Re eig(A + BρK) < −α at every vertex. Must be positive: the slack
        /// 2(STAGE1_DECAY_FACTOR − 1)·α·H1 between the stages is what keeps σ, hence K,
        /// independent of the margin ε.
        decay_rate: f64,
        /// h1_min > 0, in the caller's (unscaled) coordinates.
        h1_min: f64,
    },
}

/// From this many units on, [`SdpMethod::Auto`] solves the min-gain objective with the
/// normal-equations method instead of Clarabel (docs/synthesis.md#normal-equations). Below
/// it Clarabel is as fast, and the results of the paper case (n = 3) stay bit for bit those
/// of Clarabel.
pub const NORMAL_EQUATIONS_MIN_N: usize = 8;

/// Stage 1 of [`Objective::TwoStage`] asks for this multiple of the decay rate, so that
/// stage 2's Finsler gain meets α with room to spare (docs/synthesis.md, section 2.1).
pub const STAGE1_DECAY_FACTOR: f64 = 1.25;

/// What the solve has to deliver besides Ω ≺ 0.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Goal {
    Feasibility,
    MinGain,
    TwoStage,
}

impl Default for Objective {
    fn default() -> Self {
        Objective::MinGain {
            decay_rate: 1.0,
            h1_min: 1e-3,
        }
    }
}

/// Which LMI to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FormChoice {
    /// Eliminated for the feasibility objective at one vertex and for `TwoStage`, else
    /// reduced (4n), when L·B is symmetric positive definite; else full (6n).
    #[default]
    Auto,
    /// Always the paper's 6n×6n Ω.
    Full,
    /// The 4n×4n form; an error when L·B is not symmetric positive definite.
    Reduced,
    /// The reduced form with H3 eliminated (feasibility objective at one vertex, or
    /// `TwoStage`).
    Eliminated,
}

/// Options of [`synthesize`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SynthesisOptions {
    /// Strictness ε: Ω ⪯ −εI, H1, H2 ⪰ εI in the scaled problem (`synthesis.margin`, docs/scenario.md#synthesis).
    pub margin: f64,
    /// Objective.
    pub objective: Objective,
    /// λ for objectives without their own (MinGain); None → [`DEFAULT_LAMBDA`].
    pub lambda: Option<f64>,
    /// Full or reduced LMI.
    pub form: FormChoice,
    /// Scale states, inputs and disturbance channel before solving.
    pub scaling: bool,
    /// Solver settings (which method, and Clarabel's settings).
    pub solver: SolverOptions,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        Self {
            margin: 1e-6,
            objective: Objective::default(),
            lambda: None,
            form: FormChoice::Auto,
            scaling: true,
            solver: SolverOptions::default(),
        }
    }
}

/// A verified controller gain and its certificate (report.json names, docs/report.md#report-json).
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct Synthesis {
    /// K = H3·H1⁻¹ (n×2n).
    pub K: Matrix,
    /// The λ of the certificate.
    pub lambda: f64,
    /// The solver's status, in Clarabel's names (always "Solved" for a returned synthesis).
    pub status: String,
    /// max Re eig(A + BρK) over the vertices.
    pub closed_loop_max_real_eig: f64,
    /// H1 (2n×2n).
    pub H1: Option<Matrix>,
    /// H2 (n×n); λ·L·B when the reduced form was solved.
    pub H2: Option<Matrix>,
    /// H3 (n×2n).
    pub H3: Option<Matrix>,
    /// Objective value (in the caller's units: γ for MinGain, trace(H1) for TwoStage, 0
    /// for feasibility).
    pub objective: f64,
    /// For MinGain: the bound √(γ/h1_min) ≥ ‖K‖₂.
    pub gain_bound: Option<f64>,
    /// Interior-point iterations (Clarabel's or the normal-equations method's).
    pub iterations: u32,
    /// The solver's time (s).
    pub solve_time_s: f64,
    /// Wall time of the whole call (forming, solving, verifying) (s).
    pub wall_time_s: f64,
    /// Eigenvalues (re, im) of A + BρK at the first vertex.
    pub closed_loop_eigs: Vec<[f64; 2]>,
    /// "full" or "reduced".
    pub form: Form,
    /// Number of vertices the certificate covers.
    pub n_vertices: usize,
    /// The solver's final figures.
    pub solver: SolverReport,
    /// The f64 check in the caller's coordinates.
    pub verification: Verification,
    /// The scaling used.
    pub scaling: Scaling,
}

fn invalid(field: &str, reason: String) -> SynthError {
    SynthError::InvalidInput {
        field: field.into(),
        reason,
    }
}

fn finite(m: MatRef<'_, f64>, field: &str) -> Result<(), SynthError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(invalid(field, format!("entry ({i}, {j}) is {}", m[(i, j)])));
            }
        }
    }
    Ok(())
}

pub(crate) fn shape(m: MatRef<'_, f64>, field: &str, r: usize, c: usize) -> Result<(), SynthError> {
    if m.shape() != (r, c) {
        return Err(invalid(
            field,
            format!("shape {}×{}, expected {r}×{c}", m.nrows(), m.ncols()),
        ));
    }
    finite(m, field)
}

/// Whether LB is symmetric (to rounding) and positive definite.
fn symmetric_positive_definite(LB: MatRef<'_, f64>) -> bool {
    let n = LB.nrows();
    let scale = LB.norm_max();
    let sym = (0..n).all(|i| (0..n).all(|j| (LB[(i, j)] - LB[(j, i)]).abs() <= 1e-12 * scale));
    sym && LB.to_owned().llt(Side::Lower).is_ok()
}

/// Synthesises K by Theorem 2 (docs/synthesis.md#theorem-2) for the vertices given, and verifies it.
///
/// `B` is the disturbance input matrix of the error model (2n×n), `LB` = L·B (n×n),
/// `vertices` one or more (A, Bρ). C1 = I, C2 = 0 (the defaults of docs/synthesis.md#theorem-2).
pub fn synthesize(
    B: MatRef<'_, f64>,
    LB: MatRef<'_, f64>,
    vertices: &[PlantVertex],
    opts: &SynthesisOptions,
) -> Result<Synthesis, SynthError> {
    let n = LB.nrows();
    check_shapes(B, LB, vertices, 2 * n)?;
    synthesize_with(B, LB, vertices, Mat::identity(2 * n, 2 * n).as_ref(), opts)
}

/// The shapes of Theorem 2's data for a state of dimension `nx`.
pub(crate) fn check_shapes(
    B: MatRef<'_, f64>,
    LB: MatRef<'_, f64>,
    vertices: &[PlantVertex],
    nx: usize,
) -> Result<(), SynthError> {
    let n = LB.nrows();
    if n == 0 {
        return Err(invalid("LB", "empty (n = 0)".into()));
    }
    shape(LB, "LB", n, n)?;
    shape(B, "B", nx, n)?;
    if vertices.is_empty() {
        return Err(invalid(
            "vertices",
            "no vertex given, expected at least one (A, B_rho)".into(),
        ));
    }
    for (i, v) in vertices.iter().enumerate() {
        shape(v.A.as_ref(), &format!("vertices[{i}].A"), nx, nx)?;
        shape(v.B_rho.as_ref(), &format!("vertices[{i}].B_rho"), nx, n)?;
    }
    Ok(())
}

/// [`synthesize`] for a state of any dimension nx = `B.nrows()` (shapes checked by the
/// caller with [`check_shapes`]) and the performance output Z = C1·X (`C1`: p×nx), C2 = 0.
pub(crate) fn synthesize_with(
    B: MatRef<'_, f64>,
    LB: MatRef<'_, f64>,
    vertices: &[PlantVertex],
    C1: MatRef<'_, f64>,
    opts: &SynthesisOptions,
) -> Result<Synthesis, SynthError> {
    let wall = std::time::Instant::now();
    let n = LB.nrows();
    let nx = B.nrows();
    if !(opts.margin.is_finite() && opts.margin >= 0.0) {
        return Err(invalid(
            "margin",
            format!("{} is not a finite number ≥ 0", opts.margin),
        ));
    }
    let (goal, lambda, decay_rate, h1_min) = match opts.objective {
        Objective::Feasibility { lambda } => (Goal::Feasibility, lambda, 0.0, None),
        Objective::MinGain { decay_rate, h1_min } | Objective::TwoStage { decay_rate, h1_min } => {
            if !(decay_rate.is_finite() && decay_rate >= 0.0) {
                return Err(invalid(
                    "objective.decay_rate",
                    format!("{decay_rate} is not a finite number ≥ 0"),
                ));
            }
            if matches!(opts.objective, Objective::TwoStage { .. }) && decay_rate <= 0.0 {
                return Err(invalid(
                    "objective.decay_rate",
                    format!("{decay_rate}: the two_stage objective needs a decay rate > 0"),
                ));
            }
            if !(h1_min.is_finite() && h1_min > 0.0) {
                return Err(invalid(
                    "objective.h1_min",
                    format!("{h1_min} is not a finite number > 0"),
                ));
            }
            let goal = match opts.objective {
                Objective::MinGain { .. } => Goal::MinGain,
                _ => Goal::TwoStage,
            };
            (
                goal,
                opts.lambda.unwrap_or(DEFAULT_LAMBDA),
                decay_rate,
                Some(h1_min),
            )
        }
    };
    if !(lambda.is_finite() && lambda > 0.0) {
        return Err(invalid(
            "lambda",
            format!("{lambda} is not a finite number > 0"),
        ));
    }
    let spd = symmetric_positive_definite(LB);
    let feasibility = goal == Goal::Feasibility;
    let form = match opts.form {
        _ if goal == Goal::TwoStage => match opts.form {
            FormChoice::Auto | FormChoice::Eliminated if spd => Form::Eliminated,
            FormChoice::Auto | FormChoice::Eliminated => {
                return Err(invalid(
                    "form",
                    "the two_stage objective solves the eliminated form, which needs L·B symmetric positive definite".into(),
                ));
            }
            other => {
                return Err(invalid(
                    "form",
                    format!(
                        "{other:?}: the two_stage objective solves the eliminated form (use auto or eliminated)"
                    ),
                ));
            }
        },
        FormChoice::Full => Form::Full,
        FormChoice::Auto if !spd => Form::Full,
        FormChoice::Reduced | FormChoice::Eliminated if !spd => {
            return Err(invalid(
                "form",
                "reduced and eliminated forms need L·B symmetric positive definite".into(),
            ));
        }
        FormChoice::Eliminated if !(feasibility && vertices.len() == 1) => {
            return Err(invalid(
                "form",
                "the eliminated form serves the feasibility objective at a single vertex, or the two_stage objective".into(),
            ));
        }
        FormChoice::Auto if feasibility && vertices.len() == 1 => Form::Eliminated,
        FormChoice::Eliminated => Form::Eliminated,
        _ => Form::Reduced,
    };
    let data = Theorem2Data {
        vertices: vertices.to_vec(),
        B: B.to_owned(),
        LB: LB.to_owned(),
        C1: C1.to_owned(),
        C2: Mat::zeros(C1.nrows(), n),
        lambda,
        decay_rate,
    };
    let scaling = if opts.scaling {
        Scaling::choose(&data)
    } else {
        Scaling {
            t: vec![1.0; nx],
            s: vec![1.0; n],
            e: 1.0,
        }
    };
    let sd = scaling.apply(&data);

    // H1 ⪰ h1_min·I in the caller's coordinates is H̄1 ⪰ h1_min·T⁻²; it replaces the
    // strictness constraint H̄1 ⪰ ε·I (taking the larger of the two on the diagonal).
    let floor = h1_min.map(|h| {
        Mat::from_fn(nx, nx, |i, j| {
            if i == j {
                (h / scaling.t[i].powi(2)).max(opts.margin)
            } else {
                0.0
            }
        })
    });
    let mut lmi = LmiProblem::new();
    let (H1v, H3v, H2v) = if form == Form::Eliminated {
        let H1 = if goal == Goal::TwoStage {
            let mut sd1 = sd.clone();
            sd1.decay_rate = decay_rate * STAGE1_DECAY_FACTOR;
            add_eliminated(&sd1, &mut lmi, opts.margin, floor.as_ref())?
        } else {
            add_eliminated(&sd, &mut lmi, opts.margin, floor.as_ref())?
        };
        if goal == Goal::TwoStage {
            // trace(H1) = trace(T·H̄1·T) = Σ tᵢ²·H̄1ᵢᵢ, in the caller's units.
            for i in 0..nx {
                lmi.q[H1.scalar_index(i, i)] += scaling.t[i].powi(2);
            }
        }
        (H1, None, None)
    } else {
        let v = sd.add_to(&mut lmi, form, opts.margin, floor.as_ref())?;
        (v.H1, Some(v.H3), v.H2)
    };
    let mut gamma_ref = 1.0;
    if goal == Goal::MinGain {
        // [[H1, H3ᵀ], [H3, γI]] ⪰ 0 is, scaled, [[H̄1, H̄3ᵀ], [H̄3, γ S⁻²]] ⪰ 0; γ = γ_ref·γ̄.
        gamma_ref = scaling.s.iter().fold(0.0f64, |m, s| m.max(*s)).powi(2);
        let g = lmi.scalar();
        let sdiag = Mat::from_fn(n, n, |i, j| {
            if i == j {
                gamma_ref / scaling.s[i].powi(2)
            } else {
                0.0
            }
        });
        let mut gb = BlockMatrix::new(&[nx, n]);
        gb.set(0, 0, H1v.expr())
            .set(1, 0, H3v.expect("not eliminated").expr())
            .set(1, 1, Expr::scalar_times(g, &sdiag));
        lmi.add("gain bound", &gb, Sense::Psd, 0.0)?;
        lmi.minimize_scalar(g, 1.0);
    }

    let sol = match opts.solver.method {
        SdpMethod::Clarabel => lmi.solve(&opts.solver)?,
        SdpMethod::NormalEquations => lmi.solve_normal_equations(&opts.solver),
        SdpMethod::Auto if goal == Goal::MinGain && n >= NORMAL_EQUATIONS_MIN_N => {
            let sol = lmi.solve_normal_equations(&opts.solver);
            if sol.status == SolverStatus::Solved {
                sol
            } else {
                // Not converged to Clarabel's criteria (or an infeasible problem, which
                // only Clarabel's homogeneous embedding certifies): Clarabel decides.
                lmi.solve(&opts.solver)?
            }
        }
        SdpMethod::Auto => lmi.solve(&opts.solver)?,
    };
    let report = SolverReport::from(&sol);
    match sol.status {
        SolverStatus::Solved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Err(SynthError::Infeasible { report });
        }
        _ => return Err(SynthError::SolverFailed { report }),
    }

    let H1s = sol.value(H1v);
    let H3s = match H3v {
        Some(v) => sol.value(v),
        None if goal == Goal::TwoStage => match finsler_H3(&sd, &H1s, opts.margin) {
            Some((_sigma, H3)) => H3,
            None => {
                // No common Finsler gain exists for these vertices: report the certificate
                // with K = 0 as what failed.
                let H1 = scaling.unscale_H1(&H1s);
                let H2 = LB.to_owned() * faer::Scale(lambda);
                let zero = Mat::zeros(n, nx);
                return Err(SynthError::VerificationFailed {
                    report,
                    verification: Box::new(verify_certificate(&data, &H1, &H2, &zero, &zero)?),
                });
            }
        },
        None => rebuild_H3(&sd, &H1s)?,
    };
    let H1 = scaling.unscale_H1(&H1s);
    let H3 = scaling.unscale_H3(&H3s);
    let H2 = match H2v {
        Some(v) => scaling.unscale_H2(&sol.value(v)),
        None => LB.to_owned() * faer::Scale(lambda),
    };
    // K̄ = H̄3 H̄1⁻¹ in the well-conditioned coordinates, then K = S K̄ T⁻¹.
    let K = match H1s.llt(Side::Lower) {
        Ok(llt) => {
            use faer::linalg::solvers::Solve;
            let Kt = llt.solve(H3s.transpose().to_owned());
            scaling.unscale_K(&Kt.transpose().to_owned())
        }
        Err(_) => {
            return Err(SynthError::VerificationFailed {
                report,
                verification: Box::new(verify_certificate(
                    &data,
                    &H1,
                    &H2,
                    &H3,
                    &Mat::zeros(n, nx),
                )?),
            });
        }
    };
    let verification = verify_certificate(&data, &H1, &H2, &H3, &K)?;
    if !verification.passed {
        return Err(SynthError::VerificationFailed {
            report,
            verification: Box::new(verification),
        });
    }
    let objective = match goal {
        Goal::MinGain => sol.objective * gamma_ref,
        Goal::TwoStage => sol.objective,
        Goal::Feasibility => 0.0,
    };
    Ok(Synthesis {
        K: Matrix::from_faer(K.as_ref()),
        lambda,
        status: report.status.clone(),
        closed_loop_max_real_eig: verification.gain.closed_loop_max_real_eig,
        H1: Some(Matrix::from_faer(H1.as_ref())),
        H2: Some(Matrix::from_faer(H2.as_ref())),
        H3: Some(Matrix::from_faer(H3.as_ref())),
        objective,
        gain_bound: match goal {
            Goal::MinGain => h1_min.map(|h| (objective / h).sqrt()),
            _ => None,
        },
        iterations: sol.iterations,
        solve_time_s: sol.solve_time_s,
        wall_time_s: wall.elapsed().as_secs_f64(),
        closed_loop_eigs: verification.gain.eigs[0].clone(),
        form,
        n_vertices: vertices.len(),
        solver: report,
        verification,
        scaling,
    })
}
