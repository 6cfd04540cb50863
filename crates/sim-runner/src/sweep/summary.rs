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
//! The summary is a function of the set of records only: they are held by run index
//! ([`RunTable`]), so it does not depend on completion order, thread count, resume or sharding.

use super::files::{Manifest, config_of};
use super::params::point_values;
use super::table::RunTable;
use serde_json::{Map, Value, json};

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

/// Statistics of one metric (values given in ascending run-index order); `scratch` is reused
/// for the sort.
fn stats(values: &[f64], scratch: &mut Vec<f64>) -> Value {
    let n = values.len();
    let sum = values.iter().fold(0.0, |acc, &x| acc + x);
    scratch.clear();
    scratch.extend_from_slice(values);
    scratch.sort_unstable_by(f64::total_cmp);
    let sorted = &scratch[..];
    json!({
        "n": n,
        "mean": sum / n as f64,
        "min": sorted[0],
        "p50": nearest_rank(sorted, 50),
        "p95": nearest_rank(sorted, 95),
        "max": sorted[n - 1],
    })
}

/// The table and its metric columns in name order (the order of the summary's keys).
struct Ctx<'a> {
    table: &'a RunTable,
    order: Vec<usize>,
}

impl Ctx<'_> {
    /// Statistics of the runs at `positions` (ascending).
    fn group(&self, positions: &[u32]) -> Value {
        let t = self.table;
        let kept: Vec<u32> = positions
            .iter()
            .copied()
            .filter(|&p| !t.diverged_at(p as usize))
            .collect();
        let diverged = positions.len() - kept.len();
        let mut metrics = Map::new();
        let (mut values, mut scratch) = (Vec::new(), Vec::new());
        for &k in &self.order {
            let col = t.column(k);
            values.clear();
            values.extend(
                kept.iter()
                    .map(|&p| col[p as usize])
                    .filter(|x| !x.is_nan()),
            );
            if !values.is_empty() {
                metrics.insert(t.names()[k].clone(), stats(&values, &mut scratch));
            }
        }
        json!({ "runs": positions.len(), "diverged": diverged, "metrics": metrics })
    }

    fn by_strategy(&self, manifest: &Manifest, per_strategy: &[Vec<u32>]) -> Value {
        let mut out = Map::new();
        for (s, positions) in manifest.strategies.iter().zip(per_strategy) {
            out.insert(s.clone(), self.group(positions));
        }
        Value::Object(out)
    }

    fn by_rho(&self, manifest: &Manifest, per_rho: &[Vec<Vec<u32>>]) -> Value {
        let entries: Vec<Value> = manifest
            .rho
            .iter()
            .zip(per_rho)
            .enumerate()
            .map(|(k, (rho, groups))| {
                json!({ "rho_index": k, "rho": rho, "by_strategy": self.by_strategy(manifest, groups) })
            })
            .collect();
        Value::Array(entries)
    }
}

/// The positions of the table's runs, grouped: `[strategy]`, `[rho][strategy]`,
/// `[point][strategy]` and `[point][rho][strategy]` (the last two only with swept parameters),
/// each ascending.
type Groups = (
    Vec<Vec<u32>>,
    Vec<Vec<Vec<u32>>>,
    Vec<Vec<Vec<u32>>>,
    Vec<Vec<Vec<Vec<u32>>>>,
);

fn groups(manifest: &Manifest, table: &RunTable) -> Groups {
    let config = config_of(manifest, std::path::Path::new("."));
    let (ns, nr) = (manifest.strategies.len(), manifest.rho.len());
    let np = if manifest.params.is_empty() {
        0
    } else {
        config.points() as usize
    };
    let mut by_s = vec![Vec::new(); ns];
    let mut by_rs = vec![vec![Vec::new(); ns]; if nr > 1 { nr } else { 0 }];
    let mut by_ps = vec![vec![Vec::new(); ns]; np];
    let mut by_prs = vec![vec![vec![Vec::new(); ns]; if nr > 1 { nr } else { 0 }]; np];
    for pos in 0..table.positions() {
        if !table.present_at(pos) {
            continue;
        }
        let (_, p, r, s) = config.coordinates(table.index(pos));
        let (p, pos) = (p as usize, pos as u32);
        by_s[s].push(pos);
        if nr > 1 {
            by_rs[r][s].push(pos);
        }
        if np > 0 {
            by_ps[p][s].push(pos);
            if nr > 1 {
                by_prs[p][r][s].push(pos);
            }
        }
    }
    (by_s, by_rs, by_ps, by_prs)
}

/// The summary of the runs in `table` of the sweep described by `manifest`, as the bytes of
/// `summary.json`. The shard is named only when the sweep is split (so a merge of all shards gives
/// the same bytes as the unsharded sweep).
pub fn summarize(manifest: &Manifest, table: &RunTable) -> Vec<u8> {
    let mut order: Vec<usize> = (0..table.names().len()).collect();
    order.sort_by(|&a, &b| table.names()[a].cmp(&table.names()[b]));
    let ctx = Ctx { table, order };
    let (by_s, by_rs, by_ps, by_prs) = groups(manifest, table);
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
    root.insert("runs".into(), json!(table.len()));
    root.insert("diverged".into(), json!(table.diverged()));
    root.insert(
        "percentiles".into(),
        json!("nearest-rank: value of 1-based rank ceil(P*n/100) of the sorted values"),
    );
    root.insert("by_strategy".into(), ctx.by_strategy(manifest, &by_s));
    if manifest.rho.len() > 1 {
        root.insert("by_rho".into(), ctx.by_rho(manifest, &by_rs));
    }
    if !manifest.params.is_empty() {
        let entries: Vec<Value> = by_ps
            .iter()
            .enumerate()
            .map(|(p, groups)| {
                let mut o = Map::new();
                o.insert("point_index".into(), json!(p));
                o.insert(
                    "point".into(),
                    Value::Object(point_values(&manifest.params, p as u64)),
                );
                o.insert("by_strategy".into(), ctx.by_strategy(manifest, groups));
                if manifest.rho.len() > 1 {
                    o.insert("by_rho".into(), ctx.by_rho(manifest, &by_prs[p]));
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
