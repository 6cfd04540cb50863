//! The projection (elimination) lemma applied to the reduced Theorem 2 LMI, single vertex.
//!
//! The reduced LMI reads Ψ(H1) + U·H3·Vᵀ + V·H3ᵀ·Uᵀ ≺ 0 with U = [Bρ; 0], V = [I; 0] and
//! Ψ = [[Sym(A H1) + 2αH1 + (1/λ)B(LB)⁻²Bᵀ, H1C1ᵀ], [C1H1, −I]]. By Gahinet & Apkarian's
//! elimination lemma an H3 exists iff N_Uᵀ Ψ N_U ≺ 0 (the condition with V is −I ≺ 0), with
//! N_U = diag(N, I) and N a basis of ker Bρᵀ: an LMI in H1 alone, of size
//! (2n − rank Bρ) + p instead of 2n + p, and without H3's 2n² unknowns. H3 is then rebuilt
//! as H3 = −(σ/2)·Bρᵀ (Finsler), σ = 2·σ*, σ* the smallest value that works.

use crate::lmi::{BlockMatrix, Expr, LmiError, LmiProblem, Sense, Var};
use crate::theorem2::{Theorem2Data, add_h1_bound, reduced_observer_term};
use crate::verify::{VerifyError, sym_eigs};
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};

/// Orthonormal basis of ker Mᵀ (the left null space of M), from an SVD.
pub(crate) fn left_null_space(M: &Mat<f64>) -> Result<Mat<f64>, VerifyError> {
    let svd = M
        .svd()
        .map_err(|_| VerifyError::Eigen("SVD of B_rho".into()))?;
    let s = svd.S().column_vector();
    let smax = (0..s.nrows()).map(|i| s[i]).fold(0.0f64, f64::max);
    let rank = (0..s.nrows())
        .filter(|&i| s[i] > smax * 1e-12 * M.nrows() as f64)
        .count();
    let U = svd.U();
    Ok(U.subcols(rank, M.nrows() - rank).to_owned())
}

/// Ψ(H1) of the module doc (4n×4n for p = 2n) at one vertex, in f64.
pub(crate) fn psi(data: &Theorem2Data, H1: &Mat<f64>) -> Mat<f64> {
    let v = &data.vertices[0];
    let nx = H1.nrows();
    let p = data.C1.nrows();
    let r = reduced_observer_term(&data.B, &data.LB, data.lambda);
    let ah = &v.A * H1;
    let ch = &data.C1 * H1;
    let mut out = Mat::<f64>::zeros(nx + p, nx + p);
    for i in 0..nx {
        for j in 0..nx {
            out[(i, j)] = ah[(i, j)] + ah[(j, i)] + 2.0 * data.decay_rate * H1[(i, j)] + r[(i, j)];
        }
        for k in 0..p {
            out[(nx + k, i)] = ch[(k, i)];
            out[(i, nx + k)] = ch[(k, i)];
        }
    }
    for k in 0..p {
        out[(nx + k, nx + k)] = -1.0;
    }
    out
}

/// Adds H1 ⪰ margin·I (or H1 ⪰ `h1_floor` when given; the caller makes sure the floor is
/// at least margin·I) and N_Uᵀ Ψ_v(H1) N_U ⪯ −margin·I at every vertex v (N from that
/// vertex's Bρ); returns H1. The condition at each vertex is necessary for a common H3;
/// whether one H3 serves all vertices is settled afterwards (stage 2 of `MinCondition`).
pub(crate) fn add_eliminated(
    data: &Theorem2Data,
    lmi: &mut LmiProblem,
    margin: f64,
    h1_floor: Option<&Mat<f64>>,
) -> Result<Var, LmiError> {
    let nx = data.B.nrows();
    let p = data.C1.nrows();
    let H1 = lmi.symmetric(nx);
    add_h1_bound(lmi, H1, margin, h1_floor)?;
    let r = reduced_observer_term(&data.B, &data.LB, data.lambda);
    for (i, v) in data.vertices.iter().enumerate() {
        let N = left_null_space(&v.B_rho).map_err(|_| LmiError::NonFinite {
            constraint: format!("ker B_rho (vertex {i})"),
        })?;
        let Nt = N.transpose().to_owned();
        let w = (Expr::left_mul(&v.A, H1) + data.decay_rate * H1.expr()).sym()
            + Expr::constant(r.clone());
        let w = w.premul(&Nt).postmul(&N);
        let z = Expr::left_mul(&data.C1, H1).postmul(&N);
        let mut om = BlockMatrix::new(&[N.ncols(), p]);
        om.set(0, 0, w)
            .set(1, 0, z)
            .set(1, 1, Expr::identity(p, -1.0));
        let name = if data.vertices.len() == 1 {
            "Omega (H3 eliminated)".to_string()
        } else {
            format!("Omega (H3 eliminated, vertex {i})")
        };
        lmi.add(&name, &om, Sense::Nsd, margin)?;
    }
    Ok(H1)
}

/// H3 = −(σ/2)·Bρᵀ with σ = 2σ*, σ* = λ_max(ŪᵀΨŪ − ŪᵀΨN(NᵀΨN)⁻¹NᵀΨŪ), Ū = U(UᵀU)⁻¹:
/// then Ψ − σUUᵀ ≺ 0, i.e. the reduced LMI holds.
pub(crate) fn rebuild_H3(data: &Theorem2Data, H1: &Mat<f64>) -> Result<Mat<f64>, VerifyError> {
    let v = &data.vertices[0];
    let (nx, n) = v.B_rho.shape();
    let p = data.C1.nrows();
    let ps = psi(data, H1);
    let d = nx + p;
    let U = Mat::from_fn(d, n, |i, j| if i < nx { v.B_rho[(i, j)] } else { 0.0 });
    let N0 = left_null_space(&v.B_rho)?;
    let k = N0.ncols();
    let Nu = Mat::from_fn(d, k + p, |i, j| match (i < nx, j < k) {
        (true, true) => N0[(i, j)],
        (false, false) if i - nx == j - k => 1.0,
        _ => 0.0,
    });
    let utu = U.transpose() * &U;
    let Ubar = utu
        .partial_piv_lu()
        .solve(U.transpose().to_owned())
        .transpose()
        .to_owned();
    let a = Nu.transpose() * &ps * &Nu;
    let b = Nu.transpose() * &ps * &Ubar;
    let c = Ubar.transpose() * &ps * &Ubar;
    // (NᵀΨN) ≺ 0: −(NᵀΨN) has a Cholesky factor.
    let neg = -&a;
    let llt = neg
        .llt(Side::Lower)
        .map_err(|_| VerifyError::Eigen("N_Uᵀ Ψ N_U is not negative definite".into()))?;
    let x = llt.solve(&b);
    // S = c − bᵀ a⁻¹ b = c + bᵀ (−a)⁻¹ b.
    let s = &c + b.transpose() * &x;
    let sig_star = *sym_eigs(&s, "Finsler Schur complement")?
        .last()
        .expect("n ≥ 1");
    let sigma = 2.0 * sig_star.max(0.0);
    Ok(v.B_rho.transpose() * faer::Scale(-0.5 * sigma))
}
