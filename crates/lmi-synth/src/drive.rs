//! Theorem 2 on the design model augmented with the drive's lag (docs/synthesis.md#drive-aware).
//!
//! With the drive τ̂·Ḟ = u − F (per unit, F the force before the fault scaling ρ̂), the error
//! model Ẋ = A X + Bρ F + B d becomes, in the state z = [X; F] (3n),
//!
//! ```text
//! ż = A_a z + B_a u + B_d d,   A_a = [[A, Bρ], [0, −T̂⁻¹]],   B_a = [0; T̂⁻¹],   B_d = [B; 0],
//! ```
//!
//! T̂ = diag(τ̂). Theorem 2 is solved for (A_a, B_a) with the disturbance channel B_d, the
//! observer's L·B unchanged (the observer sees X only: L_a = [L, 0], L_a·B_d = L·B) and the
//! performance output Z = [I, 0]·z = X, as in the paper. K = [K_X, K_F] is n×3n.

use crate::error::SynthError;
use crate::matrix::Matrix;
use crate::synth::{Synthesis, SynthesisOptions, check_shapes, shape, synthesize_with};
use crate::theorem2::{PlantVertex, Theorem2Data};
use crate::verify::verify;
use faer::{Mat, MatRef};

fn invalid(field: &str, reason: String) -> SynthError {
    SynthError::InvalidInput {
        field: field.into(),
        reason,
    }
}

fn check_tau(tau: &[f64], n: usize, field: &str) -> Result<(), SynthError> {
    if tau.len() != n {
        return Err(invalid(
            field,
            format!("{} entries, expected n = {n}", tau.len()),
        ));
    }
    for (i, t) in tau.iter().enumerate() {
        if !(t.is_finite() && *t > 0.0) {
            return Err(invalid(
                &format!("{field}[{i}]"),
                format!("{t}, expected a time constant > 0 s"),
            ));
        }
    }
    Ok(())
}

/// The design model (A, Bρ) (2n×2n, 2n×n) augmented with the lag τ̂ (per unit, s):
/// (A_a, B_a) = ([[A, Bρ], [0, −T̂⁻¹]], [0; T̂⁻¹]) (3n×3n, 3n×n).
///
/// ```
/// use faer::mat;
/// use lmi_synth::{PlantVertex, drive::augment};
/// let v = PlantVertex { A: mat![[0.0, 1.0], [0.0, 0.0]], B_rho: mat![[0.0], [0.5]] };
/// let a = augment(&v, &[0.25]).unwrap();
/// assert_eq!((a.A[(1, 2)], a.A[(2, 2)], a.B_rho[(2, 0)]), (0.5, -4.0, 4.0));
/// ```
pub fn augment(v: &PlantVertex, tau: &[f64]) -> Result<PlantVertex, SynthError> {
    let n = v.B_rho.ncols();
    if v.A.shape() != (2 * n, 2 * n) || v.B_rho.nrows() != 2 * n {
        return Err(invalid(
            "vertex",
            format!(
                "A {}×{}, B_rho {}×{}: expected 2n×2n and 2n×n",
                v.A.nrows(),
                v.A.ncols(),
                v.B_rho.nrows(),
                n
            ),
        ));
    }
    check_tau(tau, n, "tau")?;
    let nx = 2 * n;
    let A = Mat::from_fn(3 * n, 3 * n, |i, j| match (i < nx, j < nx) {
        (true, true) => v.A[(i, j)],
        (true, false) => v.B_rho[(i, j - nx)],
        (false, false) if i == j => -1.0 / tau[i - nx],
        _ => 0.0,
    });
    let B_rho = Mat::from_fn(3 * n, n, |i, j| {
        if i >= nx && i - nx == j {
            1.0 / tau[j]
        } else {
            0.0
        }
    });
    Ok(PlantVertex { A, B_rho })
}

