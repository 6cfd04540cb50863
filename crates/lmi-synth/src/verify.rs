//! f64 verification of a gain and of a Theorem 2 certificate, in the caller's coordinates.

use crate::theorem2::{PlantVertex, Theorem2Data};
use faer::{Mat, MatRef, Side};
use serde::{Deserialize, Serialize};

/// Closed-loop figures of a gain K over a set of vertices.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GainVerification {
    /// Eigenvalues (re, im) of A + Bρ K at every vertex, in vertex order.
    pub eigs: Vec<Vec<[f64; 2]>>,
    /// max Re eig(A + BρK) at every vertex.
    pub max_real_eig: Vec<f64>,
    /// Largest of those.
    pub closed_loop_max_real_eig: f64,
    /// Whether every vertex is Hurwitz.
    pub stable: bool,
}

/// Figures of a Theorem 2 certificate, computed on the full 6n×6n Ω.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Verification {
    /// max over vertices of λ_max(Ω).
    pub omega_max_eig: f64,
    /// The round-off allowance: λ_max(Ω) must be below −omega_tolerance
    /// (dimension·ε·‖Ω‖_F, so that negativity is not an artefact of rounding).
    pub omega_tolerance: f64,
    /// λ_min(H1).
    pub H1_min_eig: f64,
    /// λ_min(H2).
    pub H2_min_eig: f64,
    /// Closed loop.
    pub gain: GainVerification,
    /// All of: Ω ≺ 0 at every vertex, H1 ≻ 0, H2 ≻ 0, every vertex Hurwitz.
    pub passed: bool,
}

/// Errors of the linear algebra behind the verification.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum VerifyError {
    /// Shapes that do not fit together.
    #[error("{what}: shape {rows}×{cols}, expected {exp_rows}×{exp_cols}")]
    Shape {
        /// Which matrix.
        what: String,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
        /// Rows expected.
        exp_rows: usize,
        /// Columns expected.
        exp_cols: usize,
    },
    /// faer's eigenvalue iteration did not converge (or the input had NaN/∞).
    #[error("eigenvalue computation failed for {0} (non-finite entries?)")]
    Eigen(String),
}

fn check_shape(what: &str, m: MatRef<'_, f64>, r: usize, c: usize) -> Result<(), VerifyError> {
    if m.shape() != (r, c) {
        return Err(VerifyError::Shape {
            what: what.into(),
            rows: m.nrows(),
            cols: m.ncols(),
            exp_rows: r,
            exp_cols: c,
        });
    }
    Ok(())
}

/// Eigenvalues of A + Bρ·K at every vertex: the check a user-given K gets.
///
/// ```
/// use faer::mat;
/// use lmi_synth::{verify, PlantVertex};
/// let v = PlantVertex { A: mat![[0.0, 1.0], [0.0, 0.0]], B_rho: mat![[0.0], [1.0]] };
/// let g = verify(&[v], mat![[-1.0, -2.0]].as_ref()).unwrap();
/// assert!(g.stable && (g.closed_loop_max_real_eig + 1.0).abs() < 1e-6);
/// ```
pub fn verify(
    vertices: &[PlantVertex],
    K: MatRef<'_, f64>,
) -> Result<GainVerification, VerifyError> {
    let mut eigs = Vec::with_capacity(vertices.len());
    let mut max_real_eig = Vec::with_capacity(vertices.len());
    for (i, v) in vertices.iter().enumerate() {
        let nx = v.A.nrows();
        check_shape(&format!("vertex {i}: A"), v.A.as_ref(), nx, nx)?;
        check_shape(
            &format!("vertex {i}: B_rho"),
            v.B_rho.as_ref(),
            nx,
            K.nrows(),
        )?;
        check_shape("K", K, v.B_rho.ncols(), nx)?;
        let acl = &v.A + &v.B_rho * K;
        let ev = acl
            .eigenvalues()
            .map_err(|_| VerifyError::Eigen(format!("A + B_rho K at vertex {i}")))?;
        let ev: Vec<[f64; 2]> = ev.iter().map(|z| [z.re, z.im]).collect();
        if ev.iter().any(|z| !z[0].is_finite() || !z[1].is_finite()) {
            return Err(VerifyError::Eigen(format!("A + B_rho K at vertex {i}")));
        }
        max_real_eig.push(ev.iter().map(|z| z[0]).fold(f64::NEG_INFINITY, f64::max));
        eigs.push(ev);
    }
    let m = max_real_eig
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(GainVerification {
        eigs,
        max_real_eig,
        closed_loop_max_real_eig: m,
        stable: m < 0.0,
    })
}

