//! One closed-loop run of the paper case (docs/reproduction.md#paper-case): 150 s at dt = 1 ms with RK4, per strategy,
//! no traces (issue 5: at most 30 ms on one core, aim 10 ms). The gain is synthesized once,
//! outside the measurement; a fixed-step dopri5 comparison run is included for reference.

use criterion::{Criterion, criterion_group, criterion_main};
use sim_runner::scenario::Integrator;
use sim_runner::{RunSpec, Scenario, StrategyKind, prepare};
use std::hint::black_box;
use std::time::Duration;
use urt_benches::paper;

fn closed_loop(c: &mut Criterion) {
    let scenario = paper();
    let prepared = prepare(&scenario).expect("paper case prepares");
    let mut g = c.benchmark_group("closed_loop_paper_150s_rk4_1ms");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(6))
        .warm_up_time(Duration::from_secs(1));
    for k in StrategyKind::ALL {
        let spec = RunSpec::new(k);
        g.bench_function(k.as_str(), |b| {
            b.iter(|| black_box(prepared.run(black_box(&spec), None)))
        });
    }
    g.finish();

    let mut dp = scenario.clone();
    dp.sim.integrator = Integrator::Dopri5;
    let prepared = prepare(&dp).expect("paper case prepares");
    let mut g = c.benchmark_group("closed_loop_paper_150s_dopri5");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(6))
        .warm_up_time(Duration::from_secs(1));
    let spec = RunSpec::new(StrategyKind::IdobcCausal);
    g.bench_function("idobc_causal", |b| {
        b.iter(|| black_box(prepared.run(black_box(&spec), None)))
    });
    g.finish();
    deployed(c, &scenario);
}

/// The paper case with a 10 ms sampled controller and noisy sensors (speed σ = 1 cm/s,
/// position σ = 1 cm, `docs/deployment.md`) side by side with the continuous loop of the same
/// case: the sampled loop must be no slower.
fn deployed(c: &mut Criterion, scenario: &Scenario) {
    let continuous = prepare(scenario).expect("paper case prepares");
    let mut v = serde_json::to_value(scenario).expect("scenario serializes");
    v["controller"] = serde_json::json!({"period_s": 0.01});
    v["sensors"] = serde_json::json!({
        "speed": {"kind": "noisy", "noise_std_mps": 0.01},
        "position": {"kind": "noisy", "noise_std_m": 0.01}
    });
    let sampled = prepare(&Scenario::from_json_str(&v.to_string()).expect("valid"))
        .expect("sampled paper case prepares");
    let mut g = c.benchmark_group("closed_loop_paper_deployed");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(6))
        .warm_up_time(Duration::from_secs(1));
    for k in StrategyKind::ALL {
        let spec = RunSpec::new(k);
        for (name, p) in [
            ("continuous", &continuous),
            ("sampled_10ms_noisy", &sampled),
        ] {
            g.bench_function(format!("{name}/{}", k.as_str()), |b| {
                b.iter(|| black_box(p.run(black_box(&spec), None)))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
