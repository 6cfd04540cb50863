//! A Monte Carlo sweep driven from Rust rather than the CLI: how the IDOBC switching gain `c`
//! trades position accuracy, over random disturbance draws.
//!
//! `cargo xtask sweep` sweeps seeds × fault vectors × strategies. Here the outer loop changes a
//! design parameter the CLI does not sweep (`observer.c`), and each value is one ordinary sweep
//! through the same engine (`sim_runner::sweep`): resumable, bit-identical on any thread count,
//! with `runs.jsonl` and `summary.json` under `target/examples/sweep_switching_gain/c=<c>/`.
//!
//! Run with `cargo run --release -p urt-examples --example sweep_switching_gain [SEEDS]`
//! (default 20 seeds per value).

use sim_runner::sweep::{self, NoProgress, Shard, SweepConfig};
use sim_runner::{Scenario, StrategyKind, prepare};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let seeds: u64 = match std::env::args().nth(1) {
        Some(s) => s
            .parse()
            .map_err(|_| format!("SEEDS: expected a whole number, got {s:?}"))?,
        None => 20,
    };
    let base = Scenario::load(&root.join("scenarios/paper.json"))?;
    let strategies = [StrategyKind::IdobcOracle, StrategyKind::IdobcCausal];
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());

    println!("paper case, {seeds} disturbance draws per value of c (the IDOBC switching gain)");
    println!(
        "{:>10}  {:<14} {:>16} {:>16}",
        "c [N/s]", "strategy", "mean MAE x [m]", "p95 MAE x [m]"
    );
    for c in [0.0, 5e3, 2e4, 5e4] {
        let mut scenario = base.clone();
        scenario.observer.c = c;
        let prepared = prepare(&scenario)?;
        let config = SweepConfig {
            scenario: sweep::scenario_id(&scenario),
            seeds,
            rho: vec![scenario.rho()],
            params: Vec::new(),
            strategies: sweep::strategy_names(&strategies),
            shard: Shard::WHOLE,
            threads,
            out: root.join(format!("target/examples/sweep_switching_gain/c={c}")),
        };
        let outcome = sweep::run_sweep(
            &config,
            sweep::simulate(std::slice::from_ref(&prepared), &strategies),
            &NoProgress,
        )?;
        let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(&outcome.summary)?)?;
        for s in &strategies {
            let mae = &summary["by_strategy"][s.as_str()]["metrics"]["position_m.mae"];
            println!(
                "{c:>10.0}  {:<14} {:>16.4e} {:>16.4e}",
                s.as_str(),
                mae["mean"].as_f64().unwrap_or(f64::NAN),
                mae["p95"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    Ok(())
}
