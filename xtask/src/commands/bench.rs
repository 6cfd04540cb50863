//! `cargo xtask bench`: runs the criterion benches of `benches/` and writes a dashboard.
//!
//! Criterion leaves one directory per benchmark under `<target>/criterion/`, each with
//! `new/benchmark.json` (its id) and `new/estimates.json` (the latest run), and
//! `<baseline>/estimates.json` for a baseline saved with `--save-baseline`. This walks that tree,
//! so any bench added later shows up by itself, and writes `<target>/bench/summary.md` and
//! `summary.json`: one row per bench with the median, its 95 % interval and the MAD and, against a
//! baseline, the change. Criterion's HTML reports stay where criterion puts them; the summary links
//! to them.

use crate::error::CliError;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Only this bench target (`observer`, `closed_loop`, `scaling`, `synthesis`, `sweep`); default: all.
    #[arg(long, value_name = "NAME")]
    pub bench: Option<String>,
    /// Compare against the criterion baseline NAME (saved earlier with `--save-baseline NAME`);
    /// benches that have no such baseline are measured and shown without a change.
    #[arg(long, value_name = "NAME")]
    pub baseline: Option<String>,
    /// Save this run as the criterion baseline NAME.
    #[arg(long, value_name = "NAME", conflicts_with = "baseline")]
    pub save_baseline: Option<String>,
    /// Shorter warm-up and measurement (1 s and 3 s per bench) for a quick look.
    #[arg(long)]
    pub quick: bool,
    /// Do not run anything: summarize the results criterion already stored.
    #[arg(long)]
    pub summary_only: bool,
}

/// One benchmark's figures, in seconds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchRow {
    /// Criterion's full id, e.g. `observer/step/idobc_causal/24`.
    pub id: String,
    /// Median of the sample, in seconds.
    pub median_s: f64,
    /// 95 % confidence interval of the median, in seconds.
    pub median_ci_s: [f64; 2],
    /// Median absolute deviation of the sample in seconds, when criterion recorded it.
    pub mad_s: Option<f64>,
    /// Median of the baseline run in seconds, when one was asked for and exists.
    pub baseline_median_s: Option<f64>,
    /// Relative change of the median against the baseline (+0.1 = 10 % slower).
    pub change: Option<f64>,
    /// Criterion's HTML report of this bench, relative to the summary's directory.
    pub report: Option<String>,
}

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct BenchSummary {
    /// The machine the figures were measured on.
    pub machine: String,
    /// The baseline compared against, if any.
    pub baseline: Option<String>,
    /// One row per bench, sorted by id.
    pub rows: Vec<BenchRow>,
}

/// The target directory: `$CARGO_TARGET_DIR`, else the workspace's `target/`.
fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| crate::paths::workspace_root().join("target"))
}

fn read_json(path: &Path) -> Result<serde_json::Value, CliError> {
    let bytes = std::fs::read(path).map_err(|e| crate::error::io_failure(path, e))?;
    serde_json::from_slice(&bytes)
        .map_err(|e| CliError::Failure(format!("{}: {e}", path.display())))
}

fn number(v: &serde_json::Value, path: &[&str]) -> Option<f64> {
    path.iter().try_fold(v, |cur, key| cur.get(key))?.as_f64()
}

/// (median, [lower, upper], MAD) in seconds from a criterion `estimates.json`.
fn estimates(file: &Path) -> Result<(f64, [f64; 2], Option<f64>), CliError> {
    let v = read_json(file)?;
    let field = |path: &[&str]| {
        number(&v, path).ok_or_else(|| {
            CliError::Failure(format!(
                "{}: no number at {}",
                file.display(),
                path.join(".")
            ))
        })
    };
    let ns = 1e-9;
    Ok((
        field(&["median", "point_estimate"])? * ns,
        [
            field(&["median", "confidence_interval", "lower_bound"])? * ns,
            field(&["median", "confidence_interval", "upper_bound"])? * ns,
        ],
        number(&v, &["median_abs_dev", "point_estimate"]).map(|x| x * ns),
    ))
}

/// Every bench directory under `root`: those holding `new/estimates.json`.
fn bench_dirs(root: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for path in entries.filter_map(Result::ok).map(|e| e.path()) {
            if !path.is_dir() || path.file_name().is_some_and(|n| n == "report") {
                continue;
            }
            if path.file_name().is_some_and(|n| n == "new") {
                if path.join("estimates.json").is_file() {
                    found.push(dir.clone());
                }
            } else {
                stack.push(path);
            }
        }
    }
    found
}

/// The rows of the summary, from criterion's directory; `summary_dir` is where the links start.
pub fn collect(
    criterion: &Path,
    summary_dir: &Path,
    baseline: Option<&str>,
) -> Result<Vec<BenchRow>, CliError> {
    let mut rows = Vec::new();
    for dir in bench_dirs(criterion) {
        let id = read_json(&dir.join("new").join("benchmark.json"))
            .ok()
            .and_then(|b| b["full_id"].as_str().map(str::to_string))
            .unwrap_or_else(|| {
                dir.strip_prefix(criterion)
                    .unwrap_or(&dir)
                    .display()
                    .to_string()
            });
        let (median_s, median_ci_s, mad_s) = estimates(&dir.join("new").join("estimates.json"))?;
        let baseline_median_s = match baseline {
            Some(name) => {
                let file = dir.join(name).join("estimates.json");
                if file.is_file() {
                    Some(estimates(&file)?.0)
                } else {
                    None
                }
            }
            None => None,
        };
        let report = dir.join("report").join("index.html");
        let report = report
            .is_file()
            .then(|| relative_link(summary_dir, &report));
        rows.push(BenchRow {
            id,
            median_s,
            median_ci_s,
            mad_s,
            baseline_median_s,
            change: baseline_median_s.map(|b| median_s / b - 1.0),
            report,
        });
    }
    rows.sort_by(|a, b| a.id.cmp(&b.id));
    Ok(rows)
}

