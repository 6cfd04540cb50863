//! The bookkeeping of a 10⁶-run sweep (3 strategies × 333 334 seeds of the paper case): resume
//! with nothing left to run (reading runs.jsonl and writing the summary) and the merge of 4
//! shards, each measured with `/usr/bin/time -v` for peak memory and wall time. The records are
//! built synthetically from the metrics of real runs, every numeric leaf scaled per run so that
//! the percentiles have something to sort. Ignored (it writes about 5 GB and takes minutes):
//!
//! ```text
//! cargo test --release -p xtask --test integration bookkeeping:: -- --ignored --nocapture
//! ```
//!
//! Figures in docs/performance.md#sweep-bookkeeping. Limits checked: 1 GB and 60 s each.

use crate::common;
use common::*;
use serde_json::Value;
use sim_runner::sweep::{self, Manifest, RunRecord, Shard, SweepConfig};
use std::fs;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::process::Command;

const SEEDS: u64 = 333_334;

fn scale_leaves(v: &mut Value, f: f64) {
    match v {
        Value::Number(n) => {
            if let Some(x) = n.as_f64()
                && !n.is_u64()
            {
                *v = serde_json::Number::from_f64(x * f).map_or(Value::Null, Value::Number);
            }
        }
        Value::Object(m) => m.values_mut().for_each(|x| scale_leaves(x, f)),
        Value::Array(a) => a.iter_mut().for_each(|x| scale_leaves(x, f)),
        _ => {}
    }
}

/// Peak RSS (bytes) and wall time (s) of `cmd` under /usr/bin/time -v.
fn measured(args: &[&str]) -> (u64, f64, String) {
    let o = Command::new("/usr/bin/time")
        .arg("-v")
        .arg(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("/usr/bin/time");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{args:?}: {err}");
    let field = |name: &str| {
        err.lines()
            .find_map(|l| l.trim().strip_prefix(name))
            .unwrap_or_else(|| panic!("no {name} in {err}"))
            .trim()
            .to_string()
    };
    let kb: u64 = field("Maximum resident set size (kbytes):")
        .parse()
        .unwrap();
    let wall = field("Elapsed (wall clock) time (h:mm:ss or m:ss):");
    let secs = wall
        .split(':')
        .fold(0.0, |acc, x| acc * 60.0 + x.parse::<f64>().unwrap());
    (
        kb * 1024,
        secs,
        String::from_utf8_lossy(&o.stdout).into_owned(),
    )
}

#[test]
#[ignore = "writes ~5 GB; run by hand for docs/performance.md"]
fn million_run_bookkeeping_fits_in_1_gb_and_60_s() {
    if !Path::new("/usr/bin/time").exists() {
        println!("skipped: /usr/bin/time is absent");
        return;
    }
    let root = temp_path("million");
    fs::create_dir_all(&root).unwrap();
    // Metrics of real runs, one per strategy.
    let real = root.join("real");
    let p = paper_path();
    let o = run(&[
        "sweep",
        p.to_str().unwrap(),
        "--seeds",
        "1",
        "--out",
        real.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut templates: Vec<RunRecord> = fs::read_to_string(real.join(sweep::RUNS))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    templates.sort_by_key(|r| r.index);

    let scenario = sim_runner::Scenario::load(&p).unwrap();
    let config = |out: &Path, shard: Shard| SweepConfig {
        scenario: sweep::scenario_id(&scenario),
        seeds: SEEDS,
        rho: vec![scenario.rho()],
        params: Vec::new(),
        strategies: templates.iter().map(|r| r.strategy.clone()).collect(),
        shard,
        threads: 2,
        out: out.to_path_buf(),
    };
    let whole = root.join("whole");
    let shards: Vec<_> = (0..4).map(|i| root.join(format!("shard{i}"))).collect();
    let mut writers = Vec::new();
    for (dir, shard) in std::iter::once((&whole, Shard::WHOLE)).chain(
        shards
            .iter()
            .zip((0..4).map(|i| Shard { index: i, count: 4 })),
    ) {
        fs::create_dir_all(dir).unwrap();
        let m = Manifest::of(&config(dir, shard)).unwrap();
        fs::write(dir.join(sweep::MANIFEST), m.to_bytes()).unwrap();
        writers.push(BufWriter::new(
            fs::File::create(dir.join(sweep::RUNS)).unwrap(),
        ));
    }
    let total = SEEDS * 3;
    for index in 0..total {
        let mut rec = templates[(index % 3) as usize].clone();
        rec.index = index;
        rec.seed = index / 3;
        // A deterministic factor in [0.5, 1.5) per run.
        let h = index.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 11;
        scale_leaves(&mut rec.metrics, 0.5 + h as f64 / (1u64 << 53) as f64);
        let line = rec.to_line();
        writers[0].write_all(line.as_bytes()).unwrap();
        writers[1 + (index % 4) as usize]
            .write_all(line.as_bytes())
            .unwrap();
    }
    for w in writers {
        w.into_inner().unwrap().sync_all().unwrap();
    }
    let size = fs::metadata(whole.join(sweep::RUNS)).unwrap().len();
    println!("runs.jsonl: {total} runs, {size} bytes");

    let seeds = SEEDS.to_string();
    let w = whole.to_str().unwrap();
    let (rss, secs, out) = measured(&[
        "sweep",
        p.to_str().unwrap(),
        "--seeds",
        &seeds,
        "--threads",
        "2",
        "--out",
        w,
    ]);
    assert!(
        out.contains(&format!("{total} runs ({total} resumed, 0 run now")),
        "{out}"
    );
    println!(
        "resume + summary: peak RSS {:.0} MB, {secs:.1} s",
        rss as f64 / 1e6
    );
    assert!(
        rss <= 1_000_000_000 && secs <= 60.0,
        "resume: {rss} B, {secs} s"
    );

    let merged = root.join("merged");
    let mut args = vec!["merge"];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    args.extend(["--out", merged.to_str().unwrap()]);
    let (rss_m, secs_m, _) = measured(&args);
    println!(
        "merge of 4 shards: peak RSS {:.0} MB, {secs_m:.1} s",
        rss_m as f64 / 1e6
    );
    assert!(
        rss_m <= 1_000_000_000 && secs_m <= 60.0,
        "merge: {rss_m} B, {secs_m} s"
    );
    assert!(
        fs::read(merged.join(sweep::SUMMARY)).unwrap()
            == fs::read(whole.join(sweep::SUMMARY)).unwrap(),
        "merged summary differs from the one-machine summary"
    );
    assert!(
        fs::read(merged.join(sweep::RUNS)).unwrap() == fs::read(whole.join(sweep::RUNS)).unwrap(),
        "merged runs.jsonl differs (both are in index order)"
    );
    fs::remove_dir_all(&root).unwrap();
}
