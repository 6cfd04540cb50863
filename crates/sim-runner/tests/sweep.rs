//! The sweep core against a fake run function: determinism across thread counts, shard/merge
//! equality, torn-line repair, resume after SIGKILL (the test binary re-runs itself as a child),
//! divergence, and directory checks.

use serde_json::json;
use sim_runner::sweep::{
    self, NoProgress, RunKey, RunRecordBody, ScenarioId, Shard, SweepConfig, SweepError, merge,
    run_sweep,
};
use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A unique, fresh temporary directory for one test.
fn temp_dir(tag: &str) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let d = std::env::temp_dir().join(format!(
        "urt-sweep-test-{}-{}-{tag}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = fs::remove_dir_all(&d);
    d
}

fn config(out: &Path, seeds: u64, threads: usize, shard: Shard) -> SweepConfig {
    SweepConfig {
        scenario: ScenarioId {
            name: "fake".into(),
            hash: sweep::fnv1a64_hex(b"fake scenario"),
        },
        seeds,
        rho: vec![vec![1.0, 0.8, 0.6], vec![1.0, 1.0, 1.0]],
        params: Vec::new(),
        strategies: vec!["tdobc".into(), "idobc_oracle".into(), "idobc_causal".into()],
        shard,
        threads,
        out: out.to_path_buf(),
    }
}

/// A deterministic function of the key with awkward floats (so summation order would show), and
/// some diverged runs.
fn fake_run(key: &RunKey) -> RunRecordBody {
    let s = key.seed as f64;
    let r: f64 = key.rho.iter().sum();
    let k = key.strategy_index as f64;
    let mae =
        (1.0 + (s * 0.7 + r).sin().abs()) * 10f64.powi(-(key.strategy_index as i32) - 3) / 3.0;
    let diverged = key.strategy == "tdobc" && key.seed % 7 == 3;
    RunRecordBody {
        metrics: json!({
            "position_m": { "mpe": mae * 4.1, "mne": -mae * 3.3, "mae": mae },
            "energy_kwh": 12.0 + (s * 1.3 + k).cos() / 7.0,
            "per_unit": [{ "coupler_m": { "max": r / 1e3 + s * 1e-9 } }, { "coupler_m": { "max": r / 2e3 } }],
            "label": "ignored",
        }),
        diverged_at_s: diverged.then(|| 60.0 + s / 10.0),
    }
}

fn slow_fake_run(key: &RunKey) -> RunRecordBody {
    std::thread::sleep(Duration::from_millis(6));
    fake_run(key)
}

fn summary_of(dir: &Path) -> Vec<u8> {
    fs::read(dir.join(sweep::SUMMARY)).unwrap()
}

fn journal_indices(dir: &Path) -> Vec<u64> {
    let text = fs::read_to_string(dir.join(sweep::RUNS)).unwrap();
    text.lines()
        .map(|l| serde_json::from_str::<sweep::RunRecord>(l).unwrap().index)
        .collect()
}

#[test]
fn summary_is_byte_identical_for_1_2_3_threads() {
    let mut summaries = Vec::new();
    for threads in [1, 2, 3] {
        let d = temp_dir(&format!("threads{threads}"));
        let out = run_sweep(
            &config(&d, 20, threads, Shard::WHOLE),
            fake_run,
            &NoProgress,
        )
        .unwrap();
        assert_eq!(out.shard_runs, 120);
        assert_eq!(out.ran, 120);
        let mut idx = journal_indices(&d);
        idx.sort();
        assert_eq!(idx, (0..120).collect::<Vec<_>>());
        summaries.push(summary_of(&d));
        fs::remove_dir_all(&d).unwrap();
    }
    assert_eq!(summaries[0], summaries[1]);
    assert_eq!(summaries[0], summaries[2]);
}

#[test]
fn summary_matches_hand_computation_and_counts_divergence() {
    let d = temp_dir("hand");
    let cfg = config(&d, 10, 2, Shard::WHOLE);
    run_sweep(&cfg, fake_run, &NoProgress).unwrap();
    let s: serde_json::Value = serde_json::from_slice(&summary_of(&d)).unwrap();
    // tdobc diverges for seed 3 (of 0..10), both fault vectors: 2 runs.
    let td = &s["by_strategy"]["tdobc"];
    assert_eq!(td["runs"], 20);
    assert_eq!(td["diverged"], 2);
    assert_eq!(s["diverged"], 2);
    assert_eq!(s["runs"], 60);
    // Hand computation of idobc_causal's position_m.mae: mean in index order, nearest-rank percentiles.
    let vals: Vec<f64> = (0..cfg.total_runs().unwrap())
        .map(|i| cfg.key(i))
        .filter(|k| k.strategy == "idobc_causal")
        .map(|k| fake_run(&k).metrics["position_m"]["mae"].as_f64().unwrap())
        .collect();
    let mean = vals.iter().fold(0.0, |a, &x| a + x) / vals.len() as f64;
    let mut sorted = vals.clone();
    sorted.sort_by(f64::total_cmp);
    let m = &s["by_strategy"]["idobc_causal"]["metrics"]["position_m.mae"];
    assert_eq!(m["n"], 20);
    assert_eq!(m["mean"].as_f64().unwrap(), mean);
    assert_eq!(m["p50"].as_f64().unwrap(), sorted[9]); // rank ceil(0.5*20) = 10
    assert_eq!(m["p95"].as_f64().unwrap(), sorted[18]); // rank ceil(0.95*20) = 19
    assert_eq!(m["max"].as_f64().unwrap(), sorted[19]);
    assert_eq!(m["min"].as_f64().unwrap(), sorted[0]);
    // Diverged runs are excluded from metric statistics; array leaves are flattened by index.
    assert_eq!(td["metrics"]["position_m.mae"]["n"], 18);
    assert!(td["metrics"]["per_unit.1.coupler_m.max"].is_object());
    assert!(td["metrics"].get("label").is_none());
    // Two fault vectors: a per-vector breakdown.
    assert_eq!(s["by_rho"][1]["by_strategy"]["tdobc"]["runs"], 10);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn shards_merge_into_the_unsharded_summary() {
    let whole = temp_dir("whole");
    run_sweep(&config(&whole, 11, 2, Shard::WHOLE), fake_run, &NoProgress).unwrap();
    let shards: Vec<PathBuf> = (0..3).map(|i| temp_dir(&format!("shard{i}"))).collect();
    for (i, d) in shards.iter().enumerate() {
        let out = run_sweep(
            &config(
                d,
                11,
                1,
                Shard {
                    index: i as u64,
                    count: 3,
                },
            ),
            fake_run,
            &NoProgress,
        )
        .unwrap();
        assert_eq!(out.shard_runs, [22, 22, 22][i]);
        assert!(journal_indices(d).iter().all(|x| x % 3 == i as u64));
    }
    let merged = temp_dir("merged");
    // Order of the arguments does not matter.
    let rev: Vec<PathBuf> = shards.iter().rev().cloned().collect();
    merge(&rev, &merged).unwrap();
    assert_eq!(summary_of(&merged), summary_of(&whole));
    assert_eq!(
        fs::read(merged.join(sweep::MANIFEST)).unwrap(),
        fs::read(whole.join(sweep::MANIFEST)).unwrap()
    );

    // Missing shard, duplicated shard, another sweep, incomplete shard: all refused, nothing written.
    let out2 = temp_dir("merged2");
    let e = merge(&shards[..2], &out2).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("shard 2/3 is missing"),
        "{e}"
    );
    let e = merge(
        &[shards[0].clone(), shards[0].clone(), shards[1].clone()],
        &out2,
    )
    .unwrap_err();
    assert!(e.to_string().contains("both shard 0/3"), "{e}");
    let other = temp_dir("other");
    run_sweep(
        &config(&other, 12, 1, Shard { index: 2, count: 3 }),
        fake_run,
        &NoProgress,
    )
    .unwrap();
    let e = merge(
        &[shards[0].clone(), shards[1].clone(), other.clone()],
        &out2,
    )
    .unwrap_err();
    assert!(e.to_string().contains("different sweep"), "{e}");
    let runs = shards[1].join(sweep::RUNS);
    let text = fs::read_to_string(&runs).unwrap();
    let cut: String = text.lines().skip(1).map(|l| format!("{l}\n")).collect();
    fs::write(&runs, cut).unwrap();
    let e = merge(&shards, &out2).unwrap_err();
    assert!(e.to_string().contains("incomplete: 21 of 22"), "{e}");
    assert!(!out2.exists());
    for d in shards.iter().chain([&whole, &merged, &other]) {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn torn_last_line_is_cut_and_redone() {
    let reference = temp_dir("torn-ref");
    run_sweep(
        &config(&reference, 5, 1, Shard::WHOLE),
        fake_run,
        &NoProgress,
    )
    .unwrap();

    let d = temp_dir("torn");
    run_sweep(&config(&d, 5, 2, Shard::WHOLE), fake_run, &NoProgress).unwrap();
    // Simulate a kill: keep 17 complete lines and half of the 18th, drop the summary.
    let runs = d.join(sweep::RUNS);
    let text = fs::read_to_string(&runs).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut torn: String = lines[..17].iter().map(|l| format!("{l}\n")).collect();
    torn.push_str(&lines[17][..lines[17].len() / 2]);
    fs::write(&runs, &torn).unwrap();
    fs::remove_file(d.join(sweep::SUMMARY)).unwrap();
    let torn_index: u64 = serde_json::from_str::<sweep::RunRecord>(lines[17])
        .unwrap()
        .index;

    let out = run_sweep(&config(&d, 5, 3, Shard::WHOLE), fake_run, &NoProgress).unwrap();
    assert_eq!((out.resumed, out.ran), (17, 13));
    let idx = journal_indices(&d);
    assert_eq!(idx.len(), 30);
    assert_eq!(idx.iter().collect::<BTreeSet<_>>().len(), 30);
    assert!(idx[17..].contains(&torn_index));
    assert_eq!(summary_of(&d), summary_of(&reference));
    // A second start has nothing to do and rewrites the same summary.
    let again = run_sweep(&config(&d, 5, 1, Shard::WHOLE), fake_run, &NoProgress).unwrap();
    assert_eq!((again.resumed, again.ran), (30, 0));
    assert_eq!(summary_of(&d), summary_of(&reference));
    fs::remove_dir_all(&d).unwrap();
    fs::remove_dir_all(&reference).unwrap();
}

#[test]
fn another_sweep_in_the_directory_is_refused() {
    let d = temp_dir("other-args");
    run_sweep(&config(&d, 3, 1, Shard::WHOLE), fake_run, &NoProgress).unwrap();
    let before = fs::read(d.join(sweep::RUNS)).unwrap();
    for cfg in [
        config(&d, 4, 1, Shard::WHOLE),
        SweepConfig {
            rho: vec![vec![1.0, 1.0, 1.0]],
            ..config(&d, 3, 1, Shard::WHOLE)
        },
        SweepConfig {
            scenario: ScenarioId {
                name: "fake".into(),
                hash: "0".into(),
            },
            ..config(&d, 3, 1, Shard::WHOLE)
        },
        config(&d, 3, 1, Shard { index: 0, count: 2 }),
    ] {
        let e = sweep::preflight(&cfg).unwrap_err();
        assert!(
            matches!(e, SweepError::OtherSweep { .. }) && e.is_input(),
            "{e}"
        );
        assert!(
            e.to_string().contains("holds a sweep of scenario \"fake\""),
            "{e}"
        );
        assert!(run_sweep(&cfg, fake_run, &NoProgress).is_err());
    }
    assert_eq!(fs::read(d.join(sweep::RUNS)).unwrap(), before);
    // Threads are not part of the sweep's identity.
    assert!(sweep::preflight(&config(&d, 3, 7, Shard::WHOLE)).is_ok());
    // A non-empty directory that is not a sweep, and a file, are refused too.
    let junk = temp_dir("junk");
    fs::create_dir_all(&junk).unwrap();
    fs::write(junk.join("notes.txt"), "x").unwrap();
    let e = sweep::preflight(&config(&junk, 3, 1, Shard::WHOLE)).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("has no manifest.json"),
        "{e}"
    );
    let e = sweep::preflight(&config(&junk.join("notes.txt"), 3, 1, Shard::WHOLE)).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("not a directory"),
        "{e}"
    );
    fs::remove_dir_all(&d).unwrap();
    fs::remove_dir_all(&junk).unwrap();
}

#[test]
fn corrupt_complete_line_is_an_error_not_silently_dropped() {
    let d = temp_dir("corrupt");
    run_sweep(&config(&d, 2, 1, Shard::WHOLE), fake_run, &NoProgress).unwrap();
    let runs = d.join(sweep::RUNS);
    let mut text = fs::read_to_string(&runs).unwrap();
    text.insert_str(0, "{\"index\": 3, garbage}\n");
    fs::write(&runs, text).unwrap();
    let e = run_sweep(&config(&d, 2, 1, Shard::WHOLE), fake_run, &NoProgress).unwrap_err();
    assert!(
        matches!(e, SweepError::Corrupt { line: 1, .. }) && !e.is_input(),
        "{e}"
    );
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn config_validation_names_the_argument() {
    let d = temp_dir("validate");
    let bad = |c: SweepConfig, what: &str| {
        let e = sweep::preflight(&c).unwrap_err();
        assert!(e.is_input() && e.to_string().starts_with(what), "{e}");
    };
    bad(config(&d, 0, 1, Shard::WHOLE), "--seeds");
    bad(config(&d, 1, 0, Shard::WHOLE), "--threads");
    bad(
        SweepConfig {
            rho: vec![vec![1.0, 0.0, 1.0]],
            ..config(&d, 1, 1, Shard::WHOLE)
        },
        "--rho",
    );
    bad(
        SweepConfig {
            rho: vec![vec![1.0, 1.0], vec![1.0]],
            ..config(&d, 1, 1, Shard::WHOLE)
        },
        "--rho",
    );
    bad(config(&d, 1, 1, Shard { index: 2, count: 2 }), "--shard");
    assert!(!d.exists());
}

/// Child-process entry of `resume_after_sigkill`: a slow sweep into `$URT_SWEEP_CHILD_DIR`.
#[test]
#[ignore = "child process of resume_after_sigkill"]
fn child_sweep() {
    let dir = PathBuf::from(std::env::var("URT_SWEEP_CHILD_DIR").expect("URT_SWEEP_CHILD_DIR"));
    run_sweep(
        &config(&dir, 50, 3, Shard::WHOLE),
        slow_fake_run,
        &NoProgress,
    )
    .unwrap();
}

#[test]
fn resume_after_sigkill() {
    let reference = temp_dir("kill-ref");
    run_sweep(
        &config(&reference, 50, 2, Shard::WHOLE),
        fake_run,
        &NoProgress,
    )
    .unwrap();
    let d = temp_dir("kill");
    let spawn = || {
        Command::new(std::env::current_exe().unwrap())
            .args([
                "--ignored",
                "--exact",
                "sweep::child_sweep",
                "--test-threads=1",
                "--quiet",
            ])
            .env("URT_SWEEP_CHILD_DIR", &d)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    let lines = || {
        fs::read_to_string(d.join(sweep::RUNS))
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    // Kill it three times at growing progress, then let it finish.
    for target in [20, 100, 180] {
        let mut child = spawn();
        let t0 = Instant::now();
        while lines() < target && t0.elapsed() < Duration::from_secs(30) {
            std::thread::sleep(Duration::from_millis(2));
        }
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let n = lines();
        assert!(
            n >= target && n < 300,
            "killed at {n} lines, wanted {target}..300"
        );
        assert!(!d.join(sweep::SUMMARY).exists());
    }
    let status = spawn().wait().unwrap();
    assert!(status.success());
    let idx = journal_indices(&d);
    assert_eq!(idx.len(), 300);
    assert_eq!(
        idx.iter().collect::<BTreeSet<_>>(),
        (0..300).collect::<Vec<u64>>().iter().collect()
    );
    assert_eq!(summary_of(&d), summary_of(&reference));
    fs::remove_dir_all(&d).unwrap();
    fs::remove_dir_all(&reference).unwrap();
}

#[test]
fn rho_grid_values_are_exact_decimals_not_accumulated() {
    let axis = sweep::rho_axis("0.1:0.1").unwrap();
    let typed: Vec<f64> = [
        "0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9", "1",
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    assert_eq!(axis, typed);
    // Accumulating would not give these: 0.1 + 0.1 + 0.1 != 0.3.
    assert_ne!(0.1 + 0.1 + 0.1, typed[2]);
    assert_eq!(
        sweep::rho_axis("0.55:0.15").unwrap(),
        vec![0.55, 0.7, 0.85, 1.0]
    );
    assert_eq!(sweep::rho_axis("1:0.1").unwrap(), vec![1.0]);
    let grid = sweep::rho_grid("0.6:0.2", 3).unwrap();
    assert_eq!(grid.len(), 27);
    assert_eq!(grid[0], vec![0.6, 0.6, 0.6]);
    assert_eq!(grid[1], vec![0.6, 0.6, 0.8]);
    assert_eq!(grid[26], vec![1.0, 1.0, 1.0]);
}