/// Symmetric eigenvalues (ascending).
pub(crate) fn sym_eigs(m: &Mat<f64>, what: &str) -> Result<Vec<f64>, VerifyError> {
    let s = Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    let ev = s
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| VerifyError::Eigen(what.into()))?;
    if ev.iter().any(|x| !x.is_finite()) {
        return Err(VerifyError::Eigen(what.into()));
    }
    Ok(ev)
}

/// The full Ω of docs/synthesis.md#theorem-2 (6n×6n for C1 = I) at one vertex, without decay-rate term.
pub fn omega(
    data: &Theorem2Data,
    v: &PlantVertex,
    H1: &Mat<f64>,
    H2: &Mat<f64>,
    H3: &Mat<f64>,
) -> Mat<f64> {
    let n = data.n();
    let nx = data.B.nrows();
    let p = data.C1.nrows();
    let d = nx + 2 * n + p;
    let mut om = Mat::<f64>::zeros(d, d);
    let w = &v.A * H1 + &v.B_rho * H3;
    let s2 = H2 * &data.LB;
    let ch = &data.C1 * H1;
    let (x, e, f, z) = (0, nx, nx + n, nx + 2 * n);
    for i in 0..nx {
        for j in 0..nx {
            om[(x + i, x + j)] = w[(i, j)] + w[(j, i)];
        }
        for j in 0..n {
            om[(x + i, e + j)] = -data.B[(i, j)];
            om[(e + j, x + i)] = -data.B[(i, j)];
        }
        for k in 0..p {
            om[(z + k, x + i)] = ch[(k, i)];
            om[(x + i, z + k)] = ch[(k, i)];
        }
    }
    for i in 0..n {
        for j in 0..n {
            om[(e + i, e + j)] = -(s2[(i, j)] + s2[(j, i)]);
            om[(f + i, e + j)] = -H2[(i, j)];
            om[(e + j, f + i)] = -H2[(i, j)];
        }
        om[(f + i, f + i)] = -data.lambda;
        for k in 0..p {
            om[(z + k, e + i)] = data.C2[(k, i)];
            om[(e + i, z + k)] = data.C2[(k, i)];
        }
    }
    for k in 0..p {
        om[(z + k, z + k)] = -1.0;
    }
    om
}

/// Verifies a certificate (H1, H2, H3) and K for `data`, in its coordinates.
pub fn verify_certificate(
    data: &Theorem2Data,
    H1: &Mat<f64>,
    H2: &Mat<f64>,
    H3: &Mat<f64>,
    K: &Mat<f64>,
) -> Result<Verification, VerifyError> {
    let n = data.n();
    let nx = data.B.nrows();
    check_shape("H1", H1.as_ref(), nx, nx)?;
    check_shape("H2", H2.as_ref(), n, n)?;
    check_shape("H3", H3.as_ref(), n, nx)?;
    let mut omega_max_eig = f64::NEG_INFINITY;
    let mut omega_tolerance: f64 = 0.0;
    let mut omega_ok = true;
    for (i, v) in data.vertices.iter().enumerate() {
        let om = omega(data, v, H1, H2, H3);
        let ev = sym_eigs(&om, &format!("Omega at vertex {i}"))?;
        let top = *ev.last().expect("Ω is not empty");
        let tol = om.nrows() as f64 * f64::EPSILON * om.norm_l2();
        omega_ok &= top < -tol;
        omega_max_eig = omega_max_eig.max(top);
        omega_tolerance = omega_tolerance.max(tol);
    }
    let H1_min_eig = sym_eigs(H1, "H1")?[0];
    let H2_min_eig = sym_eigs(H2, "H2")?[0];
    let gain = verify(&data.vertices, K.as_ref())?;
    let passed = omega_ok && H1_min_eig > 0.0 && H2_min_eig > 0.0 && gain.stable;
    Ok(Verification {
        omega_max_eig,
        omega_tolerance,
        H1_min_eig,
        H2_min_eig,
        gain,
        passed,
    })
}