/// The corners of the box τ̂ ∈ Π[lo_i, hi_i] (a unit with lo_i = hi_i contributes one value),
/// for [`drive_vertices`]. A_a and B_a are affine in 1/τ̂_i, which is monotone in τ̂_i, so a
/// certificate at these corners covers the whole box. For one time constant shared by all
/// units, pass `vec![lo, hi]` to [`drive_vertices`] instead (two vertices, the segment between).
///
/// ```
/// let c = lmi_synth::drive::tau_box(&[0.1, 0.3], &[0.6, 0.3]).unwrap();
/// assert_eq!(c, vec![vec![0.1, 0.3], vec![0.6, 0.3]]);
/// ```
pub fn tau_box(lo: &[f64], hi: &[f64]) -> Result<Vec<Vec<f64>>, SynthError> {
    let n = lo.len();
    check_tau(lo, n, "tau_lo")?;
    check_tau(hi, n, "tau_hi")?;
    for i in 0..n {
        if lo[i] > hi[i] {
            return Err(invalid(
                &format!("tau_lo[{i}]"),
                format!("{} > tau_hi[{i}] = {}, expected lo ≤ hi", lo[i], hi[i]),
            ));
        }
    }
    let mut out = vec![Vec::with_capacity(n)];
    for i in 0..n {
        let ends: &[f64] = if lo[i] < hi[i] {
            &[lo[i], hi[i]]
        } else {
            &[lo[i]]
        };
        out = out
            .into_iter()
            .flat_map(|c| {
                ends.iter().map(move |&t| {
                    let mut c = c.clone();
                    c.push(t);
                    c
                })
            })
            .collect();
    }
    Ok(out)
}

/// Every plant vertex (A, Bρ) (for example from [`robust_vertices`](crate::robust_vertices):
/// ρ̂ and v*) augmented with every τ̂ of `taus` (for example from [`tau_box`]): the vertices
/// of the robust drive-aware synthesis, plant-major. Errors: an empty list, a τ̂ of the
/// wrong length or ≤ 0, or more than `max_vertices` products.
pub fn drive_vertices(
    plant: &[PlantVertex],
    taus: &[Vec<f64>],
    max_vertices: usize,
) -> Result<Vec<PlantVertex>, SynthError> {
    if plant.is_empty() || taus.is_empty() {
        return Err(invalid(
            if plant.is_empty() { "vertices" } else { "taus" },
            "empty, expected at least one".into(),
        ));
    }
    let count = plant.len() as u128 * taus.len() as u128;
    if count > max_vertices as u128 {
        return Err(SynthError::TooManyVertices {
            count,
            limit: max_vertices,
        });
    }
    let mut out = Vec::with_capacity(count as usize);
    for v in plant {
        for t in taus {
            out.push(augment(v, t)?);
        }
    }
    Ok(out)
}

/// f_j = 2^round(log₂(1/‖B e_j‖)), the force scale of unit j (for the train ≈ m_j): the
/// drive-aware LMI is solved in the design coordinates z̄ = [X; F/f] (see [`synthesize_drive`]).
pub fn force_scale(B: MatRef<'_, f64>) -> Vec<f64> {
    (0..B.ncols())
        .map(|j| {
            let norm = (0..B.nrows())
                .map(|r| B[(r, j)].powi(2))
                .sum::<f64>()
                .sqrt();
            pow2(1.0 / norm)
        })
        .collect()
}

/// The augmented vertices in the design coordinates z̄ = [X; F/f] = D⁻¹z,
/// D = diag(1, …, 1, f): Ā = D⁻¹A_aD, B̄_a = D⁻¹B_a (B_d and C1 are unchanged).
fn to_design(vertices: &[PlantVertex], f: &[f64]) -> Vec<PlantVertex> {
    let n = f.len();
    let d = |i: usize| if i < 2 * n { 1.0 } else { f[i - 2 * n] };
    vertices
        .iter()
        .map(|v| PlantVertex {
            A: Mat::from_fn(3 * n, 3 * n, |i, j| v.A[(i, j)] * d(j) / d(i)),
            B_rho: Mat::from_fn(3 * n, n, |i, j| v.B_rho[(i, j)] / d(i)),
        })
        .collect()
}

/// The data of the drive-aware Theorem 2 in the design coordinates [X; F/f] for augmented
/// `vertices` (from [`drive_vertices`], caller's coordinates): B_d = [B; 0] (3n×n), L·B as
/// given, C1 = [I_2n, 0] (Z = X), C2 = 0, λ, no decay rate. A reported certificate
/// (H1, H2, H3 of [`synthesize_drive`], which are in these coordinates) re-checks with
/// [`verify_certificate`](crate::verify_certificate)`(&data, H1, H2, H3, K̄)`, K̄ = K·diag(1, …, 1, f).
pub fn drive_theorem2_data(
    B: MatRef<'_, f64>,
    LB: MatRef<'_, f64>,
    vertices: &[PlantVertex],
    lambda: f64,
) -> Theorem2Data {
    let n = LB.nrows();
    Theorem2Data {
        vertices: to_design(vertices, &force_scale(B)),
        B: augmented_disturbance(B),
        LB: LB.to_owned(),
        C1: performance_output(n),
        C2: Mat::zeros(2 * n, n),
        lambda,
        decay_rate: 0.0,
    }
}

