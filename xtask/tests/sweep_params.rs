//! `sweep --set/--grid` through the CLI: every bad input exits 2 naming the option before any
//! work; points are named in the manifest, the records and the summary; a point's runs are the
//! runs of the scenario with that value; and sweeps without the new options write exactly the
//! bytes they wrote before the options existed (outputs saved in tests/data/sweep-before).

use crate::common;
use common::*;
use serde_json::{Value, json};
use std::fs;
use std::path::{Path, PathBuf};

fn rejected(extra: &[&str], needle: &str) {
    let out = temp_path("params-out");
    let p = paper_path();
    let mut args = vec!["sweep", p.to_str().unwrap(), "--out", out.to_str().unwrap()];
    if !extra.contains(&"--seeds") {
        args.extend(["--seeds", "2"]);
    }
    args.extend(extra);
    let o = xtask().args(&args).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: stderr {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err}");
    assert!(
        err.starts_with("error: ") && err.contains(needle),
        "{args:?}: expected {needle:?} in {err}"
    );
    assert!(stdout(&o).is_empty(), "{args:?}");
    assert!(!out.exists(), "{args:?}: {} was created", out.display());
}

#[test]
fn bad_set_and_grid_options_exit_2_naming_the_option() {
    // Unknown path; a path into an array beyond its length.
    rejected(
        &["--set", "observer.gain=1"],
        "--set observer.gain=1: observer: unknown field `gain`",
    );
    rejected(
        &["--set", "controller.nope=1"],
        "--set controller.nope=1: controller: unknown field `nope`",
    );
    rejected(
        &["--grid", "train.masses_kg[3]=1:2:2"],
        "--grid train.masses_kg[3]=1: index 3 is beyond the length 3",
    );
    rejected(&["--set", "observer..c=1"], "--set: PATH");
    // A value of the wrong type; a value the scenario's validation refuses.
    rejected(
        &["--set", "observer.c=fast"],
        "--set observer.c=\"fast\": observer: invalid type",
    );
    rejected(
        &["--set", "sim.trace_stride=2.5"],
        "--set sim.trace_stride=2.5",
    );
    rejected(
        &["--set", "observer.c=1e4,-2"],
        "--set observer.c=-2: observer.c = -2: expected a finite number >= 0",
    );
    rejected(
        &["--grid", "sim.dt_s=0:0.01:3"],
        "--grid sim.dt_s=0: sim.dt_s = 0",
    );
    // An empty list; COUNT < 1; a log grid through 0.
    rejected(&["--set", "observer.c="], "--set observer.c: empty list");
    rejected(
        &["--set", "observer.c=1,,2"],
        "--set observer.c: empty value",
    );
    rejected(
        &["--grid", "observer.c=1:2:0"],
        "--grid observer.c: COUNT 0 must be at least 1",
    );
    rejected(&["--grid", "observer.c=1:2"], "--grid observer.c");
    rejected(
        &["--grid", "observer.l_b=-1e4:1e4:3:log"],
        "--grid observer.l_b: a log grid from -1e4 to 1e4 passes through 0",
    );
    rejected(&["--grid", "observer.l_b=0:1e4:3:log"], "passes through 0");
    // Two options on the same path (or one inside the other).
    rejected(
        &["--set", "observer.c=1", "--grid", "observer.c=1:2:3"],
        "two options on the same path",
    );
    rejected(
        &[
            "--set",
            "train.masses_kg=[1,2,3]",
            "--set",
            "train.masses_kg[0]=1",
        ],
        "two options on the same path",
    );
    // More than 10^7 runs in total, with the number.
    rejected(
        &[
            "--seeds",
            "1000",
            "--grid",
            "observer.c=1:2:3000",
            "--grid",
            "observer.delta=1:2:2",
        ],
        "1000 seeds × 6000 points × 1 fault vectors × 3 strategies = 18000000 runs, more than 10000000",
    );
    // The fault vectors have their own options.
    rejected(&["--set", "faults.rho[0]=0.5"], "--rho");
    // A combination of values that is valid alone but not together is refused too.
    rejected(
        &[
            "--set",
            "sim.dt_s=0.001,120",
            "--set",
            "profile.duration_s=150,110",
        ],
        "--set sim.dt_s=120, --set profile.duration_s=110: sim.dt_s = 120",
    );
}

