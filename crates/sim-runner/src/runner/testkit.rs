//! Test helpers of the runner: the paper case scaled to n units, and a bit-for-bit comparison
//! of run outcomes (for the tests that check a fast loop against the slice loop).

use super::{Prepared, RunOutcome, prepare};
use crate::scenario::Scenario;

/// The paper case with its masses and ρ = (1, 0.8, 0.6) repeated to `n` units, a given
/// decentralized PD gain u_i = −m_i·(x̃_i + 2ṽ_i) times `gain_scale` (so that no LMI is solved;
/// a negative scale makes the loop unstable), a `duration_s` run over `distance_m`, and the
/// top-level blocks of `extra` merged in.
pub(crate) fn scaled(
    n: usize,
    gain_scale: f64,
    duration_s: f64,
    distance_m: f64,
    extra: serde_json::Value,
) -> Prepared {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.json");
    let text = std::fs::read_to_string(path).expect("scenarios/paper.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("paper.json is JSON");
    let masses: Vec<f64> = (0..n).map(|i| [95800.0, 95600.0, 95800.0][i % 3]).collect();
    let rho: Vec<f64> = (0..n).map(|i| [1.0, 0.8, 0.6][i % 3]).collect();
    let K: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row = vec![0.0; 2 * n];
            row[i] = -masses[i] * gain_scale;
            row[n + i] = -masses[i] * 2.0 * gain_scale;
            row
        })
        .collect();
    v["name"] = format!("paper-n{n}").into();
    v["train"]["masses_kg"] = serde_json::json!(masses);
    v["faults"]["rho"] = serde_json::json!(rho);
    v["synthesis"] = serde_json::json!({ "K": K });
    v["profile"]["duration_s"] = duration_s.into();
    v["profile"]["distance_m"] = distance_m.into();
    if let serde_json::Value::Object(extra) = extra {
        for (k, x) in extra {
            v[k] = x;
        }
    }
    let s = Scenario::from_json_str(&v.to_string()).expect("scaled scenario is valid");
    prepare(&s).expect("scaled scenario prepares")
}

/// Asserts that two outcomes are equal bit for bit: serde_json writes each finite f64 in the
/// shortest form that reads back to the same bits (and −0 as `-0.0`), so equal texts mean
/// equal bits; NaN and None both become `null`, so a NaN is compared as "is NaN".
pub(crate) fn assert_same_bits(a: &RunOutcome, b: &RunOutcome, what: &str) {
    let (ta, tb) = (
        serde_json::to_string(a).expect("outcome serializes"),
        serde_json::to_string(b).expect("outcome serializes"),
    );
    assert!(ta == tb, "{what}: the outcomes differ\n{ta}\n{tb}");
}