/// `to` as seen from `from` when both lie under a common directory (`../criterion/...`).
fn relative_link(from: &Path, to: &Path) -> String {
    let common = from
        .ancestors()
        .find(|a| to.starts_with(a))
        .unwrap_or(Path::new(""));
    let ups = from
        .strip_prefix(common)
        .map_or(0, |r| r.components().count());
    let rest = to.strip_prefix(common).unwrap_or(to);
    let mut link = "../".repeat(ups);
    link.push_str(&rest.display().to_string());
    link
}

/// A duration with a unit that keeps it readable.
pub fn human(seconds: f64) -> String {
    match seconds {
        x if x >= 1.0 => format!("{x:.3} s"),
        x if x >= 1e-3 => format!("{:.3} ms", x * 1e3),
        x if x >= 1e-6 => format!("{:.3} µs", x * 1e6),
        x => format!("{:.1} ns", x * 1e9),
    }
}

/// The Markdown of `summary.md`.
pub fn markdown(summary: &BenchSummary) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Benchmarks\n\nMachine: {}\n", summary.machine);
    match &summary.baseline {
        Some(b) => {
            let _ = writeln!(out, "Change against the criterion baseline `{b}`.\n");
        }
        None => {
            let _ = writeln!(
                out,
                "No baseline compared (save one with `cargo xtask bench --save-baseline NAME`, \
                 compare with `--baseline NAME`).\n"
            );
        }
    }
    let _ = writeln!(
        out,
        "| bench | median | 95 % interval | MAD | change | report |"
    );
    let _ = writeln!(out, "|---|---:|---|---:|---:|---|");
    for r in &summary.rows {
        let mad = r.mad_s.map_or_else(|| "–".to_string(), human);
        let change = r
            .change
            .map_or_else(|| "–".to_string(), |c| format!("{:+.1} %", 100.0 * c));
        let report = r
            .report
            .as_ref()
            .map_or_else(|| "–".to_string(), |l| format!("[html]({l})"));
        let _ = writeln!(
            out,
            "| `{}` | {} | {} .. {} | {} | {} | {} |",
            r.id,
            human(r.median_s),
            human(r.median_ci_s[0]),
            human(r.median_ci_s[1]),
            mad,
            change,
            report
        );
    }
    out
}

/// Logical cores and, on Linux, the CPU model.
pub fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".to_string());
    format!("{cores} logical cores, {model}")
}

/// `cargo xtask bench`.
pub fn main(args: BenchArgs) -> Result<(), CliError> {
    for name in [&args.baseline, &args.save_baseline].into_iter().flatten() {
        if name.is_empty() || name.contains(['/', '\\']) || name == "new" || name == "report" {
            return Err(CliError::Input(format!(
                "baseline name {name:?}: expected a plain name other than \"new\" or \"report\""
            )));
        }
    }
    if !args.summary_only {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut cmd = std::process::Command::new(cargo);
        cmd.current_dir(crate::paths::workspace_root())
            .args(["bench", "-p", "urt-benches"]);
        if let Some(b) = &args.bench {
            cmd.args(["--bench", b]);
        }
        cmd.arg("--");
        if args.quick {
            cmd.args(["--warm-up-time", "1", "--measurement-time", "3"]);
        }
        if let Some(b) = &args.baseline {
            // Lenient: a bench added since the baseline was saved (a new strategy, a new
            // group) is measured without a comparison instead of aborting the whole run.
            cmd.args(["--baseline-lenient", b]);
        }
        if let Some(b) = &args.save_baseline {
            cmd.args(["--save-baseline", b]);
        }
        let status = cmd
            .status()
            .map_err(|e| CliError::Failure(format!("cannot run cargo bench: {e}")))?;
        if !status.success() {
            return Err(CliError::Failure(format!("cargo bench failed ({status})")));
        }
    }
    let target = target_dir();
    let criterion = target.join("criterion");
    let out_dir = target.join("bench");
    let rows = collect(&criterion, &out_dir, args.baseline.as_deref())?;
    if rows.is_empty() {
        return Err(CliError::Failure(format!(
            "no criterion results under {} (run `cargo xtask bench` without --summary-only)",
            criterion.display()
        )));
    }
    if let Some(b) = &args.baseline
        && rows.iter().all(|r| r.baseline_median_s.is_none())
    {
        return Err(CliError::Input(format!(
            "baseline {b:?}: no bench under {} has it (save it first with --save-baseline {b})",
            criterion.display()
        )));
    }
    let summary = BenchSummary {
        machine: machine(),
        baseline: args.baseline.clone(),
        rows,
    };
    let md = markdown(&summary);
    let json = serde_json::to_vec_pretty(&summary)
        .map_err(|e| CliError::Failure(format!("summary.json: {e}")))?;
    std::fs::create_dir_all(&out_dir).map_err(|e| crate::error::io_failure(&out_dir, e))?;
    sim_runner::sweep::write_atomic(&out_dir.join("summary.json"), &json)
        .map_err(|e| CliError::Failure(e.to_string()))?;
    sim_runner::sweep::write_atomic(&out_dir.join("summary.md"), md.as_bytes())
        .map_err(|e| CliError::Failure(e.to_string()))?;
    outln!("{md}");
    outln!("wrote {}", out_dir.join("summary.md").display());
    outln!("wrote {}", out_dir.join("summary.json").display());
    Ok(())
}