/// B_d = [B; 0]: the disturbance enters the velocity equations only.
fn augmented_disturbance(B: MatRef<'_, f64>) -> Mat<f64> {
    let (nx, n) = B.shape();
    Mat::from_fn(nx + n, n, |i, j| if i < nx { B[(i, j)] } else { 0.0 })
}

/// C1 = [I_2n, 0]: Z = X, the paper's performance output (the force is not penalised: its
/// units are N, and ‖F‖/‖ḋ‖ is of order 1/(L·B), which no small λ could bound).
fn performance_output(n: usize) -> Mat<f64> {
    Mat::from_fn(2 * n, 3 * n, |i, j| if i == j { 1.0 } else { 0.0 })
}

/// Theorem 2 on the drive-aware design model (module docs, docs/synthesis.md#drive-aware):
/// one certificate, hence one K = [K_X, K_F] (n×3n), for every augmented vertex, verified in
/// f64 on the full Ω of the augmented data ([`drive_theorem2_data`]) with
/// Re eig(A_a + B_a K) < 0 at every vertex. `B` is the error model's disturbance input
/// (2n×n), `LB` = L·B (n×n). Infeasible → [`SynthError::Infeasible`], as for [`synthesize`](crate::synthesize).
///
/// The LMI is solved in the design coordinates z̄ = [X; F/f] ([`force_scale`]; for the train
/// F/f is the drive's force as an acceleration), so that the objective's floor
/// H1 ⪰ h1_min·I and its gain bound weigh every state alike; in the caller's coordinates the
/// F block of H1 would be of order f² larger (N²), which also drowns the round-off allowance
/// of the f64 check. Returned: K = K̄·D⁻¹ in the caller's coordinates (N per m, per m/s and
/// per N); H1, H2, H3, the objective and the Ω check in the design coordinates (D is a power
/// of two per state, so Ω there is an exact congruence of the caller's); the closed-loop
/// eigenvalues (similarity-invariant) checked again with the returned K on the caller's
/// vertices.
///
/// ```
/// use faer::mat;
/// use lmi_synth::{PlantVertex, SynthesisOptions, drive};
/// // One 65 t unit (ẍ = F/m), drive lag τ̂ ∈ [0.2, 0.4] s, observer L·B = 3·10⁴/m.
/// let m = 65e3;
/// let v = PlantVertex { A: mat![[0.0, 1.0], [0.0, 0.0]], B_rho: mat![[0.0], [1.0 / m]] };
/// let taus = drive::tau_box(&[0.2], &[0.4]).unwrap();
/// let vertices = drive::drive_vertices(&[v], &taus, 16).unwrap();
/// let (B, LB) = (mat![[0.0], [1.0 / m]], mat![[3e4 / m]]);
/// let s = drive::synthesize_drive(B.as_ref(), LB.as_ref(), &vertices, &SynthesisOptions::default()).unwrap();
/// assert_eq!((s.K.nrows(), s.K.ncols(), s.n_vertices), (1, 3, 2));
/// assert!(s.verification.passed && s.closed_loop_max_real_eig < -1.0);
/// ```
pub fn synthesize_drive(
    B: MatRef<'_, f64>,
    LB: MatRef<'_, f64>,
    vertices: &[PlantVertex],
    opts: &SynthesisOptions,
) -> Result<Synthesis, SynthError> {
    let n = LB.nrows();
    shape(B, "B", 2 * n, n)?;
    let Bd = augmented_disturbance(B);
    check_shapes(Bd.as_ref(), LB, vertices, 3 * n)?;
    let f = force_scale(B);
    let design = to_design(vertices, &f);
    let mut s = synthesize_with(
        Bd.as_ref(),
        LB,
        &design,
        performance_output(n).as_ref(),
        opts,
    )?;
    let Kbar = s.K.to_faer();
    let K = Mat::from_fn(n, 3 * n, |i, j| {
        Kbar[(i, j)] / if j < 2 * n { 1.0 } else { f[j - 2 * n] }
    });
    let gain = verify(vertices, K.as_ref())?;
    if !gain.stable {
        let mut verification = s.verification.clone();
        verification.gain = gain;
        verification.passed = false;
        return Err(SynthError::VerificationFailed {
            report: s.solver.clone(),
            verification: Box::new(verification),
        });
    }
    s.closed_loop_max_real_eig = gain.closed_loop_max_real_eig;
    s.closed_loop_eigs = gain.eigs[0].clone();
    s.K = Matrix::from_faer(K.as_ref());
    Ok(s)
}

fn pow2(x: f64) -> f64 {
    if x.is_finite() && x > 0.0 {
        2f64.powi(x.log2().round() as i32)
    } else {
        1.0
    }
}
