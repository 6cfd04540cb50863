//! `cargo xtask bench [--bench NAME] [--summary-only]`: runs the criterion benches of
//! `benches/` and prints every benchmark's median with its 95 % interval.

use crate::error::CliError;
use std::path::{Path, PathBuf};

/// Arguments of `bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Only this bench target (e.g. `sweep`, `closed_loop`); default: all.
    #[arg(long, value_name = "NAME")]
    pub bench: Option<String>,
    /// Do not run anything: summarize the results criterion already stored.
    #[arg(long)]
    pub summary_only: bool,
}

/// Where criterion stores its results: `$CARGO_TARGET_DIR/criterion`, else `target/criterion`.
fn criterion_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| crate::paths::workspace_root().join("target"))
        .join("criterion")
}

/// Every `<id>/new/estimates.json` under `dir`, as (benchmark id, median, lower, upper) in ns.
fn medians(dir: &Path) -> Result<Vec<(String, f64, f64, f64)>, CliError> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.filter_map(Result::ok) {
            let p = e.path();
            if p.file_name().is_some_and(|n| n == "report") {
                continue;
            }
            if p.is_dir() {
                stack.push(p);
            } else if p.ends_with("new/estimates.json") {
                let read = |f: &Path| -> Result<serde_json::Value, CliError> {
                    let bytes = std::fs::read(f).map_err(|e| crate::error::io_failure(f, e))?;
                    serde_json::from_slice(&bytes)
                        .map_err(|e| CliError::Failure(format!("{}: {e}", f.display())))
                };
                let est = read(&p)?;
                let bench_json = p.with_file_name("benchmark.json");
                let id = read(&bench_json)
                    .ok()
                    .and_then(|b| b["full_id"].as_str().map(str::to_string))
                    .unwrap_or_else(|| {
                        p.parent()
                            .and_then(Path::parent)
                            .and_then(|x| x.strip_prefix(dir).ok())
                            .map_or_else(String::new, |x| x.display().to_string())
                    });
                let m = &est["median"];
                let num = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
                out.push((
                    id,
                    num(&m["point_estimate"]),
                    num(&m["confidence_interval"]["lower_bound"]),
                    num(&m["confidence_interval"]["upper_bound"]),
                ));
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

fn human(ns: f64) -> String {
    match ns {
        x if x >= 1e9 => format!("{:.3} s", x / 1e9),
        x if x >= 1e6 => format!("{:.3} ms", x / 1e6),
        x if x >= 1e3 => format!("{:.3} µs", x / 1e3),
        x => format!("{x:.1} ns"),
    }
}

/// `cargo xtask bench`.
pub fn main(args: BenchArgs) -> Result<(), CliError> {
    if !args.summary_only {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut cmd = std::process::Command::new(cargo);
        cmd.current_dir(crate::paths::workspace_root())
            .args(["bench", "-p", "urt-benches"]);
        if let Some(b) = &args.bench {
            cmd.args(["--bench", b]);
        }
        let status = cmd
            .status()
            .map_err(|e| CliError::Failure(format!("cannot run cargo bench: {e}")))?;
        if !status.success() {
            return Err(CliError::Failure(format!("cargo bench failed ({status})")));
        }
    }
    let dir = criterion_dir();
    let rows = medians(&dir)?;
    if rows.is_empty() {
        return Err(CliError::Failure(format!(
            "no criterion results under {}",
            dir.display()
        )));
    }
    outln!("criterion medians (95 % interval), from {}:", dir.display());
    for (id, med, lo, hi) in rows {
        outln!(
            "  {id:<48} {:>12}  [{} .. {}]",
            human(med),
            human(lo),
            human(hi)
        );
    }
    Ok(())
}
