//! `cargo xtask bench`: runs the criterion benches of `benches/` and writes a dashboard.
//!
//! Criterion leaves one directory per benchmark under `<target>/criterion/`, each with
//! `new/benchmark.json` (its id) and `new/estimates.json` (the latest run), and
//! `<baseline>/estimates.json` for a baseline saved with `--save-baseline`. This walks that tree,
//! so any bench added later shows up by itself, and writes `<target>/bench/summary.md` and
//! `summary.json`: one row per bench with the median, its 95 % interval and the MAD and, against a
//! baseline, the change. Criterion's HTML reports stay where criterion puts them; the summary links
//! to them.
//!
//! `--instructions` runs the callgrind suite instead ([`super::instructions`]); the summary then
//! holds its counts beside the medians criterion stored last, and `<target>/bench/index.html`
//! plots every bench's counts over `bench/history.jsonl` ([`super::dashboard`]).

use super::instructions::{self, Counts, Entry, InstructionRow, IsaRun};
use crate::error::CliError;
use serde::{Deserialize, Serialize};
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
    /// Do not run anything: summarize the results criterion (and, with `--instructions`, the
    /// last instruction-count run) already stored.
    #[arg(long)]
    pub summary_only: bool,
    /// Run the instruction-count suite (callgrind, `benches/benches/instructions.rs`) on every
    /// instruction set this CPU has, instead of criterion.
    #[arg(long)]
    pub instructions: bool,
    /// Append the counts to the history (one entry per instruction set): for a deliberate
    /// change of the counts, after `--check` showed it.
    #[arg(long, requires = "instructions")]
    pub record: bool,
    /// Fail (exit 1) when a bench counts more than 3 % over the history's last entry of the same
    /// instruction set.
    #[arg(long, requires = "instructions")]
    pub check: bool,
    /// Why this entry is recorded (kept in the history with `--record`).
    #[arg(long, value_name = "TEXT", requires = "record")]
    pub note: Option<String>,
    /// The history file (default: `bench/history.jsonl` of the workspace).
    #[arg(long, value_name = "PATH", requires = "instructions")]
    pub history: Option<PathBuf>,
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
    /// The last instruction-count run, per bench and instruction set, against the history.
    pub instructions: Vec<InstructionRow>,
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
    if !summary.rows.is_empty() {
        criterion_table(&mut out, summary);
    }
    if !summary.instructions.is_empty() {
        let _ = writeln!(
            out,
            "{}",
            instructions::markdown(&summary.instructions, "bench/history.jsonl")
        );
    }
    out
}

