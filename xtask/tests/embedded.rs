//! `cargo xtask embedded` for real: the firmware of examples/firmware built for Cortex-M4F,
//! Cortex-M7, RV32IMAC and wasm32 and run under QEMU and node; every f64 estimate must have the
//! host's bits, for every strategy and both sizes, and each bare-metal target must give
//! instruction counts, flash and stack figures. The f32 rows must have the host's f32 bits too,
//! stay within the documented bound of the f64 observer, the f32 causal step at m = 4 must
//! take at most 2500 instructions on the Cortex-M4F, and the smallest useful image must fit in
//! 12 KiB of flash there.
//!
//! Needs what scripts/embedded/install.sh installs. Without it the test prints "skipped: …" and
//! passes, except under CI=true, where a target that does not run fails the test.

use crate::common;
use crate::real_part;
use common::*;
use serde_json::Value;

const TARGETS: [&str; 4] = ["cortex-m4f", "cortex-m7", "riscv32imac", "wasm32"];
const STRATEGIES: [&str; 3] = ["tdobc", "causal", "robust"];
/// The bound on `max |d̂_f32 − d̂_f64| / max |d|` that docs/embedding.md states for the error
/// frame (crates/dobc/tests/f32_error.rs asserts it on the paper case and a 4-unit chain).
const F32_BOUND: f64 = 1e-5;

fn under_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
}

#[test]
fn every_target_runs_and_matches_the_host_bit_for_bit() {
    let out = run(&["embedded", "--json"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(2) && stderr.contains("scripts/embedded/install.sh") {
        let why = stderr.trim();
        // Recorded for .ci/run's summary of real parts (docs/ci.md#real-parts).
        real_part::note_missing("qemu", why);
        assert!(
            !under_ci(),
            "CI=true and the embedded targets cannot run: {why}"
        );
        println!("skipped: {why}");
        return;
    }
    assert!(
        out.status.success(),
        "cargo xtask embedded failed ({}):\n{stderr}",
        out.status
    );
    let report: Value = serde_json::from_slice(&out.stdout).expect("--json prints JSON");
    let rows = report["targets"].as_array().expect("targets");
    let find = |target: &str, float: &str, m: u64, strategy: &str| {
        rows.iter()
            .find(|r| {
                r["target"] == target
                    && r["float"] == float
                    && r["m"] == m
                    && r["strategy"] == strategy
            })
            .unwrap_or_else(|| panic!("no {float} row for {target} m={m} {strategy}"))
    };
    for target in TARGETS {
        for m in [1, 4] {
            for strategy in STRATEGIES {
                for float in ["f64", "f32"] {
                    let row = find(target, float, m, strategy);
                    let what = format!("{target} {float} m={m} {strategy}: {row}");
                    assert_eq!(row["bits_match_host"], true, "{what}");
                    let err = row["max_rel_err_vs_f64"].as_f64().unwrap();
                    if float == "f64" {
                        assert_eq!(err, 0.0, "{what}");
                    } else {
                        // docs/embedding.md#how-far-f32-is-from-f64: the f32 observer in the
                        // error frame stays within 1e-5 of |d|, and it does differ from f64.
                        assert!(err > 0.0 && err <= F32_BOUND, "{what}");
                    }
                    assert_eq!(row["settled"], true, "{what}");
                    assert!(row["flash_bytes"].as_u64().unwrap() > 0, "{what}");
                    if target != "wasm32" {
                        let insns = row["instructions_per_step"].as_u64().unwrap();
                        let [lo, hi] =
                            [0, 1].map(|i| row["instructions_min_max"][i].as_u64().unwrap());
                        assert!(lo > 0 && lo <= insns && insns <= hi, "{what}");
                        assert!(row["stack_bytes"].as_u64().unwrap() > 0, "{what}");
                        assert!(row["image_stack_bytes"].as_u64().unwrap() > 0, "{what}");
                    }
                }
            }
        }
    }
    // The Cortex-M4F's FPU is single precision: its f32 causal step at m = 4 must take at most
    // 2500 instructions (the f64 one, in software, about 50 000).
    let insns = |target: &str, float: &str| {
        find(target, float, 4, "causal")["instructions_per_step"]
            .as_u64()
            .unwrap()
    };
    assert!(
        insns("cortex-m4f", "f32") <= 2500,
        "M4F f32 causal m = 4: {} instructions per step",
        insns("cortex-m4f", "f32")
    );
    // The M7 does f64 in hardware and the M4F in software: the counts must show it (the
    // M4F's causal m = 4 step is tens of times the M7's).
    assert!(
        insns("cortex-m4f", "f64") > 10 * insns("cortex-m7", "f64"),
        "M4F {} against M7 {}",
        insns("cortex-m4f", "f64"),
        insns("cortex-m7", "f64")
    );
    // The smallest useful image (one causal observer, m = 1, no printing, opt-level z: the f32
    // one on the Cortex-M4F) fits in 12 KiB of flash.
    let min = report["min_image_flash_bytes"].as_u64().unwrap();
    assert!(
        min > 0 && min <= 12 * 1024,
        "min_image_flash_bytes {min}: {}",
        report["min_image"]
    );
    real_part::used(
        "qemu",
        "xtask/tests/embedded.rs ran the firmware on Cortex-M4F, Cortex-M7 and RV32IMAC under QEMU and wasm32 in node, bit-identical to the host",
    );
}

#[test]
fn an_unknown_target_is_an_input_error() {
    let out = run(&["embedded", "--target", "cortex-m0"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--target \"cortex-m0\"") && stderr.contains("cortex-m4f, cortex-m7"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn a_missing_toolchain_names_the_install_script() {
    let out = xtask()
        .args(["embedded", "--route", "rustup"])
        .env("PATH", "/nonexistent")
        .output()
        .expect("spawn xtask");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("scripts/embedded/install.sh"), "{stderr}");
    assert!(out.stdout.is_empty());
}
