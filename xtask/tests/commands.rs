//! The commands on good input: paper, run, synth, model, and sweeps through the real binary
//! (thread-count determinism, shard/merge equality, resume after SIGKILL, torn line, divergence).

use crate::common;
use common::*;
use serde_json::{Value, json};
use std::collections::BTreeSet;
use std::fs;
use std::path::Path;
use std::time::{Duration, Instant};

fn ok(args: &[&str]) -> String {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    stdout(&o)
}

fn summary(dir: &Path) -> Vec<u8> {
    fs::read(dir.join("summary.json")).unwrap()
}

fn indices(dir: &Path) -> Vec<u64> {
    fs::read_to_string(dir.join("runs.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            serde_json::from_str::<Value>(l).unwrap()["index"]
                .as_u64()
                .unwrap()
        })
        .collect()
}

fn lines(dir: &Path) -> usize {
    fs::read_to_string(dir.join("runs.jsonl"))
        .map(|t| t.lines().count())
        .unwrap_or(0)
}

#[test]
fn paper_prints_the_tables_and_writes_its_outputs() {
    let out = ok(&["paper"]);
    assert!(out.contains("Table 3") && out.contains("Table 4"), "{out}");
    for k in ["tdobc", "idobc_oracle", "idobc_causal"] {
        assert!(out.contains(k));
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/paper");
    let report: Value =
        serde_json::from_slice(&fs::read(dir.join("report.json")).unwrap()).unwrap();
    assert!(
        report["strategies"]["idobc_causal"]["position_m"]["mae"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert_eq!(report["synthesis"]["K"].as_array().unwrap().len(), 3);
    assert!(fs::metadata(dir.join("traces.csv")).unwrap().len() > 0);
    assert!(out.contains("traces.csv") && out.contains(".svg"));
}

/// `run --strategies` runs those only: report.json holds them alone, with the bits of the run
/// of all four; `run --help` counts four strategies and names the flag.
#[test]
fn run_picks_strategies() {
    let s = fast_paper("run-strategies");
    let all = temp_path("run-strategies-all");
    let some = temp_path("run-strategies-some");
    ok(&["run", s.to_str().unwrap(), "--out", all.to_str().unwrap()]);
    let out = ok(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        some.to_str().unwrap(),
        "--strategies",
        "idobc_robust,tdobc",
    ]);
    let read = |d: &Path| -> serde_json::Value {
        serde_json::from_slice(&fs::read(d.join("report.json")).unwrap()).unwrap()
    };
    let (all_r, some_r) = (read(&all), read(&some));
    let keys: BTreeSet<&str> = some_r["strategies"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(
        keys,
        BTreeSet::from(["idobc_robust", "tdobc"]),
        "report.json strategies"
    );
    for k in ["tdobc", "idobc_robust"] {
        assert_eq!(some_r["strategies"][k], all_r["strategies"][k], "{k}");
    }
    assert_eq!(
        all_r["strategies"].as_object().unwrap().len(),
        4,
        "all four by default"
    );
    assert!(out.contains("tdobc") && out.contains("idobc_robust"));
    assert!(
        !out.contains("idobc_oracle") && !out.contains("idobc_causal"),
        "{out}"
    );
    let help = ok(&["run", "--help"]);
    assert!(help.contains("--strategies"), "{help}");
    let top = ok(&["--help"]);
    assert!(top.contains("Run the four strategies"), "{top}");
    assert!(!top.contains("three strategies"), "{top}");
    fs::remove_dir_all(&all).unwrap();
    fs::remove_dir_all(&some).unwrap();
}

#[test]
fn run_writes_only_what_is_asked() {
    let s = fast_paper("run");
    let d1 = temp_path("run-plain");
    ok(&["run", s.to_str().unwrap(), "--out", d1.to_str().unwrap()]);
    let names: BTreeSet<String> = fs::read_dir(&d1)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, BTreeSet::from(["report.json".to_string()]));
    let d2 = temp_path("run-all");
    let out = ok(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        d2.to_str().unwrap(),
        "--traces",
        "--plots",
    ]);
    assert!(d2.join("traces.csv").exists());
    let svgs = fs::read_dir(&d2)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "svg")
        })
        .count();
    assert!(svgs >= 12, "{svgs} figures");
    assert!(out.contains("position MAE"));
    // Same scenario, same report.
    assert_eq!(
        fs::read(d1.join("report.json")).unwrap(),
        fs::read(d2.join("report.json")).unwrap()
    );
    fs::remove_dir_all(&d1).unwrap();
    fs::remove_dir_all(&d2).unwrap();
}

