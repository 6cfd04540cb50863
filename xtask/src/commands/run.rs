//! `cargo xtask run SCENARIO --out DIR [--traces] [--plots] [--strategies LIST]`: the four
//! strategies (or those of `--strategies`) on one scenario (`--plots` also writes the figures
//! and index.html).

use crate::error::CliError;
use sim_runner::{Prepared, Report, StrategyKind, prepare, report::run_report_for, write_outputs};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The scenario file (JSON, see docs/scenario.md).
    pub scenario: PathBuf,
    /// Output directory: report.json (+ traces.csv, *.svg).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Also write traces.csv (every `sim.trace_stride`-th sample of every strategy).
    #[arg(long)]
    pub traces: bool,
    /// Also write the SVG figures and index.html, one page with the tables, the synthesis
    /// summary and every figure (implies --traces: the figures are drawn from them).
    #[arg(long)]
    pub plots: bool,
    /// Strategies, comma-separated, from tdobc, idobc_oracle, idobc_causal, idobc_robust
    /// (default: all four), as for `sweep --strategies`.
    #[arg(long, value_name = "LIST")]
    pub strategies: Option<String>,
}

/// What [`simulate`] produced.
pub struct Simulated {
    /// The report written.
    pub report: Report,
    /// Files written, in order.
    pub files: Vec<PathBuf>,
    /// Seconds spent preparing (model, synthesis of K).
    pub prepare_s: f64,
    /// Seconds spent simulating and writing.
    pub run_s: f64,
}

/// Prepares, runs `strategies` and writes the outputs (atomically) into `out`.
pub fn simulate(
    scenario: &sim_runner::Scenario,
    strategies: &[StrategyKind],
    out: &Path,
    traces: bool,
    plots: bool,
) -> Result<Simulated, CliError> {
    let t0 = Instant::now();
    let prepared: Prepared = prepare(scenario)?;
    let prepare_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let started = std::time::SystemTime::now() - std::time::Duration::from_secs(1);
    let record = traces || plots;
    let (report, tr) = run_report_for(&prepared, strategies, record)?;
    write_outputs(out, &report, tr.as_ref(), plots)?;
    let run_s = t1.elapsed().as_secs_f64();
    let mut files = vec![out.join("report.json")];
    if record {
        files.push(out.join("traces.csv"));
    }
    if plots {
        let mut svgs: Vec<PathBuf> = std::fs::read_dir(out)
            .map_err(|e| crate::error::io_failure(out, e))?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "svg"))
            // Only the figures of this run, not older ones in the same directory.
            .filter(|p| {
                std::fs::metadata(p)
                    .and_then(|m| m.modified())
                    .is_ok_and(|t| t >= started)
            })
            .collect();
        svgs.sort();
        files.extend(svgs);
        files.push(out.join("index.html"));
    }
    Ok(Simulated {
        report,
        files,
        prepare_s,
        run_s,
    })
}

/// Prints the per-strategy position/speed MAE and the divergence of a report.
pub fn print_brief(report: &Report) {
    for (k, s) in report.strategies.iter() {
        let v = serde_json::to_value(&s.metrics).unwrap_or_default();
        let get = |a: &str, b: &str| {
            v[a][b]
                .as_f64()
                .map_or("-".to_string(), |x| format!("{x:.4e}"))
        };
        outln!(
            "{:<13} position MAE {} m, speed MAE {} m/s{}",
            k.as_str(),
            get("position_m", "mae"),
            get("speed_mps", "mae"),
            s.diverged_at_s
                .map_or(String::new(), |t| format!(", DIVERGED at {t} s"))
        );
    }
}

/// `cargo xtask run`.
pub fn main(args: RunArgs) -> Result<(), CliError> {
    let strategies =
        super::sweep::parse_strategies(args.strategies.as_deref(), &StrategyKind::ALL)?;
    let scenario = super::load_scenario(&args.scenario)?;
    let sim = simulate(&scenario, &strategies, &args.out, args.traces, args.plots)?;
    print_brief(&sim.report);
    print_written(&sim);
    Ok(())
}

/// The files a run wrote and what it cost, after the tables (`run` and `paper`).
pub fn print_written(sim: &Simulated) {
    for f in &sim.files {
        outln!("wrote {}", f.display());
    }
    outln!(
        "(prepare {:.2} s, simulate and write {:.2} s)",
        sim.prepare_s,
        sim.run_s
    );
}
