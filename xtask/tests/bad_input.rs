//! Every bad input through the CLI: exit code 2, one line on stderr naming the field, nothing
//! written. Failures while working (an infeasible LMI) exit with 1.

use crate::common;
use common::*;
use serde_json::{Value, json};
use std::path::Path;

/// A bad scenario is rejected the same way by every command that reads one.
fn bad_scenario(path: &Path, needle: &str) {
    let p = path.to_str().unwrap();
    rejected(&["run", p, "--out", "{out}", "--traces", "--plots"], needle);
    rejected(&["sweep", p, "--seeds", "3", "--out", "{out}"], needle);
    rejected(&["synth", p], needle);
    rejected(&["model", p], needle);
    let _ = std::fs::remove_file(path);
}

fn with(tag: &str, needle: &str, f: impl FnOnce(&mut Value)) {
    bad_scenario(&scenario_with(tag, f), needle);
}

#[test]
fn malformed_json() {
    bad_scenario(
        &write_text("truncated", "{\"name\": \"x\", \"train\": {"),
        "not valid JSON",
    );
    bad_scenario(&write_text("garbage", "name = paper"), "not valid JSON");
    let text = std::fs::read_to_string(paper_path())
        .unwrap()
        .replace("\"g\": 9.8", "\"g\": 9.8,");
    bad_scenario(&write_text("trailing-comma", &text), "not valid JSON");
}

#[test]
fn unknown_fields() {
    with("unknown-top", "colour", |s| s["colour"] = json!("red"));
    with("unknown-train", "extra", |s| s["train"]["extra"] = json!(1));
    with("unknown-sim", "sim", |s| s["sim"]["dt"] = json!(0.001));
}

#[test]
fn missing_fields() {
    with("missing-train", "train", |s| {
        s.as_object_mut().unwrap().remove("train");
    });
    with("missing-masses", "masses_kg", |s| {
        s["train"].as_object_mut().unwrap().remove("masses_kg");
    });
    with("missing-profile-distance", "distance_m", |s| {
        s["profile"].as_object_mut().unwrap().remove("distance_m");
    });
}

#[test]
fn wrong_lengths_and_shapes() {
    with("rho-short", "faults.rho", |s| {
        s["faults"]["rho"] = json!([1, 0.8])
    });
    with("rho-long", "faults.rho", |s| {
        s["faults"]["rho"] = json!([1, 0.8, 0.6, 1])
    });
    with("k-cols", "synthesis.K", |s| {
        s["synthesis"]["K"] = json!([[1, 2, 3, 4, 5], [1, 2, 3, 4, 5], [1, 2, 3, 4, 5]])
    });
    with("k-rows", "synthesis.K", |s| {
        s["synthesis"]["K"] = json!([[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]])
    });
}

#[test]
fn rho_outside_unit_interval() {
    with("rho-zero", "faults.rho[2]", |s| {
        s["faults"]["rho"] = json!([1, 1, 0])
    });
    with("rho-big", "faults.rho[0]", |s| {
        s["faults"]["rho"] = json!([1.2, 1, 1])
    });
    with("rho-neg", "faults.rho[1]", |s| {
        s["faults"]["rho"] = json!([1, -0.5, 1])
    });
}

#[test]
fn non_finite_numbers() {
    // JSON has no NaN or infinity: they arrive as overflowing literals or bare words.
    let text = std::fs::read_to_string(paper_path()).unwrap();
    bad_scenario(
        &write_text("overflow", &text.replace("2.031", "1e999")),
        "number out of range",
    );
    bad_scenario(
        &write_text("nan", &text.replace("\"g\": 9.8", "\"g\": NaN")),
        "not valid JSON",
    );
    bad_scenario(
        &write_text("inf", &text.replace("80000", "Infinity")),
        "not valid JSON",
    );
}

#[test]
fn time_step() {
    with("dt-zero", "sim.dt_s", |s| s["sim"]["dt_s"] = json!(0));
    with("dt-negative", "sim.dt_s", |s| {
        s["sim"]["dt_s"] = json!(-0.001)
    });
    with("dt-above-T", "sim.dt_s", |s| s["sim"]["dt_s"] = json!(151));
    with("too-many-steps", "1e8 steps", |s| {
        s["sim"]["dt_s"] = json!(1e-6)
    });
}

