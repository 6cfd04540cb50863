//! Test plants: the paper case from train-model (docs/model.md#error-model, docs/reproduction.md#paper-case) and repeated-mass variants.
#![allow(dead_code)]

use faer::Mat;
use lmi_synth::PlantVertex;
use proptest::prelude::*;
use train_model::{TrackParams, TrainModel, TrainParams};

/// Cruise speed of the paper's trapezoid (docs/model.md#profiles).
pub fn v_cruise() -> f64 {
    let (a, t, d) = (0.8f64, 150.0f64, 2265.3f64);
    (a * t - ((a * t).powi(2) - 4.0 * a * d).sqrt()) / 2.0
}

/// Train model with the paper's parameters and these masses and ρ.
pub fn model(masses: &[f64], rho: &[f64]) -> TrainModel {
    let train: TrainParams = serde_json::from_value(serde_json::json!({
        "masses_kg": masses, "davis_a": 2.031, "davis_b": 0.0622, "davis_c": 0.00187,
        "coupler_stiffness": 80000, "spacing_m": 46.6, "g": 9.8
    }))
    .unwrap();
    let track: TrackParams = serde_json::from_value(serde_json::json!({
        "curve_length_m": 1000, "curve_angle_rad": 2.0943951, "slope_rad": 0.0087266,
        "tunnel_length_m": 5000
    }))
    .unwrap();
    TrainModel::new(&train, &track, rho).unwrap()
}

/// (B, LB = 3e4·M⁻¹, vertex at v*) for n units: paper masses and ρ = (1, 0.8, 0.6) repeated.
pub fn paper_like(n: usize, v_star: f64) -> (Mat<f64>, Mat<f64>, PlantVertex) {
    let base = [9.58e4, 9.56e4, 9.58e4];
    let rb = [1.0, 0.8, 0.6];
    let m: Vec<f64> = (0..n).map(|i| base[i % 3]).collect();
    let rho: Vec<f64> = (0..n).map(|i| rb[i % 3]).collect();
    let em = model(&m, &rho).error_model(v_star);
    let LB = Mat::from_fn(n, n, |i, j| if i == j { 3e4 / m[i] } else { 0.0 });
    let B_rho = em.B_rho(&rho);
    (
        em.B.clone(),
        LB,
        PlantVertex {
            A: em.A.clone(),
            B_rho,
        },
    )
}

/// Train-like plants (docs/model.md#error-model with random masses, stiffness, damping, faults, speed).
pub fn train_like(
    m: &[f64],
    kappa: f64,
    b: f64,
    rho: &[f64],
    lb: f64,
) -> (Mat<f64>, Mat<f64>, PlantVertex) {
    let n = m.len();
    let mut A = Mat::<f64>::zeros(2 * n, 2 * n);
    let mut B = Mat::<f64>::zeros(2 * n, n);
    for i in 0..n {
        A[(i, n + i)] = 1.0;
        let k = kappa / m[i];
        if i > 0 {
            A[(n + i, i - 1)] = k;
            A[(n + i, i)] -= k;
        }
        if i + 1 < n {
            A[(n + i, i + 1)] = k;
            A[(n + i, i)] -= k;
        }
        A[(n + i, n + i)] = -b;
        B[(n + i, i)] = 1.0 / m[i];
    }
    let B_rho = Mat::from_fn(2 * n, n, |i, j| B[(i, j)] * rho[j]);
    let LB = Mat::from_fn(n, n, |i, j| if i == j { lb / m[i] } else { 0.0 });
    (B, LB, PlantVertex { A, B_rho })
}

pub fn train_case() -> impl Strategy<Value = (Vec<f64>, f64, f64, Vec<f64>, f64)> {
    (1usize..=4).prop_flat_map(|n| {
        (
            prop::collection::vec(5e4f64..2e5, n),
            2e4f64..2e5,
            0.01f64..0.2,
            prop::collection::vec(0.5f64..1.0, n),
            1e4f64..1e5,
        )
    })
}

/// The robust two-unit case: masses (9.58e4, 9.56e4) kg, ρ̂ ∈ [0.6, 1] × [0.8, 1] and
/// v* ∈ [10, 22] m/s, so 8 vertices (`robust_vertices`, 64 grid points per speed), and
/// LB = diag(3e4/m_i). Returns (B, LB, vertices).
pub fn robust_n2() -> (Mat<f64>, Mat<f64>, Vec<PlantVertex>) {
    let m = [9.58e4, 9.56e4];
    let model = model(&m, &[1.0, 1.0]);
    let Bu = model.error_model(10.0).B.clone();
    let vertices = lmi_synth::robust_vertices(
        Bu.as_ref(),
        &[0.6, 0.8],
        [10.0, 22.0],
        |v| model.error_model(v).A.clone(),
        64,
    )
    .unwrap();
    let LB = Mat::from_fn(2, 2, |i, j| if i == j { 3e4 / m[i] } else { 0.0 });
    (Bu, LB, vertices)
}
