//! Shared cases of the benchmarks in `benches/benches/`: the criterion benches (wall time) and
//! the callgrind suite `instructions` (instruction counts) build their scenarios here, so that
//! both measure the same runs.

use faer::Mat;
use lmi_synth::PlantVertex;
use sim_runner::Scenario;
use std::path::Path;
use train_model::{PerUnit, TrackParams, TrainModel, TrainParams};

/// `scenarios/<file>` of the repository.
pub fn scenario(file: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(file);
    Scenario::load(&path).unwrap_or_else(|e| panic!("scenarios/{file}: {e}"))
}

/// The paper case, `scenarios/paper.json` (docs/reproduction.md#paper-case).
pub fn paper() -> Scenario {
    scenario("paper.json")
}

/// Natural frequency of the decentralized PD gain of [`scaled`], in s⁻¹.
pub const OMEGA: f64 = 1.0;

/// The paper scenario with n units and a PD gain (docs/performance.md): the paper's masses and
/// ρ = (1, 0.8, 0.6) repeated to n units, 150 s at dt = 1 ms with RK4, and the given gain
/// `synthesis.K`: u_i = −m_i·(ω² x̃_i + 2ω ṽ_i), ω = [`OMEGA`], stable for any n since the
/// couplers only add stiffness. So a run measures the simulation, not the LMI.
pub fn scaled(n: usize) -> Scenario {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper.json"),
    )
    .expect("scenarios/paper.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("paper.json is JSON");
    let masses: Vec<f64> = (0..n).map(|i| [95800.0, 95600.0, 95800.0][i % 3]).collect();
    let rho: Vec<f64> = (0..n).map(|i| [1.0, 0.8, 0.6][i % 3]).collect();
    let K: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row = vec![0.0; 2 * n];
            row[i] = -masses[i] * OMEGA * OMEGA;
            row[n + i] = -masses[i] * 2.0 * OMEGA;
            row
        })
        .collect();
    v["name"] = format!("paper-n{n}").into();
    v["train"]["masses_kg"] = serde_json::json!(masses);
    v["faults"]["rho"] = serde_json::json!(rho);
    v["synthesis"] = serde_json::json!({ "K": K });
    Scenario::from_json_str(&v.to_string()).expect("scaled scenario is valid")
}

/// [`scaled`] over a shorter trapezoid: `duration_s` long, covering `distance_m` at the paper's
/// 0.8 m/s² (feasible while 0.8·T² ≥ 4·distance). The instruction-count suite uses it to keep
/// its n = 48 case short under callgrind.
pub fn scaled_over(n: usize, duration_s: f64, distance_m: f64) -> Scenario {
    let mut v = serde_json::to_value(scaled(n)).expect("scenario serializes");
    v["profile"]["duration_s"] = duration_s.into();
    v["profile"]["distance_m"] = distance_m.into();
    Scenario::from_json_str(&v.to_string()).expect("shortened scenario is valid")
}

/// Theorem 2's data for n units (paper masses and ρ = (1, 0.8, 0.6) repeated, v* = the paper's
/// cruise speed): (B, L·B, the plant vertex), as `lmi_synth::synthesize` takes them.
pub fn synthesis_plant(n: usize) -> (Mat<f64>, Mat<f64>, PlantVertex) {
    let base = [9.58e4, 9.56e4, 9.58e4];
    let rb = [1.0, 0.8, 0.6];
    let masses: Vec<f64> = (0..n).map(|i| base[i % 3]).collect();
    let rho: Vec<f64> = (0..n).map(|i| rb[i % 3]).collect();
    let train = TrainParams {
        masses_kg: masses.clone(),
        davis_a: PerUnit::Scalar(2.031),
        davis_b: PerUnit::Scalar(0.0622),
        davis_c: 0.00187,
        coupler_stiffness: 8e4,
        spacing_m: 46.6,
        g: 9.8,
    };
    let track = TrackParams {
        curve_length_m: 1000.0,
        curve_angle_rad: 2.0943951,
        slope_rad: 0.0087266,
        tunnel_length_m: 5000.0,
        segments: Vec::new(),
    };
    let model = TrainModel::new(&train, &track, &rho).expect("paper parameters are valid");
    let (a, t, d) = (0.8f64, 150.0f64, 2265.3f64);
    let v_cruise = (a * t - ((a * t).powi(2) - 4.0 * a * d).sqrt()) / 2.0;
    let em = model.error_model(v_cruise);
    let LB = Mat::from_fn(n, n, |i, j| if i == j { 3e4 / masses[i] } else { 0.0 });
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
