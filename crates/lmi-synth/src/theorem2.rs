//! Theorem 2 (docs/synthesis.md#theorem-2, paper eq. 23) on the LMI layer.

use crate::lmi::{BlockMatrix, Expr, LmiError, LmiProblem, Sense, Var};
use faer::Mat;

/// One operating point of the design model: `Ẋ = A X + Bρ u + …` (docs/model.md#error-model).
#[derive(Clone, Debug)]
pub struct PlantVertex {
    /// State matrix A (nx×nx: 2n for the error model, 3n with the drive's lag,
    /// docs/synthesis.md#drive-aware).
    pub A: Mat<f64>,
    /// Input matrix Bρ = B·diag(ρ̂) (nx×n).
    pub B_rho: Mat<f64>,
}

/// Which LMI encodes Ω ≺ 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Form {
    /// The paper's 6n×6n Ω in (H1, H2, H3).
    Full,
    /// The exact 4n×4n equivalent in (H1, H3) for C2 = 0 and L·B symmetric positive
    /// definite, with H2 = λ·L·B (`docs/synthesis.md`).
    Reduced,
    /// The reduced form with H3 removed by the elimination lemma: one LMI in H1 alone of
    /// size (2n − rank Bρ) + 2n, H3 rebuilt in closed form. Single vertex, feasibility only.
    Eliminated,
}

/// The data of Theorem 2 in one coordinate system.
#[derive(Clone, Debug)]
pub struct Theorem2Data {
    /// Operating points; one certificate must serve all.
    pub vertices: Vec<PlantVertex>,
    /// Disturbance input matrix B (nx×n).
    pub B: Mat<f64>,
    /// Observer matrix L·B (n×n).
    pub LB: Mat<f64>,
    /// Performance output Z = C1 X + C2 e: C1 (p×nx).
    pub C1: Mat<f64>,
    /// C2 (p×n).
    pub C2: Mat<f64>,
    /// H∞ level λ: ∫ZᵀZ ≤ λ ∫ḋᵀḋ.
    pub lambda: f64,
    /// Decay rate α ≥ 0: `Sym(A H1 + Bρ H3) + 2α H1` in the (1,1) block, so that
    /// Re eig(A + BρK) < −α.
    pub decay_rate: f64,
}

/// The matrix variables of Theorem 2.
#[derive(Clone, Copy, Debug)]
pub struct Theorem2Vars {
    /// H1 = P1⁻¹ (nx×nx, symmetric).
    pub H1: Var,
    /// H2 = P2 (n×n, symmetric); None in the reduced form (there H2 = λ·L·B).
    pub H2: Option<Var>,
    /// H3 = K·H1 (n×nx).
    pub H3: Var,
}

impl Theorem2Data {
    /// Number of power units n.
    pub fn n(&self) -> usize {
        self.LB.nrows()
    }

    /// Adds Ω(vertex) ⪯ −margin·I for every vertex, H2 ⪰ margin·I, and H1 ⪰ margin·I or,
    /// when `h1_floor` is given, H1 ⪰ h1_floor instead (one cone fewer; the caller makes
    /// sure the floor is at least margin·I).
    pub fn add_to(
        &self,
        lmi: &mut LmiProblem,
        form: Form,
        margin: f64,
        h1_floor: Option<&Mat<f64>>,
    ) -> Result<Theorem2Vars, LmiError> {
        let n = self.n();
        let nx = self.B.nrows();
        let p = self.C1.nrows();
        let H1 = lmi.symmetric(nx);
        let H3 = lmi.full(n, nx);
        let H2 = match form {
            Form::Full => Some(lmi.symmetric(n)),
            Form::Reduced | Form::Eliminated => None,
        };
        add_h1_bound(lmi, H1, margin, h1_floor)?;
        if let Some(H2) = H2 {
            lmi.add(
                "H2 > 0",
                &BlockMatrix::single(H2.expr()),
                Sense::Psd,
                margin,
            )?;
        }
        let observer_term = match form {
            Form::Reduced | Form::Eliminated => Some(Expr::constant(reduced_observer_term(
                &self.B,
                &self.LB,
                self.lambda,
            ))),
            Form::Full => None,
        };
        for (v, vx) in self.vertices.iter().enumerate() {
            // Sym(A H1 + Bρ H3 + α H1) = Sym(A H1 + Bρ H3) + 2α H1.
            let mut w11 = (Expr::left_mul(&vx.A, H1)
                + Expr::left_mul(&vx.B_rho, H3)
                + self.decay_rate * H1.expr())
            .sym();
            let name = format!("Omega(vertex {v})");
            let z = Expr::left_mul(&self.C1, H1);
            match (form, H2) {
                (Form::Full, Some(H2)) => {
                    let mut om = BlockMatrix::new(&[nx, n, n, p]);
                    om.set(0, 0, w11)
                        .set(1, 0, Expr::constant(-self.B.transpose().to_owned()))
                        .set(1, 1, -Expr::right_mul(H2, &self.LB).sym())
                        .set(2, 1, -H2.expr())
                        .set(2, 2, Expr::identity(n, -self.lambda))
                        .set(3, 0, z)
                        .set(3, 1, Expr::constant(self.C2.clone()))
                        .set(3, 3, Expr::identity(p, -1.0));
                    lmi.add(&name, &om, Sense::Nsd, margin)?;
                }
                _ => {
                    if let Some(r) = &observer_term {
                        w11 = w11 + r.clone();
                    }
                    let mut om = BlockMatrix::new(&[nx, p]);
                    om.set(0, 0, w11)
                        .set(1, 0, z)
                        .set(1, 1, Expr::identity(p, -1.0));
                    lmi.add(&name, &om, Sense::Nsd, margin)?;
                }
            }
        }
        Ok(Theorem2Vars { H1, H2, H3 })
    }
}

/// H1 ⪰ margin·I, or H1 ⪰ floor when a floor is given (the floor then carries the
/// strictness, so no margin is added on top). Shared by every form of Theorem 2.
pub(crate) fn add_h1_bound(
    lmi: &mut LmiProblem,
    H1: Var,
    margin: f64,
    h1_floor: Option<&Mat<f64>>,
) -> Result<(), LmiError> {
    match h1_floor {
        None => lmi.add(
            "H1 > 0",
            &BlockMatrix::single(H1.expr()),
            Sense::Psd,
            margin,
        ),
        Some(f) => lmi.add(
            "H1 >= floor",
            &BlockMatrix::single(H1.expr() - Expr::constant(f.clone())),
            Sense::Psd,
            0.0,
        ),
    }
}

/// (1/λ)·B·(LB)⁻²·Bᵀ: what the observer block leaves in the (1,1) block after the Schur
/// complements, at the optimal H2 = λ·LB (symmetric LB).
pub fn reduced_observer_term(B: &Mat<f64>, LB: &Mat<f64>, lambda: f64) -> Mat<f64> {
    use faer::linalg::solvers::Solve;
    // Y = LB⁻¹ Bᵀ, term = Yᵀ Y / λ (LB symmetric).
    let Y = LB.partial_piv_lu().solve(B.transpose().to_owned());
    (Y.transpose() * &Y) * faer::Scale(1.0 / lambda)
}
