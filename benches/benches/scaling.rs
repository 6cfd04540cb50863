//! How one closed-loop run scales with the number of units n (docs/performance.md).
//!
//! The paper case with its masses and ρ = (1, 0.8, 0.6) repeated to n = 3, 6, 8, 12, 24, 48 units,
//! 150 s at dt = 1 ms with RK4, no traces. The gain is a given decentralized PD law
//! (`synthesis.K`: u_i = −m_i·(ω² x̃_i + 2ω ṽ_i), ω = 1 s⁻¹, stable for any n since the couplers
//! only add stiffness), so that the bench measures the simulation, not the LMI, whose own scaling
//! is the `synthesis` bench. The scenario is built by `urt_benches::scaled`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use sim_runner::{RunSpec, StrategyKind, prepare};
use std::hint::black_box;
use std::time::Duration;
use urt_benches::scaled;

fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop_vs_n_150s_rk4_1ms");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    for n in [3, 6, 8, 12, 24, 48] {
        let prepared = prepare(&scaled(n)).expect("scaled scenario prepares");
        assert!(prepared.synthesis().closed_loop_max_real_eig < 0.0);
        for k in StrategyKind::ALL {
            let spec = RunSpec::new(k);
            let out = prepared.run(&spec, None);
            assert!(out.diverged_at_s.is_none(), "n = {n}, {k}: diverged");
            g.bench_with_input(BenchmarkId::new(k.as_str(), n), &spec, |b, spec| {
                b.iter(|| black_box(prepared.run(black_box(spec), None)))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, scaling);
criterion_main!(benches);
