//! `summary.json`: statistics of every numeric metric, per strategy (and per fault vector).
//!
//! Definitions (also in `docs/sweep.md`):
//! - The metrics JSON of a run is flattened to its numeric leaves with dotted paths
//!   (`position_m.mae`, `per_unit.0.coupler_m.max`: array elements by their index). Non-numeric
//!   leaves and `null` are skipped.
//! - Statistics of one metric over the non-diverged runs of a group: `n` (how many values),
//!   `mean` (sum in ascending run-index order, divided by n), `min`, `p50`, `p95`, `max`.
//!   Percentiles are nearest-rank: with the n values sorted ascending (IEEE total order), `pP` is
//!   the value of 1-based rank ⌈P·n/100⌉ (computed in integers).
//! - Diverged runs count in `runs` and `diverged` but not in the metric statistics (their metrics
//!   cover only the time before divergence).
//!
//! The summary is a function of the set of records only: they are sorted by run index first,
//! so it does not depend on completion order, thread count, resume or sharding.

use super::files::Manifest;
use super::params::point_values;
use super::record::RunRecord;
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;

/// The summary format tag.
pub const SUMMARY_FORMAT: &str = "urt-dobc-sweep-summary/1";

/// Appends the numeric leaves of `value` to `out` as (dotted path, value).
///
/// ```
/// let v = serde_json::json!({"a": {"b": 1.5, "c": "x"}, "per_unit": [{"d": 2}], "n": null});
/// let mut out = Vec::new();
/// sim_runner::sweep::flatten_numeric("", &v, &mut out);
/// assert_eq!(out, vec![("a.b".to_string(), 1.5), ("per_unit.0.d".to_string(), 2.0)]);
/// ```
pub fn flatten_numeric(prefix: &str, value: &Value, out: &mut Vec<(String, f64)>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match value {
        Value::Number(n) => {
            if let Some(x) = n.as_f64() {
                out.push((prefix.to_string(), x));
            }
        }
        Value::Object(map) => {
            for (k, v) in map {
                flatten_numeric(&join(k), v, out);
            }
        }
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                flatten_numeric(&join(&i.to_string()), v, out);
            }
        }
        _ => {}
    }
}

/// The value of 1-based rank ⌈p·n/100⌉ of `sorted` (ascending, non-empty): the nearest-rank percentile.
///
/// ```
/// let v = [1.0, 2.0, 3.0, 4.0];
/// assert_eq!(sim_runner::sweep::nearest_rank(&v, 50), 2.0);
/// assert_eq!(sim_runner::sweep::nearest_rank(&v, 95), 4.0);
/// assert_eq!(sim_runner::sweep::nearest_rank(&v, 100), 4.0);
/// ```
pub fn nearest_rank(sorted: &[f64], p: u32) -> f64 {
    assert!(
        !sorted.is_empty() && (1..=100).contains(&p),
        "nearest_rank needs values and 1 <= p <= 100"
    );
    let n = sorted.len() as u64;
    let rank = (u64::from(p) * n).div_ceil(100).max(1);
    sorted[(rank - 1) as usize]
}

/// Statistics of one metric (values given in ascending run-index order).
fn stats(values: &[f64]) -> Value {
    let n = values.len();
    let sum = values.iter().fold(0.0, |acc, &x| acc + x);
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    json!({
        "n": n,
        "mean": sum / n as f64,
        "min": sorted[0],
        "p50": nearest_rank(&sorted, 50),
        "p95": nearest_rank(&sorted, 95),
        "max": sorted[n - 1],
    })
}

/// Statistics of a group of records (ascending index).
fn group(records: &[&RunRecord]) -> Value {
    let mut metrics: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut diverged = 0u64;
    let mut leaves = Vec::new();
    for r in records {
        if r.diverged_at_s.is_some() {
            diverged += 1;
            continue;
        }
        leaves.clear();
        flatten_numeric("", &r.metrics, &mut leaves);
        for (k, v) in leaves.drain(..) {
            metrics.entry(k).or_default().push(v);
        }
    }
    let metrics: Map<String, Value> = metrics.into_iter().map(|(k, v)| (k, stats(&v))).collect();
    json!({ "runs": records.len(), "diverged": diverged, "metrics": metrics })
}