#[test]
fn unreachable_profile() {
    with("unreachable", "cannot be reached", |s| {
        s["profile"]["distance_m"] = json!(5000)
    });
    with("negative-duration", "duration_s", |s| {
        s["profile"]["duration_s"] = json!(-150)
    });
}

#[test]
fn wrong_types_and_values() {
    with("string-mass", "train", |s| {
        s["train"]["davis_a"] = json!("x")
    });
    with("negative-mass", "masses_kg", |s| {
        s["train"]["masses_kg"] = json!([95800, -1, 95800])
    });
    with("empty-name", "name", |s| s["name"] = json!(""));
}

#[test]
fn missing_scenario_file() {
    let p = temp_path("nonexistent.json");
    bad_scenario(&p, "cannot read scenario");
}

#[test]
fn bad_sweep_arguments() {
    let s = fast_paper("sweep-args");
    let p = s.to_str().unwrap();
    let sweep = |extra: &[&str], needle: &str| {
        let mut args = vec!["sweep", p, "--out", "{out}"];
        args.extend_from_slice(extra);
        rejected(&args, needle);
    };
    sweep(&["--seeds", "x"], "--seeds");
    sweep(&["--seeds", "-3"], "--seeds");
    sweep(&["--seeds", "0"], "--seeds: must be at least 1");
    sweep(&[], "--seeds");
    sweep(&["--seeds", "2", "--rho", "1,0.8"], "--rho: vector 1");
    sweep(
        &["--seeds", "2", "--rho", "1,0.8,0.6;1,1"],
        "--rho: vector 2",
    );
    sweep(
        &["--seeds", "2", "--rho", "1,0.8,abc"],
        "--rho: entry \"abc\"",
    );
    sweep(&["--seeds", "2", "--rho", "1,0.8,1.5"], "outside (0, 1]");
    sweep(&["--seeds", "2", "--rho", "1,0,1"], "outside (0, 1]");
    sweep(&["--seeds", "2", "--rho", ""], "--rho");
    sweep(&["--seeds", "2", "--rho-grid", "0.5"], "--rho-grid");
    sweep(
        &["--seeds", "2", "--rho-grid", "0.5:0.3"],
        "not a multiple of STEP",
    );
    sweep(
        &["--seeds", "2", "--rho-grid", "0:0.5"],
        "MIN \"0\" is outside (0, 1]",
    );
    sweep(
        &["--seeds", "2", "--rho-grid", "0.5:0"],
        "STEP \"0\" must be positive",
    );
    sweep(&["--seeds", "2", "--rho-grid", "0.5:-0.1"], "--rho-grid");
    sweep(
        &["--seeds", "2", "--rho-grid", "0.01:0.01"],
        "fault vectors, expected at most",
    );
    sweep(
        &["--seeds", "2", "--rho", "1,1,1", "--rho-grid", "0.5:0.5"],
        "cannot be used with",
    );
    sweep(
        &["--seeds", "2", "--shard", "2/2"],
        "--shard: I must be less than N",
    );
    sweep(
        &["--seeds", "2", "--shard", "1/0"],
        "--shard: N must be at least 1",
    );
    sweep(&["--seeds", "2", "--shard", "1"], "--shard: missing '/'");
    sweep(&["--seeds", "2", "--shard", "a/2"], "--shard");
    sweep(&["--seeds", "2", "--threads", "0"], "--threads");
    sweep(
        &["--seeds", "2", "--threads", "5000"],
        "--threads: 5000 is not in 1..=1024",
    );
    sweep(
        &["--seeds", "2", "--strategies", "tdobc,pid"],
        "--strategies: unknown strategy \"pid\"",
    );
    sweep(&["--seeds", "2", "--bogus"], "--bogus");
    // run takes the same --strategies list, checked before the scenario is read.
    let paper = paper_path();
    let p = paper.to_str().unwrap();
    rejected(
        &["run", p, "--out", "{out}", "--strategies", "tdobc,pid"],
        "--strategies: unknown strategy \"pid\", expected tdobc, idobc_oracle, idobc_causal or idobc_robust",
    );
    rejected(
        &["run", p, "--out", "{out}", "--strategies", "tdobc,tdobc"],
        "--strategies: \"tdobc\" appears twice",
    );
    rejected(
        &["run", p, "--out", "{out}", "--strategies", ""],
        "--strategies: unknown strategy \"\"",
    );
    rejected(&["merge", "--out", "{out}"], "required");
    rejected(&["frobnicate"], "frobnicate");
}

