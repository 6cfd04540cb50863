//! Observer gain L = l_b·[0, I] (docs/reproduction.md#paper-case) and controller gain K (docs/synthesis.md#theorem-2 or `synthesis.K`).

use faer::Mat;
use lmi_synth::{Matrix, PlantVertex, SynthesisOptions, Theorem2Data};
use serde::{Deserialize, Serialize};
use train_model::ErrorModel;

use super::SimError;
use crate::config::scenario::Scenario;

/// report.json's `"synthesis"` (docs/report.md#report-json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SynthesisReport {
    /// The gain used (n rows of 2n; of 3n for the drive-aware gain, [`SynthesisReport::drive`]).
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
    /// The drive-aware gain's design (`controller.drive_model` with `"gain"`): K is then
    /// n × 3n on [X; F], H1, H2, H3 are in the design coordinates [X; F/f], and
    /// `closed_loop_max_real_eig` is max Re eig(A_a + B_a K) over the τ̂ vertices.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive: Option<super::drive_gain::DriveGainReport>,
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

/// A reported gain checked again in f64 ([`recheck`]).
#[derive(Clone, Debug)]
pub struct Recheck {
    /// The closed loop at every vertex of the design (one, or one per τ̂ of the drive-aware
    /// gain).
    pub gain: lmi_synth::GainVerification,
    /// Theorem 2's certificate (when the report carries one).
    pub certificate: Option<lmi_synth::Verification>,
}

/// Recomputes the f64 checks of `syn`, the synthesis report of scenario `s` (as
/// `cargo xtask synth` and the run page show them): Re eig of the closed loop at the design's
/// vertices and, when H1, H2, H3 and λ are given, Ω ≺ 0, H1 ≻ 0, H2 ≻ 0. For the drive-aware
/// gain the vertices are the augmented ones (A_a, B_a) at the τ̂ of `syn.drive`, and the
/// certificate is checked in its design coordinates (K̄ = K·diag(1, f)).
pub fn recheck(s: &Scenario, syn: &SynthesisReport) -> Result<Recheck, String> {
    let model =
        train_model::TrainModel::new(&s.train, &s.track, &s.rho()).map_err(|e| e.to_string())?;
    let em = model.error_model(syn.v_star_mps);
    let plant = PlantVertex {
        A: em.A.clone(),
        B_rho: em.B_rho(&syn.rho_hat),
    };
    let K = syn.K.to_faer();
    let vertices = match &syn.drive {
        Some(d) => {
            lmi_synth::drive::drive_vertices(std::slice::from_ref(&plant), &d.tau_vertices_s, 256)
                .map_err(|e| format!("drive-aware vertices: {e}"))?
        }
        None => vec![plant.clone()],
    };
    let gain =
        lmi_synth::verify(&vertices, K.as_ref()).map_err(|e| format!("verification: {e}"))?;
    let certificate = match (&syn.H1, &syn.H2, &syn.H3, syn.lambda) {
        (Some(H1), Some(H2), Some(H3), Some(lambda)) => {
            let (data, Kc) = match &syn.drive {
                Some(d) => {
                    let n = s.n();
                    let LB = &observer_gain(n, s.observer.l_b) * &em.B;
                    let data = lmi_synth::drive::drive_theorem2_data(
                        em.B.as_ref(),
                        LB.as_ref(),
                        &vertices,
                        lambda,
                    );
                    let f = &d.force_scale;
                    let Kbar = Mat::from_fn(n, 3 * n, |i, j| {
                        K[(i, j)] * if j < 2 * n { 1.0 } else { f[j - 2 * n] }
                    });
                    (data, Kbar)
                }
                None => (certificate_data(s, &em, plant, lambda), K.clone()),
            };
            Some(
                lmi_synth::verify_certificate(
                    &data,
                    &H1.to_faer(),
                    &H2.to_faer(),
                    &H3.to_faer(),
                    &Kc,
                )
                .map_err(|e| format!("verification: {e}"))?,
            )
        }
        _ => None,
    };
    Ok(Recheck { gain, certificate })
}

/// K from Theorem 2 at the single vertex (A(v*), B·diag(ρ̂)), or `synthesis.K` as given.
pub(crate) fn controller_gain(
    s: &Scenario,
    em: &ErrorModel,
    L: &Mat<f64>,
    rho_hat: &[f64],
    v_star: f64,
) -> Result<(SynthesisReport, Vec<f64>), SimError> {
    let drive = s.drive_gain();
    let (taus, vertices) = match drive {
        Some(d) => {
            let (t, v) = super::drive_gain::vertices(d, em, rho_hat)?;
            (Some(t), v)
        }
        None => (
            None,
            vec![PlantVertex {
                A: em.A.clone(),
                B_rho: em.B_rho(rho_hat),
            }],
        ),
    };
    // Filled in by the caller once the predictive law is checked.
    let drive_report = taus.map(|t| super::drive_gain::DriveGainReport {
        tau_vertices_s: t,
        force_scale: super::drive_gain::scale(em),
        horizon_s: 0.0,
        sampled_loop_spectral_radius: f64::NAN,
    });
    if let Some(rows) = &s.synthesis.K {
        crate::config::scenario::check_gain(rows, s.n(), s.gain_columns())?;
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
                drive: drive_report,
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
    let syn = match drive {
        Some(_) => super::drive_gain::synthesize(em, &LB, &vertices, &opts)?,
        None => lmi_synth::synthesize(em.B.as_ref(), LB.as_ref(), &vertices, &opts)?,
    };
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
            drive: drive_report,
        },
        flat,
    ))
}