fn by_strategy(manifest: &Manifest, records: &[&RunRecord]) -> Value {
    let mut out = Map::new();
    for s in &manifest.strategies {
        let mine: Vec<&RunRecord> = records
            .iter()
            .copied()
            .filter(|r| &r.strategy == s)
            .collect();
        out.insert(s.clone(), group(&mine));
    }
    Value::Object(out)
}

fn by_rho(manifest: &Manifest, records: &[&RunRecord]) -> Value {
    let per_rho: Vec<Value> = manifest
        .rho
        .iter()
        .enumerate()
        .map(|(k, rho)| {
            let mine: Vec<&RunRecord> = records
                .iter()
                .copied()
                .filter(|r| r.rho_index == k)
                .collect();
            json!({ "rho_index": k, "rho": rho, "by_strategy": by_strategy(manifest, &mine) })
        })
        .collect();
    Value::Array(per_rho)
}

/// The summary of `records` (any order) of the sweep described by `manifest`, as the bytes of
/// `summary.json`. The shard is named only when the sweep is split (so a merge of all shards gives
/// the same bytes as the unsharded sweep).
pub fn summarize(manifest: &Manifest, records: &[RunRecord]) -> Vec<u8> {
    let mut sorted: Vec<&RunRecord> = records.iter().collect();
    sorted.sort_by_key(|r| r.index);
    let mut root = Map::new();
    root.insert("format".into(), json!(SUMMARY_FORMAT));
    root.insert("scenario".into(), json!(manifest.scenario));
    root.insert("seeds".into(), json!(manifest.seeds));
    root.insert("rho".into(), json!(manifest.rho));
    if !manifest.params.is_empty() {
        root.insert("params".into(), json!(manifest.params));
    }
    root.insert("strategies".into(), json!(manifest.strategies));
    if manifest.shard.count > 1 {
        root.insert("shard".into(), json!(manifest.shard));
    }
    root.insert("runs".into(), json!(sorted.len()));
    root.insert(
        "diverged".into(),
        json!(sorted.iter().filter(|r| r.diverged_at_s.is_some()).count()),
    );
    root.insert(
        "percentiles".into(),
        json!("nearest-rank: value of 1-based rank ceil(P*n/100) of the sorted values"),
    );
    root.insert("by_strategy".into(), by_strategy(manifest, &sorted));
    if manifest.rho.len() > 1 {
        root.insert("by_rho".into(), by_rho(manifest, &sorted));
    }
    if !manifest.params.is_empty() {
        let points = super::files::config_of(manifest, std::path::Path::new(".")).points();
        let mut per_point: Vec<Vec<&RunRecord>> = vec![Vec::new(); points as usize];
        for r in &sorted {
            if let Some(p) = r.point_index.filter(|&p| p < points) {
                per_point[p as usize].push(r);
            }
        }
        let entries: Vec<Value> = per_point
            .iter()
            .enumerate()
            .map(|(p, mine)| {
                let mut o = Map::new();
                o.insert("point_index".into(), json!(p));
                o.insert(
                    "point".into(),
                    Value::Object(point_values(&manifest.params, p as u64)),
                );
                o.insert("by_strategy".into(), by_strategy(manifest, mine));
                if manifest.rho.len() > 1 {
                    o.insert("by_rho".into(), by_rho(manifest, mine));
                }
                Value::Object(o)
            })
            .collect();
        root.insert("by_point".into(), Value::Array(entries));
    }
    let mut s =
        serde_json::to_string_pretty(&Value::Object(root)).expect("a summary always serializes");
    s.push('\n');
    s.into_bytes()
}
