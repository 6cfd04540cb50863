//! The drive-aware gain of `controller.drive_model` with `"gain"` (docs/synthesis.md#drive-aware):
//! K = [K_X, K_F] (n × 3n) from Theorem 2 on the design model augmented with the lag
//! τ̂·Ḟ = u − F (robust over `robust_time_constant_s` by vertices when given), and the
//! predictive law that the sampled loop runs,
//!
//! ```text
//! ũ[k] = K·Φ_Δ·[X_m[k]; F̃[k]] + Σ_{j=1..Q+1} K·Ψ_j·ũ[k−j],   Δ = d·T_s + L̂ = Q·T_s + r,
//! ```
//!
//! ũ the feedback part of the command (after the limiter, less the feed-forward part) and F̃ the
//! force it is modelled to give (a [`dobc::DriveModel`] fed ũ). For an exact model the law acts
//! on the state z(t_k + Δ) that the command meets ([`lmi_synth::predictor`]). The sampled loop of
//! the law on the nominal design model is checked in f64: its spectral radius must be below 1.

use faer::Mat;
use lmi_synth::drive::{augment, drive_vertices, force_scale};
use lmi_synth::predictor::{DrivePredictor, sampled_loop};
use lmi_synth::{PlantVertex, SynthesisOptions};
use serde::{Deserialize, Serialize};
use train_model::ErrorModel;

use super::SimError;
use crate::blocks::drive_model::DriveModelParams;
use crate::config::scenario::Scenario;

/// More τ̂ × plant vertices than this is refused (the robust design has 2 per plant vertex).
const MAX_VERTICES: usize = 256;

/// report.json's `synthesis.drive`: what the drive-aware gain was designed for and how its
/// sampled loop was checked (absent without `"gain"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriveGainReport {
    /// The τ̂ vectors of the LMI's vertices \[s\] (one: the nominal design; two: the ends of
    /// `robust_time_constant_s`).
    pub tau_vertices_s: Vec<Vec<f64>>,
    /// f_j of the design coordinates [X; F/f] in which H1, H2, H3 are reported
    /// (`lmi_synth::drive::force_scale`; re-check with K̄ = K·diag(1, f)).
    pub force_scale: Vec<f64>,
    /// Δ = d·T_s + L̂, the predictor's horizon \[s\].
    pub horizon_s: f64,
    /// Spectral radius of the sampled closed loop of the predictive law on the nominal
    /// design model (< 1).
    pub sampled_loop_spectral_radius: f64,
}

/// The predictive law, flat, for the sampled loop.
#[derive(Clone, Debug)]
pub(crate) struct DriveLaw {
    /// K·Φ_Δ, row-major n × 3n.
    pub(crate) K_z: Vec<f64>,
    /// K·Ψ_j for j = 1..=Q+1, each row-major n × n, one after the other.
    pub(crate) K_past: Vec<f64>,
    /// Q + 1.
    pub(crate) history: usize,
    /// The model of the feedback part's force F̃, at rest (each run starts from a copy).
    pub(crate) model: dobc::DriveModel,
}

/// The augmented vertices of the design: (A(v*), Bρ̂) with every τ̂ of the report.
pub(crate) fn vertices(
    d: &DriveModelParams,
    em: &ErrorModel,
    rho_hat: &[f64],
) -> Result<(Vec<Vec<f64>>, Vec<PlantVertex>), SimError> {
    let n = rho_hat.len();
    let taus = match d.robust_time_constant_s {
        Some([lo, hi]) if lo < hi => vec![vec![lo; n], vec![hi; n]],
        _ => vec![(0..n).map(|i| d.tau(i)).collect()],
    };
    let plant = PlantVertex {
        A: em.A.clone(),
        B_rho: em.B_rho(rho_hat),
    };
    let v = drive_vertices(std::slice::from_ref(&plant), &taus, MAX_VERTICES)?;
    Ok((taus, v))
}

/// K from the drive-aware Theorem 2 (caller's units: N/m, N·s/m, N/N).
pub(crate) fn synthesize(
    em: &ErrorModel,
    LB: &Mat<f64>,
    vertices: &[PlantVertex],
    opts: &SynthesisOptions,
) -> Result<lmi_synth::Synthesis, SimError> {
    Ok(lmi_synth::drive::synthesize_drive(
        em.B.as_ref(),
        LB.as_ref(),
        vertices,
        opts,
    )?)
}

/// The force scale of the design coordinates.
pub(crate) fn scale(em: &ErrorModel) -> Vec<f64> {
    force_scale(em.B.as_ref())
}

/// The predictive law of `K` (row-major n × 3n) on the nominal design (τ̂, L̂ of `s`'s drive
/// model, ρ̂, v*), with the sampled loop's spectral radius; a radius ≥ 1 is
/// [`SimError::SampledLoop`].
pub(crate) fn law(
    s: &Scenario,
    d: &DriveModelParams,
    em: &ErrorModel,
    rho_hat: &[f64],
    K: &[f64],
) -> Result<(DriveLaw, f64, f64), SimError> {
    let n = rho_hat.len();
    if K.len() != 3 * n * n {
        return Err(SimError::Invalid {
            field: "synthesis.K".into(),
            value: format!("{} entries", K.len()),
            expected: format!("n × 3n = {} (the drive-aware gain)", 3 * n * n),
        });
    }
    let c = s
        .controller
        .as_ref()
        .expect("a drive model is in a controller");
    let tau: Vec<f64> = (0..n).map(|i| d.tau(i)).collect();
    let nominal = augment(
        &PlantVertex {
            A: em.A.clone(),
            B_rho: em.B_rho(rho_hat),
        },
        &tau,
    )?;
    // Validated: every unit has the same L̂.
    let l_hat = d.delay(0);
    let delay = c.delay_samples as usize;
    let pred = DrivePredictor::new(&nominal, c.period_s, l_hat, delay)?;
    let Km = Mat::from_fn(n, 3 * n, |i, j| K[i * 3 * n + j]);
    let law = pred.law(Km.as_ref());
    let radius = sampled_loop(&pred.model, &pred.model, &law)?.spectral_radius;
    if radius.is_nan() || radius >= 1.0 {
        return Err(SimError::SampledLoop { radius });
    }
    let coeffs = (0..n)
        .map(|i| dobc::DriveCoefficients::new(tau[i], l_hat, c.period_s, delay))
        .collect::<Result<Vec<_>, _>>()?;
    let model = dobc::DriveModel::new(&coeffs)?;
    let history = law.K_past.len();
    debug_assert_eq!(history, coeffs[0].delay_samples + 1);
    debug_assert!(model.history_len() >= history);
    let K_z = (0..n)
        .flat_map(|i| (0..3 * n).map(move |j| (i, j)))
        .map(|(i, j)| law.K_z[(i, j)])
        .collect();
    let K_past = law
        .K_past
        .iter()
        .flat_map(|P| (0..n).flat_map(move |i| (0..n).map(move |j| P[(i, j)])))
        .collect();
    let horizon = delay as f64 * c.period_s + l_hat;
    Ok((
        DriveLaw {
            K_z,
            K_past,
            history,
            model,
        },
        horizon,
        radius,
    ))
}
