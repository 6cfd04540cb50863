//! `cargo xtask sweep SCENARIO --seeds N [--set PATH=V1,V2,…]… [--grid PATH=START:STOP:COUNT[:log]]…
//! [--rho LIST | --rho-grid MIN:STEP] [--threads T] [--shard I/N] [--strategies LIST] [--no-batch] --out DIR`:
//! Monte Carlo over (seed × point × fault vector × strategy).
//!
//! Order of work: every argument and the scenario are checked (every point of the swept
//! parameters is a valid scenario), then the output directory (free, or the same sweep to
//! resume), then K is synthesized once per distinct design, and only then is the directory
//! created. Any failure before that leaves nothing behind.

use crate::error::CliError;
use crate::progress::Bar;
use sim_runner::sweep::{self, Points, Shard, SweepConfig};
use sim_runner::{Scenario, StrategyKind, prepare};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// The scenario file (JSON).
    pub scenario: PathBuf,
    /// Number of seeds; the seeds are 0..N, each run's disturbance draw comes from its seed.
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub seeds: u64,
    /// Fault vectors: ';' between vectors, ',' between the n entries, e.g. "1,0.8,0.6;1,1,1".
    /// Default: the scenario's faults.rho.
    #[arg(
        long,
        value_name = "LIST",
        conflicts_with = "rho_grid",
        allow_hyphen_values = true
    )]
    pub rho: Option<String>,
    /// Every unit's ρ over MIN, MIN+STEP, …, 1 (all combinations over the units), e.g. 0.6:0.2.
    #[arg(long, value_name = "MIN:STEP", allow_hyphen_values = true)]
    pub rho_grid: Option<String>,
    /// A swept scenario field and its values, e.g. observer.c=5e3,2e4 (repeatable; JSON values,
    /// or strings such as rk4).
    #[arg(
        long = "set",
        value_name = "PATH=V1,V2,...",
        allow_hyphen_values = true
    )]
    pub set: Vec<String>,
    /// A swept scenario field on a grid of COUNT values from START to STOP, evenly spaced, or
    /// geometrically with :log, e.g. observer.l_b=1e4:1e5:5:log (repeatable).
    #[arg(
        long = "grid",
        value_name = "PATH=START:STOP:COUNT[:log]",
        allow_hyphen_values = true
    )]
    pub grid: Vec<String>,
    /// Worker threads (default: all cores). Results are identical for any value.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Run every run on the scalar path, one at a time, instead of in batches of SIMD lanes
    /// (the results are identical; for comparison).
    #[arg(long)]
    pub no_batch: bool,
    /// Run only shard I of N (0 <= I < N): the runs whose index mod N is I.
    #[arg(long, value_name = "I/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// Strategies, comma-separated, from tdobc, idobc_oracle, idobc_causal, idobc_robust
    /// (default: tdobc,idobc_oracle,idobc_causal, so that existing sweeps are unchanged).
    #[arg(long, value_name = "LIST")]
    pub strategies: Option<String>,
    /// Check everything (arguments, scenario, every point, the output directory, K of every
    /// design), print the plan, and stop: nothing is written.
    #[arg(long)]
    pub dry_run: bool,
    /// Output directory (manifest.json, runs.jsonl, summary.json).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `--strategies LIST` (of `sweep` and `run`): comma-separated names from tdobc,
/// idobc_oracle, idobc_causal, idobc_robust, each at most once; `default` without the flag.
pub(crate) fn parse_strategies(
    text: Option<&str>,
    default: &[StrategyKind],
) -> Result<Vec<StrategyKind>, CliError> {
    let Some(text) = text else {
        return Ok(default.to_vec());
    };
    let mut out = Vec::new();
    for name in text.split(',').map(str::trim) {
        let k = StrategyKind::ALL.into_iter().find(|k| k.as_str() == name).ok_or_else(|| {
            CliError::Input(format!("--strategies: unknown strategy {name:?}, expected tdobc, idobc_oracle, idobc_causal or idobc_robust"))
        })?;
        if out.contains(&k) {
            return Err(CliError::Input(format!(
                "--strategies: {name:?} appears twice"
            )));
        }
        out.push(k);
    }
    Ok(out)
}