fn criterion_table(out: &mut String, summary: &BenchSummary) {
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
    let _ = writeln!(out);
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

/// The last instruction-count run, kept in `<target>/bench/instructions.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct LastInstructions {
    machine: String,
    valgrind: String,
    runs: Vec<IsaRun>,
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
    let target = target_dir();
    let out_dir = target.join("bench");
    let last_file = out_dir.join("instructions.json");
    let history_file = args.history.clone().unwrap_or_else(|| {
        crate::paths::workspace_root()
            .join("bench")
            .join("history.jsonl")
    });
    // Read first: a malformed history is an input error before anything runs. Without
    // --instructions it only feeds the dashboard, which then goes without it.
    let history = if args.instructions {
        instructions::read_history(&history_file)?
    } else {
        instructions::read_history(&history_file).unwrap_or_default()
    };
    if args.instructions && !args.summary_only {
        let valgrind = instructions::tools()?;
        instructions::build_suite()?;
        // Every instruction set at the same time: counts do not depend on the load, and the
        // suites' long benches (MinGain) would otherwise leave a core idle at each one's end.
        let isas = instructions::isas();
        let results: Vec<Result<Counts, CliError>> = std::thread::scope(|s| {
            let handles: Vec<_> = isas
                .iter()
                .map(|(isa, value)| {
                    let home = target.join("gungraun").join(isa);
                    s.spawn(move || {
                        eprintln!("== instruction counts, ISA {isa}: started");
                        let t0 = std::time::Instant::now();
                        let counts = instructions::run_suite(value.as_deref(), &home)?;
                        eprintln!(
                            "== ISA {isa}: {} benches in {:.1} s",
                            counts.len(),
                            t0.elapsed().as_secs_f64()
                        );
                        Ok(counts)
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(CliError::Failure(
                            "an instruction-count run panicked".into(),
                        ))
                    })
                })
                .collect()
        });
        let mut runs = Vec::new();
        for ((isa, _), counts) in isas.into_iter().zip(results) {
            runs.push(IsaRun {
                isa,
                counts: counts?,
            });
        }
        let last = LastInstructions {
            machine: machine(),
            valgrind,
            runs,
        };
        let json = serde_json::to_vec_pretty(&last)
            .map_err(|e| CliError::Failure(format!("instructions.json: {e}")))?;
        std::fs::create_dir_all(&out_dir).map_err(|e| crate::error::io_failure(&out_dir, e))?;
        sim_runner::sweep::write_atomic(&last_file, &json)
            .map_err(|e| CliError::Failure(e.to_string()))?;
    } else if !args.summary_only {
        run_criterion(&args)?;
    }
    let last: Option<LastInstructions> = if last_file.is_file() {
        Some(
            serde_json::from_value(read_json(&last_file)?)
                .map_err(|e| CliError::Failure(format!("{}: {e}", last_file.display())))?,
        )
    } else {
        None
    };
    if args.instructions && last.is_none() {
        return Err(CliError::Failure(format!(
            "no instruction counts at {} (run `cargo xtask bench --instructions` without \
             --summary-only)",
            last_file.display()
        )));
    }
    let criterion = target.join("criterion");
    let rows = collect(&criterion, &out_dir, args.baseline.as_deref())?;
    if rows.is_empty() && !args.instructions {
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
    let runs = last.as_ref().map_or(&[][..], |l| &l.runs[..]);
    finish(
        &args,
        rows,
        runs,
        &history,
        &out_dir,
        &history_file,
        last.as_ref(),
    )
}

/// Writes the summary and the dashboard; then `--check` and `--record`.
fn finish(
    args: &BenchArgs,
    rows: Vec<BenchRow>,
    runs: &[IsaRun],
    history: &[Entry],
    out_dir: &Path,
    history_file: &Path,
    last: Option<&LastInstructions>,
) -> Result<(), CliError> {
    let summary = BenchSummary {
        machine: machine(),
        baseline: args.baseline.clone(),
        rows,
        instructions: instructions::rows(runs, history),
    };
    let md = markdown(&summary);
    let json = serde_json::to_vec_pretty(&summary)
        .map_err(|e| CliError::Failure(format!("summary.json: {e}")))?;
    let pending: &[IsaRun] = if args.record { &[] } else { runs };
    let mut recorded = history.to_vec();
    let new_entries: Vec<Entry> = match (args.record, last) {
        (true, Some(l)) => {
            let (commit, dirty) = instructions::commit(history_file)?;
            let date = instructions::utc_now();
            l.runs
                .iter()
                .map(|r| Entry {
                    commit: commit.clone(),
                    dirty,
                    date: date.clone(),
                    machine: l.machine.clone(),
                    valgrind: l.valgrind.clone(),
                    isa: r.isa.clone(),
                    note: args.note.clone(),
                    counts: r.counts.clone(),
                })
                .collect()
        }
        _ => Vec::new(),
    };
    recorded.extend(new_entries.iter().cloned());
    let html = super::dashboard::render(
        &recorded,
        pending,
        &summary.instructions,
        &summary.rows,
        &summary.machine,
    );
    std::fs::create_dir_all(out_dir).map_err(|e| crate::error::io_failure(out_dir, e))?;
    for (name, bytes) in [
        ("summary.json", &json[..]),
        ("summary.md", md.as_bytes()),
        ("index.html", html.as_bytes()),
    ] {
        sim_runner::sweep::write_atomic(&out_dir.join(name), bytes)
            .map_err(|e| CliError::Failure(e.to_string()))?;
    }
    outln!("{md}");
    for name in ["summary.md", "summary.json", "index.html"] {
        outln!("wrote {}", out_dir.join(name).display());
    }
    if args.check {
        for run in runs {
            if instructions::last_of(history, &run.isa).is_none() {
                outln!(
                    "warning: {} has no entry for instruction set {}: its counts are not gated \
                     (record one: URT_ISA={} cargo xtask bench --instructions --record --note WHY)",
                    history_file.display(),
                    run.isa,
                    run.isa
                );
            }
        }
        let bad = instructions::regressions(runs, history);
        if !bad.is_empty() {
            return Err(CliError::Failure(format!(
                "{} instruction count(s) over the gate (+{:.0} % of {}): {}; if the change is \
                 deliberate, record it with `cargo xtask bench --instructions --record --note \
                 WHY` (docs/performance.md#instruction-counts)",
                bad.len(),
                100.0 * instructions::MAX_INCREASE,
                history_file.display(),
                bad.join("; ")
            )));
        }
        outln!(
            "instruction counts within +{:.0} % of {}",
            100.0 * instructions::MAX_INCREASE,
            history_file.display()
        );
    }
    if !new_entries.is_empty() {
        instructions::append(history_file, &new_entries)?;
        outln!(
            "recorded {} entr{} in {}",
            new_entries.len(),
            if new_entries.len() == 1 { "y" } else { "ies" },
            history_file.display()
        );
    }
    Ok(())
}

/// `cargo bench -p urt-benches` with criterion's options.
fn run_criterion(args: &BenchArgs) -> Result<(), CliError> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = std::process::Command::new(cargo);
    cmd.current_dir(crate::paths::workspace_root())
        .args(["bench", "-p", "urt-benches"]);
    match &args.bench {
        Some(b) => {
            cmd.args(["--bench", b]);
        }
        None => {
            // Every criterion bench; the callgrind suite runs with --instructions only.
            for b in ["observer", "closed_loop", "scaling", "synthesis", "sweep"] {
                cmd.args(["--bench", b]);
            }
        }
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
    Ok(())
}
