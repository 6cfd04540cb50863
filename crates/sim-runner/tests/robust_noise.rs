//! The noise-robust causal IDOBC (`idobc_robust`) on the real loop: the paper case with a
//! 10 ms sampled controller and white speed noise σ, mean position MAE over 20 seeds, against
//! TDOBC, the oracle and the old causal surrogate. Checks the acceptance figures of
//! `docs/observer.md#robust` (this is the measurement that table comes from).
//!
//! 5 noise levels × 20 seeds × 4 strategies of ~25 ms each: a few seconds in release.

use rayon::prelude::*;
use serde_json::{Value, json};
use sim_runner::{RunSpec, Scenario, StrategyKind, prepare};

const SIGMAS: [f64; 5] = [0.0, 1e-3, 3e-3, 1e-2, 3e-2];
const SEEDS: u64 = 20;

fn scenario(sigma: f64) -> Scenario {
    let path = format!("{}/../../scenarios/paper.json", env!("CARGO_MANIFEST_DIR"));
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["controller"] = json!({"period_s": 0.01});
    v["sensors"] = json!({"speed": {"kind": "noisy", "noise_std_mps": sigma}});
    Scenario::from_json_str(&v.to_string()).unwrap()
}

/// Mean position MAE over the seeds, per strategy in `StrategyKind::ALL` order.
fn table() -> Vec<[f64; 4]> {
    SIGMAS
        .iter()
        .map(|&sigma| {
            let p = prepare(&scenario(sigma)).unwrap();
            let runs: Vec<(usize, f64)> = (0..4)
                .flat_map(|k| (0..SEEDS).map(move |s| (k, s)))
                .collect::<Vec<_>>()
                .par_iter()
                .map(|&(k, seed)| {
                    let spec = RunSpec {
                        strategy: StrategyKind::ALL[k],
                        seed: Some(seed + 1),
                        rho: None,
                    };
                    let out = p.run(&spec, None);
                    assert_eq!(out.diverged_at_s, None, "σ = {sigma}, {k}, seed {seed}");
                    (k, out.metrics.position_m.mae)
                })
                .collect();
            let mut mean = [0.0; 4];
            for (k, mae) in runs {
                mean[k] += mae / SEEDS as f64;
            }
            mean
        })
        .collect()
}

#[test]
fn robust_idobc_meets_the_noise_acceptance_figures() {
    let t = table();
    let idx = |k: StrategyKind| StrategyKind::ALL.iter().position(|&x| x == k).unwrap();
    let (td, or, ca, ro) = (
        idx(StrategyKind::Tdobc),
        idx(StrategyKind::IdobcOracle),
        idx(StrategyKind::IdobcCausal),
        idx(StrategyKind::IdobcRobust),
    );
    eprintln!(
        "| σ [m/s] | tdobc | idobc_oracle | idobc_causal | idobc_robust | robust/oracle | robust/tdobc |"
    );
    eprintln!("|---|---|---|---|---|---|---|");
    for (sigma, m) in SIGMAS.iter().zip(&t) {
        eprintln!(
            "| {sigma:e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.2} | {:.2} |",
            m[td],
            m[or],
            m[ca],
            m[ro],
            m[ro] / m[or],
            m[ro] / m[td]
        );
    }
    let mut failures = Vec::new();
    for (sigma, m) in SIGMAS.iter().zip(&t) {
        let (r, o, d) = (m[ro], m[or], m[td]);
        let mut check = |ok: bool, what: &str| {
            if !ok {
                failures.push(format!(
                    "σ = {sigma}: {what} (robust {r:e}, oracle {o:e}, tdobc {d:e})"
                ));
            }
        };
        check(r <= d, "robust ≤ TDOBC");
        if *sigma == 0.0 {
            check(r <= 1.5 * o, "robust ≤ 1.5 × oracle");
        }
        if *sigma <= 3e-3 {
            check(r <= 1.3 * o, "robust ≤ 1.3 × oracle");
        }
        if *sigma == 1e-2 {
            check(r <= 0.8 * d, "robust ≤ 0.8 × TDOBC");
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