#[test]
fn sweep_dir_of_another_sweep_is_refused_untouched() {
    let s = fast_paper("other-sweep");
    let p = s.to_str().unwrap();
    let dir = temp_path("other-sweep-dir");
    let d = dir.to_str().unwrap();
    let o = run(&[
        "sweep",
        p,
        "--seeds",
        "1",
        "--strategies",
        "tdobc",
        "--out",
        d,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let snapshot = |dir: &Path| {
        let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap())
            .map(|e| {
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        v.sort();
        v
    };
    let before = snapshot(&dir);
    let other = scenario_with("other-scenario", |s| {
        s["sim"]["dt_s"] = json!(0.005);
        s["disturbance"]["amplitude_n"] = json!(4000);
    });
    for args in [
        vec![
            "sweep",
            p,
            "--seeds",
            "2",
            "--strategies",
            "tdobc",
            "--out",
            d,
        ],
        vec!["sweep", p, "--seeds", "1", "--out", d],
        vec![
            "sweep",
            p,
            "--seeds",
            "1",
            "--strategies",
            "tdobc",
            "--rho",
            "1,1,1",
            "--out",
            d,
        ],
        vec![
            "sweep",
            p,
            "--seeds",
            "1",
            "--strategies",
            "tdobc",
            "--shard",
            "0/2",
            "--out",
            d,
        ],
        vec![
            "sweep",
            other.to_str().unwrap(),
            "--seeds",
            "1",
            "--strategies",
            "tdobc",
            "--out",
            d,
        ],
    ] {
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("holds a sweep of scenario \"paper\"")
                && err.contains("use another --out or delete it"),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    // Not a sweep directory at all.
    let junk = temp_path("junk-dir");
    std::fs::create_dir_all(&junk).unwrap();
    std::fs::write(junk.join("notes.txt"), "mine").unwrap();
    let o = run(&["sweep", p, "--seeds", "1", "--out", junk.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("has no manifest.json"));
    assert_eq!(std::fs::read_dir(&junk).unwrap().count(), 1);
    assert_eq!(snapshot(&dir), before);
    // Threads are not part of the sweep: resuming with other threads is fine.
    let o = run(&[
        "sweep",
        p,
        "--seeds",
        "1",
        "--strategies",
        "tdobc",
        "--threads",
        "3",
        "--out",
        d,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(snapshot(&dir), before);
    for p in [&dir, &junk] {
        std::fs::remove_dir_all(p).unwrap();
    }
}

#[test]
fn merge_of_mismatched_shards_is_refused() {
    let s = fast_paper("merge-bad");
    let p = s.to_str().unwrap();
    let a = temp_path("merge-a");
    let b = temp_path("merge-b");
    for (dir, shard, seeds) in [(&a, "0/2", "2"), (&b, "1/2", "3")] {
        let o = run(&[
            "sweep",
            p,
            "--seeds",
            seeds,
            "--strategies",
            "tdobc",
            "--shard",
            shard,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    rejected(
        &[
            "merge",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--out",
            "{out}",
        ],
        "different sweep",
    );
    rejected(
        &["merge", a.to_str().unwrap(), "--out", "{out}"],
        "shard 1/2 is missing",
    );
    rejected(
        &[
            "merge",
            a.to_str().unwrap(),
            a.to_str().unwrap(),
            "--out",
            "{out}",
        ],
        "both shard 0/2",
    );
    let nowhere = temp_path("nowhere");
    rejected(
        &["merge", nowhere.to_str().unwrap(), "--out", "{out}"],
        "manifest.json",
    );
    for d in [&a, &b] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn infeasible_synthesis_exits_1_and_writes_nothing() {
    // A strictness margin far above what the LMI can meet; the drive-aware LMI too.
    let plain = scenario_with("infeasible", |s| s["synthesis"]["margin"] = json!(1e3));
    let aware = scenario_with("infeasible-drive", |s| {
        s["synthesis"]["margin"] = json!(1e3);
        s["controller"] = json!({"period_s": 0.01, "delay_samples": 1,
                                 "drive_model": {"time_constant_s": 0.3, "delay_s": 0.05}});
    });
    for s in [plain, aware] {
        infeasible_exits_1(&s);
    }
}

fn infeasible_exits_1(s: &Path) {
    let p = s.to_str().unwrap();
    for args in [
        vec!["run", p, "--out", "{out}"],
        vec!["sweep", p, "--seeds", "2", "--out", "{out}"],
        vec!["synth", p],
    ] {
        let out = temp_path("infeasible-out");
        let args: Vec<String> = args
            .iter()
            .map(|a| a.replace("{out}", out.to_str().unwrap()))
            .collect();
        let o = xtask().args(&args).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("infeasible") && err.lines().count() == 1,
            "{err}"
        );
        assert!(!out.exists());
    }
}

/// The `controller`, `sensors` and `actuators` blocks: every bad value named, exit 2, nothing
/// written.
#[test]
fn deployment_blocks() {
    let noisy = |f: &str, v: f64| json!({"kind": "noisy", f: v});
    let tach =
        |d: f64, p: i64| json!({"kind": "tachometer", "wheel_diameter_m": d, "pulses_per_rev": p});
    with("ts-not-multiple", "controller.period_s", |s| {
        s["controller"] = json!({"period_s": 0.0025})
    });
    with("ts-zero", "controller.period_s", |s| {
        s["controller"] = json!({"period_s": 0})
    });
    with("ts-negative", "controller.period_s", |s| {
        s["controller"] = json!({"period_s": -0.01})
    });
    with("delay-samples-long", "controller.delay_samples", |s| {
        s["controller"] = json!({"period_s": 0.01, "delay_samples": 15000})
    });
    with("sigma-speed", "sensors.speed.noise_std_mps", |s| {
        s["sensors"] = json!({"speed": noisy("noise_std_mps", -0.01)})
    });
    with("sigma-position", "sensors.position[2].noise_std_m", |s| {
        let ok = json!({"kind": "ideal"});
        s["sensors"] = json!({"position": [ok, ok, noisy("noise_std_m", -1.0)]})
    });
    with("wheel-zero", "sensors.speed.wheel_diameter_m", |s| {
        s["sensors"] = json!({"speed": tach(0.0, 100)})
    });
    with("wheel-negative", "sensors.position.wheel_diameter_m", |s| {
        s["sensors"] = json!({"position": tach(-0.84, 100)})
    });
    with("pulses-zero", "sensors.speed.pulses_per_rev", |s| {
        s["sensors"] = json!({"speed": tach(0.84, 0)})
    });
    with("sensor-list", "sensors.speed", |s| {
        s["sensors"] = json!({"speed": [{"kind": "ideal"}, {"kind": "ideal"}]})
    });
    for f in [
        "max_traction_n",
        "max_power_w",
        "max_brake_n",
        "rate_n_per_s",
        "time_constant_s",
    ] {
        let field = format!("actuators.{f}");
        with(&format!("{f}-zero"), &field, |s| {
            s["actuators"] = json!({f: 0})
        });
        with(&format!("{f}-negative"), &format!("{field}[1]"), |s| {
            s["actuators"] = json!({f: [1e5, -1, 1e5]})
        });
        with(&format!("{f}-list"), &field, |s| {
            s["actuators"] = json!({f: [1e5, 1e5]})
        });
    }
    with("dead-time-long", "actuators.delay_s", |s| {
        s["actuators"] = json!({"delay_s": 150})
    });
    with("dead-time-negative", "actuators.delay_s", |s| {
        s["actuators"] = json!({"delay_s": -0.1})
    });
    with("sampled-dopri5", "sim.integrator", |s| {
        s["controller"] = json!({"period_s": 0.01});
        s["sim"]["integrator"] = json!("dopri5");
    });
    with("controller-unknown", "controller", |s| {
        s["controller"] = json!({"period_s": 0.01, "jitter": 1})
    });
}

/// The `idobc_robust` parameters of the `observer` block (docs/scenario.md#observer).
#[test]
fn robust_observer_parameters() {
    with("robust-gain-negative", "observer.robust_noise_gain", |s| {
        s["observer"]["robust_noise_gain"] = json!(-1.0)
    });
    with("robust-tau-zero", "observer.robust_noise_tau_s", |s| {
        s["observer"]["robust_noise_tau_s"] = json!(0.0)
    });
    with(
        "robust-ell-negative",
        "observer.robust_predictor_gain",
        |s| s["observer"]["robust_predictor_gain"] = json!(-2.0),
    );
    with("robust-gain-string", "observer", |s| {
        s["observer"]["robust_noise_gain"] = json!("high")
    });
}

/// `URT_ISA` (docs/performance.md#instruction-sets): an unknown value is an input error naming
/// the variable and the accepted values, for every command, before anything is written.
#[test]
fn unknown_instruction_set() {
    let paper = paper_path();
    let p = paper.to_str().unwrap();
    for value in ["avx512", "AVX2", "sse"] {
        for args in [
            &["run", p, "--out", "{out}"][..],
            &["sweep", p, "--seeds", "2", "--out", "{out}"],
            &["paper"],
            &["bench", "--summary-only"],
        ] {
            let out = temp_path("isa-out");
            let out_s = out.to_str().unwrap().to_string();
            let args: Vec<String> = args.iter().map(|a| a.replace("{out}", &out_s)).collect();
            let o = xtask().args(&args).env("URT_ISA", value).output().unwrap();
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{value} {args:?}: {err}");
            assert_eq!(
                err.trim_end(),
                format!(
                    "error: URT_ISA = {value:?}: expected one of scalar, avx2 (or unset: the \
                     best this CPU runs)"
                ),
                "{args:?}"
            );
            assert!(stdout(&o).is_empty() && !out.exists(), "{value} {args:?}");
        }
    }
    // avx2 where the CPU lacks it is an input error too; where it has it, the command runs.
    if !sim_runner::isa::Isa::Avx2.supported() {
        let o = xtask()
            .args(["synth", p])
            .env("URT_ISA", "avx2")
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("URT_ISA = avx2: this CPU lacks"));
    }
}

/// `controller.drive_model` (docs/scenario.md#drive-model).
#[test]
fn drive_model() {
    let dm = |m: Value| json!({"period_s": 0.01, "delay_samples": 1, "drive_model": m});
    with("tau-zero", "controller.drive_model.time_constant_s", |s| {
        s["controller"] = dm(json!({"time_constant_s": 0}))
    });
    with(
        "tau-negative",
        "controller.drive_model.time_constant_s[2]",
        |s| s["controller"] = dm(json!({"time_constant_s": [0.3, 0.3, -0.3]})),
    );
    with(
        "dead-time-negative",
        "controller.drive_model.delay_s",
        |s| s["controller"] = dm(json!({"time_constant_s": 0.3, "delay_s": -0.1})),
    );
    with(
        "dead-time-off-grid",
        "controller.drive_model.delay_s",
        |s| s["controller"] = dm(json!({"time_constant_s": 0.3, "delay_s": 0.1005})),
    );
    with("continuous", "controller.drive_model", |s| {
        s["controller"] = json!({"drive_model": {"time_constant_s": 0.3}})
    });
    with("use-unknown", "controller.drive_model.use[1]", |s| {
        s["controller"] = dm(json!({"time_constant_s": 0.3, "use": ["observer", "lead"]}))
    });
    // The drive-aware gain's predictor has one horizon: per-unit dead times are refused with it.
    with(
        "gain-dead-times",
        "controller.drive_model.delay_s[1]",
        |s| s["controller"] = dm(json!({"time_constant_s": 0.3, "delay_s": [0.1, 0.05, 0.1]})),
    );
    with(
        "gain-range-empty",
        "controller.drive_model.robust_time_constant_s",
        |s| {
            s["controller"] =
                dm(json!({"time_constant_s": 0.3, "robust_time_constant_s": [0.6, 0.1]}))
        },
    );
    with(
        "gain-range-outside",
        "controller.drive_model.time_constant_s",
        |s| {
            s["controller"] =
                dm(json!({"time_constant_s": 0.3, "robust_time_constant_s": [0.4, 0.6]}))
        },
    );
    with("gain-K-shape", "synthesis.K[0]", |s| {
        s["controller"] = dm(json!({"time_constant_s": 0.3}));
        s["synthesis"]["K"] = json!([[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]]);
    });
}

/// `controller.encoder_model` (docs/scenario.md#encoder-model): a bad wheel, no pulses, and a
/// speed window that is not a whole multiple > 0 of the period are each refused naming the
/// field, exit 2, nothing written.
#[test]
fn encoder_model() {
    let em = |m: Value| json!({"period_s": 0.01, "encoder_model": m});
    with(
        "encoder-wheel-zero",
        "controller.encoder_model.wheel_diameter_m",
        |s| s["controller"] = em(json!({"wheel_diameter_m": 0, "pulses_per_rev": 200})),
    );
    with(
        "encoder-no-pulses",
        "controller.encoder_model.pulses_per_rev",
        |s| s["controller"] = em(json!({"wheel_diameter_m": 0.84, "pulses_per_rev": 0})),
    );
    for (tag, w) in [
        ("encoder-window-zero", json!(0)),
        ("encoder-window-negative", json!(-0.3)),
        ("encoder-window-off-period", json!(0.305)),
    ] {
        with(tag, "controller.encoder_model.speed_window_s", |s| {
            s["controller"] = em(json!({"wheel_diameter_m": 0.84, "pulses_per_rev": 200,
                                        "speed_window_s": w}))
        });
    }
    // serde names the block and the unknown key ("controller: unknown field `window`").
    with("encoder-unknown", "unknown field `window`", |s| {
        s["controller"] = em(json!({"wheel_diameter_m": 0.84, "pulses_per_rev": 200,
                                    "window": 0.3}))
    });
}

/// The edge-timed speed and the odometry estimator (issue 18): a pulse timer resolution <= 0
/// (or not a number), a bad timeout or noise setting, and odometry beside another sensor are
/// each refused naming the field, exit 2, nothing written.
#[test]
fn edge_timer_and_odometry() {
    let edge = |q: Value| {
        json!({"kind": "edge_timed", "wheel_diameter_m": 0.84, "pulses_per_rev": 200,
               "timer_resolution_s": q})
    };
    let odo = |q: Value| json!({"wheel_diameter_m": 0.84, "pulses_per_rev": 200, "timer_resolution_s": q});
    with("edge-timer-zero", "sensors.speed.timer_resolution_s", |s| {
        s["sensors"] = json!({"speed": edge(json!(0))})
    });
    with(
        "edge-timer-negative",
        "sensors.speed[1].timer_resolution_s",
        |s| {
            let ok = edge(json!(1e-6));
            s["sensors"] = json!({"speed": [ok, edge(json!(-1e-6)), ok]})
        },
    );
    with("edge-timer-missing", "timer_resolution_s", |s| {
        s["sensors"] = json!({"speed": {"kind": "edge_timed", "wheel_diameter_m": 0.84,
                                        "pulses_per_rev": 200}})
    });
    with("edge-timeout-zero", "sensors.speed.timeout_s", |s| {
        let mut e = edge(json!(1e-6));
        e["timeout_s"] = json!(0);
        s["sensors"] = json!({ "speed": e })
    });
    with(
        "odometry-timer-zero",
        "sensors.odometry.timer_resolution_s",
        |s| s["sensors"] = json!({"odometry": odo(json!(0))}),
    );
    with(
        "odometry-timer-negative",
        "sensors.odometry[2].timer_resolution_s",
        |s| {
            let ok = odo(json!(1e-6));
            s["sensors"] = json!({"odometry": [ok, ok, odo(json!(-0.001))]})
        },
    );
    with("odometry-jerk-zero", "sensors.odometry.jerk_psd", |s| {
        let mut o = odo(json!(1e-6));
        o["jerk_psd"] = json!(0);
        s["sensors"] = json!({ "odometry": o })
    });
    with("odometry-and-speed", "sensors.position", |s| {
        s["sensors"] = json!({"odometry": odo(json!(1e-6)),
            "position": {"kind": "tachometer", "wheel_diameter_m": 0.84, "pulses_per_rev": 200}})
    });
}