#[test]
fn synth_prints_and_verifies_k() {
    let p = paper_path();
    let out = ok(&["synth", p.to_str().unwrap()]);
    assert!(
        out.contains("verification: passed")
            && out.contains("Hurwitz")
            && out.contains("status: Solved"),
        "{out}"
    );
    let j: Value = serde_json::from_str(&ok(&["synth", p.to_str().unwrap(), "--json"])).unwrap();
    let K = j["K"].as_array().unwrap();
    assert_eq!(K.len(), 3);
    assert!(K.iter().all(|r| r.as_array().unwrap().len() == 6));
    assert!(j["closed_loop_max_real_eig"].as_f64().unwrap() < 0.0);
    assert!(j["H1"].is_array() && j["lambda"].as_f64().unwrap() > 0.0);
    // A given K is used as is: no LMI.
    let given = scenario_with("given-k", |s| s["synthesis"] = json!({ "K": j["K"] }));
    let out = ok(&["synth", given.to_str().unwrap()]);
    assert!(
        out.contains("status: given") && out.contains("verification: passed"),
        "{out}"
    );
}

#[test]
fn model_prints_the_design_model() {
    let p = paper_path();
    let out = ok(&["model", p.to_str().unwrap()]);
    assert!(
        out.contains("n = 3 units") && out.contains("A (6x6)") && out.contains("L B (3x3)"),
        "{out}"
    );
    let j: Value = serde_json::from_str(&ok(&["model", p.to_str().unwrap(), "--json"])).unwrap();
    let m = [95800.0, 95600.0, 95800.0];
    let A = &j["A"];
    // A21 = −κ M⁻¹ T, first row [−κ/m1, κ/m1, 0]; A22[0][0] = −(b + 2 M c v*/m1).
    assert_eq!(A[3][0].as_f64().unwrap(), -80000.0 / m[0]);
    let v = j["v_star_mps"].as_f64().unwrap();
    assert!((v - 17.718).abs() < 1e-3, "{v}");
    let a22 = -(0.0622 + 2.0 * 287200.0 * 0.00187 * v / m[0]);
    assert!((A[3][3].as_f64().unwrap() - a22).abs() < 1e-12);
    for i in 0..3 {
        assert!((j["LB"][i][i].as_f64().unwrap() - 30000.0 / m[i]).abs() < 1e-15);
        assert!((j["B_rho"][3 + i][i].as_f64().unwrap() - [1.0, 0.8, 0.6][i] / m[i]).abs() < 1e-18);
    }
}

