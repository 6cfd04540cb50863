//! Every instruction set gives the same bits (docs/performance.md#instruction-sets): one design,
//! its runs forced to the portable path (`Prepared::with_isa(Isa::Scalar)`) and to AVX2, in one
//! process whatever `URT_ISA` says. Covers each dispatch: the fixed-size continuous loop (n = 3,
//! and n = 12, 24 with the AVX right-hand side in registers), the slice loop's vectorised K X
//! (n = 20), the sampled loops (fixed n = 3, slice n = 5) and the batched kernels.

use serde_json::Value;
use sim_runner::isa::{Isa, IsaError};
use sim_runner::{Prepared, RunOutcome, RunSpec, Scenario, StrategyKind, prepare};

/// The paper case with n units (masses and ρ repeated), a given PD gain, a 30 s profile over
/// 150 m, the disturbance on at 10 s; `extra` merged in (the sampled blocks).
fn design(n: usize, extra: Value) -> Prepared {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let masses: Vec<f64> = (0..n).map(|i| [95800.0, 95600.0, 95800.0][i % 3]).collect();
    let rho: Vec<f64> = (0..n).map(|i| [1.0, 0.8, 0.6][i % 3]).collect();
    let K: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row = vec![0.0; 2 * n];
            row[i] = -masses[i];
            row[n + i] = -masses[i] * 2.0;
            row
        })
        .collect();
    v["train"]["masses_kg"] = serde_json::json!(masses);
    v["faults"]["rho"] = serde_json::json!(rho);
    v["synthesis"] = serde_json::json!({ "K": K });
    v["profile"]["duration_s"] = 30.0.into();
    v["profile"]["distance_m"] = 150.0.into();
    v["disturbance"]["t_on_s"] = 10.0.into();
    v["disturbance"]["t_off_s"] = 15.0.into();
    if let (Value::Object(v), Value::Object(extra)) = (&mut v, extra) {
        v.extend(extra);
    }
    let s = Scenario::from_json_str(&v.to_string()).expect("valid test scenario");
    prepare(&s).expect("prepares")
}

fn bits(o: &RunOutcome) -> String {
    // serde_json prints every f64 exactly (shortest round-trip), so equal text is equal bits.
    serde_json::to_string(o).unwrap()
}

fn specs(n: usize) -> Vec<RunSpec> {
    let mut rho = vec![0.9; n];
    rho[n / 2] = 0.7;
    StrategyKind::ALL
        .into_iter()
        .flat_map(|k| {
            [
                RunSpec::new(k),
                RunSpec {
                    strategy: k,
                    seed: Some(7),
                    rho: Some(rho.clone()),
                },
            ]
        })
        .collect()
}

/// Scalar against AVX2, run by run and batched (seeds 1..=5, a partial batch).
fn same_bits_on_every_isa(p: Prepared, n: usize) {
    if !Isa::Avx2.supported() {
        eprintln!("SKIPPED: this CPU has no AVX2; only the portable path runs here");
        return;
    }
    let scalar = p.clone().with_isa(Isa::Scalar).unwrap();
    let avx2 = p.with_isa(Isa::Avx2).unwrap();
    assert_eq!((scalar.isa(), avx2.isa()), (Isa::Scalar, Isa::Avx2));
    for spec in specs(n) {
        let want = scalar.run(&spec, None);
        assert!(want.diverged_at_s.is_none(), "n = {n}, {spec:?}");
        assert_eq!(
            bits(&avx2.run(&spec, None)),
            bits(&want),
            "n = {n}, {spec:?}"
        );
    }
    for k in StrategyKind::ALL {
        let seeds: Vec<RunSpec> = (1..=5)
            .map(|s| RunSpec {
                strategy: k,
                seed: Some(s),
                rho: None,
            })
            .collect();
        let want: Vec<String> = scalar.run_batch(&seeds).iter().map(bits).collect();
        let got: Vec<String> = avx2.run_batch(&seeds).iter().map(bits).collect();
        assert_eq!(got, want, "n = {n}, {k}, batched");
    }
}

#[test]
fn continuous_loops_give_the_same_bits_on_every_isa() {
    for n in [3, 12, 20, 24] {
        same_bits_on_every_isa(design(n, serde_json::json!({})), n);
    }
}

#[test]
fn sampled_loops_give_the_same_bits_on_every_isa() {
    let blocks = serde_json::json!({
        "controller": {"period_s": 0.01, "delay_samples": 1},
        "sensors": {
            "speed": {"kind": "noisy", "noise_std_mps": 0.01},
            "position": {"kind": "tachometer", "wheel_diameter_m": 0.84, "pulses_per_rev": 200}
        }
    });
    for n in [3, 5] {
        same_bits_on_every_isa(design(n, blocks.clone()), n);
    }
}

#[test]
fn a_design_forced_to_scalar_is_not_batched_and_says_why() {
    let p = design(3, serde_json::json!({}))
        .with_isa(Isa::Scalar)
        .unwrap();
    assert_eq!(
        p.batch_kernel().unwrap_err().to_string(),
        if sim_runner::BatchKernel::ALL.iter().any(|k| k.supported()) {
            "the instruction set is forced to scalar (URT_ISA)"
        } else {
            "this CPU has no AVX2"
        }
    );
    if !Isa::Avx2.supported() {
        let e = design(3, serde_json::json!({}))
            .with_isa(Isa::Avx2)
            .unwrap_err();
        assert!(
            matches!(e, IsaError::Unsupported { isa: Isa::Avx2, .. }),
            "{e}"
        );
    }
}
