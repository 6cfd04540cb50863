//! Observer gain L = l_b·[0, I] (docs/reproduction.md#paper-case) and controller gain K (docs/synthesis.md#theorem-2 or `synthesis.K`).

use faer::Mat;
use lmi_synth::{Matrix, PlantVertex, SynthesisOptions, Theorem2Data};
use serde::{Deserialize, Serialize};
use train_model::ErrorModel;

use super::SimError;
use crate::scenario::Scenario;

/// report.json's `"synthesis"` (docs/report.md#report-json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SynthesisReport {
    /// The gain used (n rows of 2n).
    pub K: Matrix,
    /// λ of the certificate (None for a given K).
    pub lambda: Option<f64>,
    /// Clarabel's status, or `"given"` when `synthesis.K` was used as is.
    pub status: String,
    /// max Re eig(A + Bρ̂K) at v*.
    pub closed_loop_max_real_eig: f64,
    /// Certificate H1 (when an LMI was solved).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub H1: Option<Matrix>,
    /// Certificate H2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub H2: Option<Matrix>,
    /// Certificate H3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub H3: Option<Matrix>,
    /// Design speed v* of the error model \[m/s\].
    pub v_star_mps: f64,
    /// The controller's ρ̂ the gain was designed for.
    pub rho_hat: Vec<f64>,
}

/// L = l_b·[0_n, I_n] (n × 2n).
pub(crate) fn observer_gain(n: usize, l_b: f64) -> Mat<f64> {
    Mat::from_fn(n, 2 * n, |i, j| if j == n + i { l_b } else { 0.0 })
}

/// The data of Theorem 2's certificate check for a scenario's design point: the one vertex
/// (A(v*), B·diag(ρ̂)), L = l_b·[0, I] as the runner builds it, C1 = I, C2 = 0 and λ, so that a
/// report's (H1, H2, H3, K) can be re-checked in f64 with [`lmi_synth::verify_certificate`]
/// (`cargo xtask synth` and the run page both do).
pub fn certificate_data(
    s: &Scenario,
    em: &ErrorModel,
    vertex: PlantVertex,
    lambda: f64,
) -> Theorem2Data {
    let n = s.n();
    let L = observer_gain(n, s.observer.l_b);
    Theorem2Data {
        vertices: vec![vertex],
        B: em.B.clone(),
        LB: &L * &em.B,
        C1: Mat::identity(2 * n, 2 * n),
        C2: Mat::zeros(2 * n, n),
        lambda,
        decay_rate: 0.0,
    }
}

/// K from Theorem 2 at the single vertex (A(v*), B·diag(ρ̂)), or `synthesis.K` as given.
pub(crate) fn controller_gain(
    s: &Scenario,
    em: &ErrorModel,
    L: &Mat<f64>,
    rho_hat: &[f64],
    v_star: f64,
) -> Result<(SynthesisReport, Vec<f64>), SimError> {
    let vertices = [PlantVertex {
        A: em.A.clone(),
        B_rho: em.B_rho(rho_hat),
    }];
    if let Some(rows) = &s.synthesis.K {
        crate::scenario::check_gain(rows, s.n())?;
        let K = Matrix::from_rows(rows.clone()).map_err(|e| SimError::Invalid {
            field: "synthesis.K".into(),
            value: format!("row {}", e.row),
            expected: e.to_string(),
        })?;
        let check = lmi_synth::verify(&vertices, K.to_faer().as_ref())?;
        let flat = rows.iter().flatten().copied().collect();
        return Ok((
            SynthesisReport {
                K,
                lambda: None,
                status: "given".into(),
                closed_loop_max_real_eig: check.closed_loop_max_real_eig,
                H1: None,
                H2: None,
                H3: None,
                v_star_mps: v_star,
                rho_hat: rho_hat.to_vec(),
            },
            flat,
        ));
    }
    let mut opts = SynthesisOptions::default();
    if let Some(m) = s.synthesis.margin {
        opts.margin = m;
    }
    if let Some(l) = s.synthesis.lambda {
        opts.lambda = Some(l);
    }
    if let Some(o) = &s.synthesis.objective {
        opts.objective = o.clone();
    }
    let LB = L * &em.B;
    let syn = lmi_synth::synthesize(em.B.as_ref(), LB.as_ref(), &vertices, &opts)?;
    let flat = syn.K.rows().into_iter().flatten().collect();
    Ok((
        SynthesisReport {
            K: syn.K,
            lambda: Some(syn.lambda),
            status: syn.status,
            closed_loop_max_real_eig: syn.closed_loop_max_real_eig,
            H1: syn.H1,
            H2: syn.H2,
            H3: syn.H3,
            v_star_mps: v_star,
            rho_hat: rho_hat.to_vec(),
        },
        flat,
    ))
}