#[test]
fn sweep_summary_is_identical_for_1_2_3_threads_no_batch_and_shards_merge_to_it() {
    let s = fast_paper("threads");
    let p = s.to_str().unwrap();
    let base = ["sweep", p, "--seeds", "3", "--rho", "1,0.8,0.6;1,1,0.7"];
    let mut dirs = Vec::new();
    for t in ["1", "2", "3"] {
        let d = temp_path(&format!("threads-{t}"));
        let mut args = base.to_vec();
        args.extend(["--threads", t, "--out", d.to_str().unwrap()]);
        let out = ok(&args);
        assert!(out.contains("18 runs (0 resumed, 18 run now"), "{out}");
        dirs.push(d);
    }
    assert_eq!(summary(&dirs[0]), summary(&dirs[1]));
    assert_eq!(summary(&dirs[0]), summary(&dirs[2]));
    // The scalar path (--no-batch) gives the batched sweep's bytes.
    let scalar = temp_path("no-batch");
    let mut args = base.to_vec();
    args.extend([
        "--threads",
        "2",
        "--no-batch",
        "--out",
        scalar.to_str().unwrap(),
    ]);
    ok(&args);
    assert_eq!(summary(&scalar), summary(&dirs[0]));
    fs::remove_dir_all(&scalar).unwrap();
    let sum: Value = serde_json::from_slice(&summary(&dirs[0])).unwrap();
    assert_eq!(sum["by_strategy"]["tdobc"]["runs"], 6);
    assert_eq!(sum["by_rho"][1]["rho"], json!([1.0, 1.0, 0.7]));
    // The seed changes the disturbance draw: position MAE differs across seeds.
    let mae = &sum["by_strategy"]["idobc_causal"]["metrics"]["position_m.mae"];
    assert!(mae["max"].as_f64().unwrap() > mae["min"].as_f64().unwrap());

    let shards: Vec<_> = (0..3).map(|i| temp_path(&format!("shard-{i}"))).collect();
    for (i, d) in shards.iter().enumerate() {
        let shard = format!("{i}/3");
        let mut args = base.to_vec();
        args.extend([
            "--threads",
            "1",
            "--shard",
            &shard,
            "--out",
            d.to_str().unwrap(),
        ]);
        ok(&args);
        assert!(indices(d).iter().all(|x| x % 3 == i as u64));
        assert!(summary(d) != summary(&dirs[0]));
    }
    let merged = temp_path("merged");
    let mut args = vec!["merge"];
    args.extend(shards.iter().rev().map(|d| d.to_str().unwrap()));
    args.extend(["--out", merged.to_str().unwrap()]);
    ok(&args);
    assert_eq!(summary(&merged), summary(&dirs[0]));
    for d in dirs.iter().chain(&shards).chain([&merged]) {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn sweep_resumes_after_sigkill_and_after_a_torn_line() {
    let s = fast_paper("kill");
    let p = s.to_str().unwrap();
    let reference = temp_path("kill-ref");
    ok(&[
        "sweep",
        p,
        "--seeds",
        "30",
        "--threads",
        "2",
        "--out",
        reference.to_str().unwrap(),
    ]);
    let total = 90;

    let d = temp_path("kill");
    let args = [
        "sweep",
        p,
        "--seeds",
        "30",
        "--threads",
        "1",
        "--out",
        d.to_str().unwrap(),
    ];
    for target in [5, 30] {
        let mut child = xtask()
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        while lines(&d) < target && t0.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(1));
        }
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let n = lines(&d);
        assert!(
            n >= target && n < total,
            "killed at {n} runs, wanted {target}..{total}"
        );
        assert!(!d.join("summary.json").exists());
    }
    let out = ok(&args);
    assert!(out.contains(&format!("{total} runs (")), "{out}");
    let idx = indices(&d);
    assert_eq!(idx.len(), total);
    assert_eq!(
        idx.iter().copied().collect::<BTreeSet<_>>(),
        (0..total as u64).collect()
    );
    assert_eq!(summary(&d), summary(&reference));

    // A torn last line: half a record, no newline.
    let runs = d.join("runs.jsonl");
    let text = fs::read_to_string(&runs).unwrap();
    let keep: Vec<&str> = text.lines().take(40).collect();
    let torn = text.lines().nth(40).unwrap();
    fs::write(
        &runs,
        format!("{}\n{}", keep.join("\n"), &torn[..torn.len() / 3]),
    )
    .unwrap();
    fs::remove_file(d.join("summary.json")).unwrap();
    let out = ok(&args);
    assert!(out.contains("(40 resumed, 50 run now"), "{out}");
    assert_eq!(indices(&d).len(), total);
    assert_eq!(summary(&d), summary(&reference));
    fs::remove_dir_all(&d).unwrap();
    fs::remove_dir_all(&reference).unwrap();
}