/// The sweep configuration from the arguments and the scenario; input errors only. The swept
/// parameters are not yet checked against the scenario ([`Points::new`] does that).
pub fn config(
    args: &SweepArgs,
    scenario: &Scenario,
) -> Result<(SweepConfig, Vec<StrategyKind>), CliError> {
    let n = scenario.n();
    let rho = match (&args.rho, &args.rho_grid) {
        (Some(list), _) => sweep::parse_rho_list(list, n)?,
        (None, Some(grid)) => sweep::rho_grid(grid, n)?,
        (None, None) => vec![scenario.rho()],
    };
    let shard = args
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()?
        .unwrap_or(Shard::WHOLE);
    let strategies = parse_strategies(args.strategies.as_deref(), &StrategyKind::PAPER)?;
    let mut axes = Vec::new();
    for text in &args.set {
        axes.push(sweep::parse_set(text)?);
    }
    for text in &args.grid {
        axes.push(sweep::parse_grid(text)?);
    }
    let threads = match args.threads {
        Some(t) => t,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let config = SweepConfig {
        scenario: sweep::scenario_id(scenario),
        seeds: args.seeds,
        rho,
        params: axes,
        strategies: sweep::strategy_names(&strategies),
        shard,
        threads,
        out: args.out.clone(),
    };
    Ok((config, strategies))
}

/// One `Prepared` per case (point × fault vector), K synthesized once per distinct design.
fn prepare_all(
    scenario: &Scenario,
    points: &Points,
    config: &SweepConfig,
) -> Result<sweep::Cases, CliError> {
    let base = prepare(scenario)?;
    sweep::prepare_cases(&base, points, &config.rho, config.threads)?.map_err(|(c, e)| {
        let inner = CliError::from(*e);
        let (p, k) = (c / config.rho.len(), c % config.rho.len());
        let point = if config.params.is_empty() {
            String::new()
        } else {
            format!(
                "point {} {}, ",
                p + 1,
                serde_json::Value::Object(sweep::point_values(&config.params, p as u64))
            )
        };
        let msg = format!(
            "{point}fault vector {} {:?}: {}",
            k + 1,
            config.rho[k],
            inner.message()
        );
        match inner {
            CliError::Input(_) => CliError::Input(msg),
            CliError::Failure(_) => CliError::Failure(msg),
        }
    })
}

/// `cargo xtask sweep`.
pub fn main(args: SweepArgs) -> Result<(), CliError> {
    let scenario = super::load_scenario(&args.scenario)?;
    let (config, strategies) = config(&args, &scenario)?;
    // The size first: a sweep of too many runs is refused before its points are built.
    config.total_runs()?;
    let points = Points::new(&scenario, config.params.clone())?;
    sweep::preflight(&config)?;
    let t0 = Instant::now();
    let cases = prepare_all(&scenario, &points, &config)?;
    let prepared = cases.prepared;
    let what = if config.params.is_empty() {
        format!("{} fault vector(s)", prepared.len())
    } else {
        format!(
            "{} points × {} fault vector(s), K for {} distinct design(s),",
            points.count(),
            config.rho.len(),
            cases.designs
        )
    };
    eprintln!(
        "prepared {what} in {:.2} s; {} runs in shard {} of {} in total, {} threads",
        t0.elapsed().as_secs_f64(),
        config.shard_runs(),
        config.shard,
        config.total_runs()?,
        config.threads
    );
    if args.dry_run {
        outln!(
            "dry run: {} runs in shard {}, {} in total; nothing written",
            config.shard_runs(),
            config.shard,
            config.total_runs()?
        );
        return Ok(());
    }
    let run = sweep::simulate(&prepared, &strategies).batched(!args.no_batch);
    let t1 = Instant::now();
    let bar = Bar::new();
    let out = sweep::run_sweep(&config, run, &bar)?;
    outln!(
        "{} runs ({} resumed, {} run now in {:.2} s), {} diverged; wrote {}",
        out.shard_runs,
        out.resumed,
        out.ran,
        t1.elapsed().as_secs_f64(),
        out.diverged,
        out.summary.display()
    );
    Ok(())
}
