//! A sweep of 200 seeds × 3 strategies (`StrategyKind::PAPER`) through the real [`run_sweep`]
//! (journal and summary included), side by side: batched runs (the default) on 1 and 2
//! threads, and the scalar path (`--no-batch`) on 1 thread. Three scenarios: the paper case
//! (`scenarios/paper.json`, 150 s at dt = 1 ms, RK4; group `sweep_paper_200x3`) and the sampled
//! controller with sensors and actuators (`scenarios/metro-b6.json`, 120 s at dt = 1 ms, a
//! 20 ms controller; group `sweep_metro_b6_200x3`), and the same with the controller's drive
//! model (`scenarios/metro-b6-drive-aware.json`, group `sweep_metro_b6_drive_aware_200x3`).
//! Targets (issue 11): batched at least 2.5× faster than `--no-batch` on one thread (aim 4×),
//! and 2 threads at least 1.8× faster than 1.
//!
//! Each iteration is a whole sweep (600 runs) into a fresh temporary directory, so the group
//! uses flat sampling with the minimum of 10 samples of one sweep each.

use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};
use sim_runner::sweep::{self, NoProgress, Shard, SweepConfig, run_sweep};
use sim_runner::{Scenario, StrategyKind, prepare};
use std::path::Path;
use std::time::{Duration, Instant};

fn bench_sweep(c: &mut Criterion) {
    sweep_of(c, "paper.json", "sweep_paper_200x3");
    sweep_of(c, "metro-b6.json", "sweep_metro_b6_200x3");
    sweep_of(
        c,
        "metro-b6-drive-aware.json",
        "sweep_metro_b6_drive_aware_200x3",
    );
}

/// The three sweeps of `scenarios/<file>` in the group `name`.
fn sweep_of(c: &mut Criterion, file: &str, name: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(file);
    let scenario = Scenario::load(&path).expect("the scenario loads");
    let prepared = vec![prepare(&scenario).expect("the scenario prepares")];
    let strategies = StrategyKind::PAPER.to_vec();
    let mut group = c.benchmark_group(name);
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(1));
    group.measurement_time(Duration::from_secs(1));
    let mut counter = 0u64;
    for (name, batched, threads) in [
        ("batched", true, 1usize),
        ("batched", true, 2),
        ("no_batch", false, 1),
    ] {
        let run = sweep::simulate(&prepared, &strategies).batched(batched);
        group.bench_with_input(
            BenchmarkId::new(format!("{name}/threads"), threads),
            &threads,
            |b, &threads| {
                b.iter_custom(|iters| {
                    let mut total = Duration::ZERO;
                    for _ in 0..iters {
                        counter += 1;
                        let out = std::env::temp_dir().join(format!(
                            "urt-bench-sweep-{}-{name}-{counter}",
                            std::process::id()
                        ));
                        let _ = std::fs::remove_dir_all(&out);
                        let config = SweepConfig {
                            scenario: sweep::scenario_id(&scenario),
                            seeds: 200,
                            rho: vec![scenario.rho()],
                            params: Vec::new(),
                            strategies: sweep::strategy_names(&strategies),
                            shard: Shard::WHOLE,
                            threads,
                            out: out.clone(),
                        };
                        let t0 = Instant::now();
                        let outcome = run_sweep(&config, &run, &NoProgress).expect("sweep");
                        total += t0.elapsed();
                        assert_eq!(outcome.ran, 600);
                        let _ = std::fs::remove_dir_all(&out);
                    }
                    total
                })
            },
        );
    }
    group.finish();
}

criterion_group!(benches, bench_sweep);
criterion_main!(benches);