#[test]
fn diverging_runs_are_recorded_and_the_sweep_goes_on() {
    // Gains of 1e9 make the explicit RK4 step unstable: the state blows up within a few steps.
    let s = scenario_with("diverge", |s| {
        s["sim"]["dt_s"] = json!(0.005);
        s["synthesis"] = json!({ "K": (0..3).map(|i| (0..6).map(|j| if j == i || j == i + 3 { -1e9 } else { 0.0 }).collect::<Vec<f64>>()).collect::<Vec<_>>() });
    });
    let d = temp_path("diverge");
    let out = ok(&[
        "sweep",
        s.to_str().unwrap(),
        "--seeds",
        "2",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(
        out.contains("6 runs") && out.contains("6 diverged"),
        "{out}"
    );
    for l in fs::read_to_string(d.join("runs.jsonl")).unwrap().lines() {
        let r: Value = serde_json::from_str(l).unwrap();
        let t = r["diverged_at_s"].as_f64().unwrap();
        assert!(t > 0.0 && t < 150.0, "{t}");
    }
    let sum: Value = serde_json::from_slice(&summary(&d)).unwrap();
    assert_eq!(sum["diverged"], 6);
    assert_eq!(sum["by_strategy"]["tdobc"]["diverged"], 2);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bench_summary_reads_criterion_medians() {
    let target = temp_path("bench-target");
    let bench = target.join("criterion/sweep_paper_200x3/threads/2");
    let estimates = |median: f64| {
        format!(
            r#"{{"median":{{"confidence_interval":{{"confidence_level":0.95,"lower_bound":{},"upper_bound":{}}},"point_estimate":{median},"standard_error":1.0}},"median_abs_dev":{{"confidence_interval":{{"confidence_level":0.95,"lower_bound":1e8,"upper_bound":2e8}},"point_estimate":1.5e8,"standard_error":1.0}}}}"#,
            median - 1.25e8,
            median + 1.25e8
        )
    };
    for (dir, median) in [("new", 2.625e9), ("main", 2.1e9)] {
        fs::create_dir_all(bench.join(dir)).unwrap();
        fs::write(bench.join(dir).join("estimates.json"), estimates(median)).unwrap();
    }
    fs::write(
        bench.join("new/benchmark.json"),
        r#"{"full_id":"sweep_paper_200x3/threads/2"}"#,
    )
    .unwrap();
    fs::create_dir_all(bench.join("report")).unwrap();
    fs::write(bench.join("report/index.html"), "<html></html>").unwrap();

    let o = xtask()
        .args(["bench", "--summary-only"])
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let md = fs::read_to_string(target.join("bench/summary.md")).unwrap();
    assert_eq!(stdout(&o).lines().next(), md.lines().next());
    assert!(
        md.contains(
            "| `sweep_paper_200x3/threads/2` | 2.625 s | 2.500 s .. 2.750 s | 150.000 ms | – |"
        ) && md.contains("[html](../criterion/sweep_paper_200x3/threads/2/report/index.html)"),
        "{md}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(target.join("bench/summary.json")).unwrap())
            .unwrap();
    let row = &json["rows"][0];
    assert_eq!(row["id"], "sweep_paper_200x3/threads/2");
    assert!((row["median_s"].as_f64().unwrap() - 2.625).abs() < 1e-12);
    assert!(row["change"].is_null());

    // Against the saved baseline "main": 2.625 / 2.1 − 1 = +25 %.
    let o = xtask()
        .args(["bench", "--summary-only", "--baseline", "main"])
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let md = fs::read_to_string(target.join("bench/summary.md")).unwrap();
    assert!(
        md.contains("| +25.0 % |") && md.contains("baseline `main`"),
        "{md}"
    );
    // A baseline nobody saved is an input error.
    let o = xtask()
        .args(["bench", "--summary-only", "--baseline", "nosuch"])
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("baseline \"nosuch\""), "{}", stderr(&o));
    fs::remove_dir_all(&target).unwrap();

    let empty = temp_path("bench-empty");
    let o = xtask()
        .args(["bench", "--summary-only"])
        .env("CARGO_TARGET_DIR", &empty)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no criterion results"));
}

/// `cargo xtask run scenarios/metro-b6.json --out DIR --plots` works and reports the deployment
/// metrics of every strategy.
#[test]
fn metro_b6_runs_with_plots() {
    let s = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/metro-b6.json");
    let d = temp_path("metro-b6");
    ok(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        d.to_str().unwrap(),
        "--plots",
    ]);
    let report: serde_json::Value =
        serde_json::from_slice(&fs::read(d.join("report.json")).unwrap()).unwrap();
    let strategies = report["strategies"].as_object().unwrap();
    assert!(strategies.len() >= 3);
    for (k, v) in strategies {
        assert!(v["diverged_at_s"].is_null(), "{k}");
        let stop = v["stop_error_m"].as_f64().unwrap();
        assert!(
            stop.abs() < 0.3,
            "{k}: stop error {stop} m outside ATO's ±0.30 m"
        );
        assert!(v["saturated_s"].as_f64().unwrap() >= 0.0);
        assert!(v["jerk_mps3"]["rms"].as_f64().unwrap() > 0.0);
        assert!(v["per_unit"][2]["stop_error_m"].is_f64());
    }
    assert!(d.join("index.html").exists() || d.join("traces.csv").exists());
}