fn ok(args: &[&str]) -> String {
    let o = xtask().args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    stderr(&o)
}

fn records(dir: &Path) -> Vec<Value> {
    let mut v: Vec<Value> = fs::read_to_string(dir.join("runs.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    v.sort_by_key(|r| r["index"].as_u64().unwrap());
    v
}

#[test]
fn points_are_named_everywhere_and_each_is_the_scenario_with_that_value() {
    let s = fast_paper("points");
    let p = s.to_str().unwrap();
    let dir = temp_path("points");
    let d = dir.to_str().unwrap();
    let args = [
        "sweep",
        p,
        "--seeds",
        "2",
        "--set",
        "observer.c=0,2e4",
        "--grid",
        "observer.l_b=2e4:3e4:2",
        "--strategies",
        "tdobc,idobc_oracle",
        "--threads",
        "2",
        "--out",
        d,
    ];
    let err = ok(&args);
    // c does not enter the synthesis, l_b does: 2 designs for 4 points.
    assert!(
        err.contains("4 points × 1 fault vector(s), K for 2 distinct design(s)"),
        "{err}"
    );
    let manifest: Value =
        serde_json::from_slice(&fs::read(dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(
        manifest["params"],
        json!([{"path": "observer.c", "values": [0, 20000]}, {"path": "observer.l_b", "values": [20000, 30000]}])
    );
    assert_eq!(manifest["total_runs"], 16);
    let recs = records(&dir);
    assert_eq!(recs.len(), 16);
    let summary: Value =
        serde_json::from_slice(&fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["by_point"].as_array().unwrap().len(), 4);
    assert_eq!(
        summary["by_point"][1]["point"],
        json!({"observer.c": 0, "observer.l_b": 30000})
    );
    assert_eq!(summary["by_point"][1]["by_strategy"]["tdobc"]["runs"], 2);

    // Point 2 (c = 2e4, l_b = 2e4) is a plain sweep of the scenario with those values.
    let single = scenario_with("point2", |j| {
        j["sim"]["dt_s"] = 0.005.into();
        j["observer"]["c"] = 2e4.into();
        j["observer"]["l_b"] = 2e4.into();
    });
    let sdir = temp_path("point2-dir");
    ok(&[
        "sweep",
        single.to_str().unwrap(),
        "--seeds",
        "2",
        "--strategies",
        "tdobc,idobc_oracle",
        "--threads",
        "1",
        "--out",
        sdir.to_str().unwrap(),
    ]);
    let plain = records(&sdir);
    let mine: Vec<&Value> = recs.iter().filter(|r| r["point_index"] == 2).collect();
    assert_eq!(mine.len(), plain.len());
    for (a, b) in mine.iter().zip(&plain) {
        assert_eq!(
            a["point"],
            json!({"observer.c": 20000, "observer.l_b": 20000})
        );
        assert_eq!((&a["seed"], &a["strategy"]), (&b["seed"], &b["strategy"]));
        assert_eq!(
            a["metrics"], b["metrics"],
            "seed {} {}",
            a["seed"], a["strategy"]
        );
    }

    // Shards of the point sweep merge into the same summary.
    let mut shards = Vec::new();
    for i in 0..3 {
        let sd = temp_path(&format!("points-shard{i}"));
        let shard = format!("{i}/3");
        let mut a = args.to_vec();
        a.truncate(a.len() - 2);
        a.extend(["--shard", &shard, "--out", sd.to_str().unwrap()]);
        ok(&a);
        shards.push(sd);
    }
    let merged = temp_path("points-merged");
    let mut a = vec!["merge"];
    a.extend(shards.iter().map(|s| s.to_str().unwrap()));
    a.extend(["--out", merged.to_str().unwrap()]);
    ok(&a);
    assert_eq!(
        fs::read(merged.join("summary.json")).unwrap(),
        fs::read(dir.join("summary.json")).unwrap()
    );
    for x in shards.iter().chain([&dir, &sdir, &merged]) {
        let _ = fs::remove_dir_all(x);
    }
}

fn before(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/sweep-before")
        .join(name)
}

/// The sweeps whose outputs were saved before a change, each with its scenario file: three on
/// the paper case before `--set/--grid` existed, and one on the sampled controller
/// (`metro-b6`: sensors, limits, drive lag and dead time; two fault vectors, 5 seeds, so
/// batches are partial) saved at b953dfd, when sampled runs were not batched yet. Thread count 1,
/// so runs.jsonl is in index order. If a change to the simulator or its metrics changes them
/// on purpose, regenerate with the commands below and say so in the commit.
const BEFORE: [(&str, &str, &[&str]); 4] = [
    ("plain", "paper.json", &["--seeds", "2"]),
    (
        "rho",
        "paper.json",
        &[
            "--seeds",
            "2",
            "--rho",
            "1,0.8,0.6;1,1,1",
            "--strategies",
            "tdobc,idobc_causal",
        ],
    ),
    (
        "shard",
        "paper.json",
        &[
            "--seeds",
            "2",
            "--rho",
            "1,0.8,0.6;1,1,1",
            "--strategies",
            "tdobc,idobc_causal",
            "--shard",
            "1/2",
        ],
    ),
    (
        "sampled",
        "metro-b6.json",
        &[
            "--seeds",
            "5",
            "--rho",
            "1,0.7,1;1,1,1",
            "--strategies",
            "tdobc,idobc_causal,idobc_robust",
        ],
    ),
];

#[test]
fn sweeps_without_the_new_options_write_the_bytes_they_wrote_before() {
    for (name, file, extra) in BEFORE {
        let p = paper_path().with_file_name(file);
        let dir = temp_path(&format!("before-{name}"));
        let mut args = vec![
            "sweep",
            p.to_str().unwrap(),
            "--threads",
            "1",
            "--out",
            dir.to_str().unwrap(),
        ];
        args.extend(extra);
        let log = ok(&args);
        // Every case of these sweeps is batched now (it was not when "sampled" was saved).
        if sim_runner::BatchKernel::detect().is_some() {
            assert!(!log.contains("scalar path"), "{name}: {log}");
        }
        for f in ["manifest.json", "runs.jsonl", "summary.json"] {
            assert!(
                fs::read(dir.join(f)).unwrap() == fs::read(before(name).join(f)).unwrap(),
                "{name}/{f} differs from the output saved before"
            );
        }
        // Resuming the saved records (nothing left to run) rewrites the saved summary exactly.
        let resumed = temp_path(&format!("before-{name}-resume"));
        fs::create_dir_all(&resumed).unwrap();
        for f in ["manifest.json", "runs.jsonl"] {
            fs::copy(before(name).join(f), resumed.join(f)).unwrap();
        }
        let mut args = vec![
            "sweep",
            p.to_str().unwrap(),
            "--threads",
            "2",
            "--out",
            resumed.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = xtask().args(&args).output().unwrap();
        assert!(
            o.status.success() && stdout(&o).contains("run now"),
            "{}",
            stderr(&o)
        );
        assert!(stdout(&o).contains(" 0 run now"), "{}", stdout(&o));
        assert!(
            fs::read(resumed.join("summary.json")).unwrap()
                == fs::read(before(name).join("summary.json")).unwrap(),
            "{name}: resumed summary differs"
        );
        let _ = fs::remove_dir_all(&dir);
        let _ = fs::remove_dir_all(&resumed);
    }
}

#[test]
fn sweep_report_draws_the_metric_and_writes_every_run_to_csv() {
    let s = fast_paper("report");
    let dir = temp_path("report");
    let d = dir.to_str().unwrap();
    ok(&[
        "sweep",
        s.to_str().unwrap(),
        "--seeds",
        "4",
        "--grid",
        "observer.c=5e3:4e4:4",
        "--rho",
        "1,0.8,0.6;1,1,1",
        "--out",
        d,
    ]);
    let o = xtask().args(["sweep-report", d]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |f: &str| fs::read_to_string(dir.join(f)).unwrap();
    // One figure per swept parameter (c, and rho with two fault vectors), the box plots.
    for f in [
        "metric-vs-observer_c.svg",
        "metric-vs-rho.svg",
        "boxplots.svg",
    ] {
        let svg = read(f);
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{f}"
        );
        assert!(svg.contains("position_m.mae"), "{f}");
        if f.starts_with("metric-vs") {
            // Per strategy a median line and a p5–p95 band.
            assert_eq!(svg.matches("<polyline").count(), 3, "{f}");
            assert_eq!(svg.matches("<polygon").count(), 3, "{f}");
        } else {
            // 4 points × 2 fault vectors × 3 strategies boxes.
            assert_eq!(svg.matches("<rect x=").count() - 1, 24, "{f}");
        }
    }
    // The median of the band is the nearest-rank median of the runs at that value.
    let recs = records(&dir);
    let mut at: Vec<f64> = recs
        .iter()
        .filter(|r| r["strategy"] == "tdobc" && r["point"]["observer.c"] == 5000)
        .map(|r| r["metrics"]["position_m"]["mae"].as_f64().unwrap())
        .collect();
    assert_eq!(at.len(), 8);
    at.sort_by(f64::total_cmp);
    let html = read("index.html");
    assert!(
        html.contains(&format!("{:.4e}", at[3])),
        "median {:.4e} not in index.html",
        at[3]
    );
    assert_eq!(html.matches("<svg").count(), 3);
    for link in ["runs.csv", "summary.json", "manifest.json", "runs.jsonl"] {
        assert!(html.contains(&format!("href=\"{link}\"")), "{link}");
    }
    // runs.csv: a header and one row per run in index order, every metric exact.
    let csv = read("runs.csv");
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 1 + recs.len());
    let head = &rows[0];
    assert_eq!(
        &head[..8],
        &[
            "index",
            "seed",
            "point_index",
            "observer.c",
            "rho_index",
            "rho",
            "strategy",
            "diverged_at_s"
        ]
    );
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    for (row, rec) in rows[1..].iter().zip(&recs) {
        assert_eq!(row.len(), head.len());
        assert_eq!(row[0], rec["index"].to_string());
        assert_eq!(row[3], rec["point"]["observer.c"].to_string());
        assert_eq!(row[6], rec["strategy"].as_str().unwrap());
        for m in ["position_m.mae", "energy_kwh", "per_unit.1.coupler_m.max"] {
            let path: Vec<&str> = m.split('.').collect();
            let mut v = &rec["metrics"];
            for p in path {
                v = if let Ok(i) = p.parse::<usize>() {
                    &v[i]
                } else {
                    &v[p]
                };
            }
            let cell: f64 = row[col(m)].parse().unwrap();
            assert_eq!(cell.to_bits(), v.as_f64().unwrap().to_bits(), "{m}");
        }
    }
    // Another metric; bad input exits 2 naming the option, writing nothing.
    let o = xtask()
        .args([
            "sweep-report",
            d,
            "--metric",
            "energy_kwh",
            "--out",
            dir.join("energy").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        fs::read_to_string(dir.join("energy/boxplots.svg"))
            .unwrap()
            .contains("energy_kwh")
    );
    let o = xtask()
        .args([
            "sweep-report",
            d,
            "--metric",
            "position_m.maeX",
            "--out",
            dir.join("x").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("error: --metric: \"position_m.maeX\" is no metric"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("x").exists());
    let not_sweep = temp_path("not-a-sweep");
    fs::create_dir_all(&not_sweep).unwrap();
    let o = xtask()
        .args(["sweep-report", not_sweep.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(fs::read_dir(&not_sweep).unwrap().count(), 0);
    let _ = fs::remove_dir_all(&dir);
    let _ = fs::remove_dir_all(&not_sweep);
}
