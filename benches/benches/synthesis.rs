//! Theorem 2 synthesis (lmi-synth) for n = 3, 6, 12, 24: paper masses and ρ = (1, 0.8, 0.6)
//! repeated, v* = the paper's cruise speed. See docs/synthesis.md for the figures.
//!
//! - `synthesis/feasibility`: the paper's form (λ = 1e-5), which `synthesize` solves as the
//!   eliminated LMI (H3 removed by the projection lemma), n = 3 … 24.
//! - `synthesis/min_gain`: the default objective (reduced 4n form) as `synthesize` solves it by
//!   default: Clarabel below n = 8, the normal-equations method from n = 8 on
//!   (docs/synthesis.md#normal-equations), n = 3 … 24 (flat sampling, 10 samples).
//! - `synthesis/min_gain_clarabel`: the same LMI with Clarabel forced, n = 3 … 12, for the
//!   side-by-side (n = 24 takes about 2 minutes per solve with Clarabel and is measured once
//!   in docs/performance.md instead).
//! - `synthesis/two_stage`: `Objective::TwoStage` (α = 1, h1_min = 1e-3): the eliminated LMI
//!   for H1, then the Finsler gain by bisection, n = 3 … 24.
//!
//! Every configuration is solved and verified once before it is timed; a status other than
//! Solved or a failed verification aborts the bench.

use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};
use lmi_synth::lmi::SdpMethod;
use lmi_synth::{Objective, SynthesisOptions, synthesize};
use std::hint::black_box;
use urt_benches::synthesis_plant;

fn bench_group(c: &mut Criterion, name: &str, sizes: &[usize], opts: &SynthesisOptions) {
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    if name.starts_with("synthesis/min_gain") {
        // Seconds per solve at the largest n: one solve per sample, criterion's minimum of 10.
        g.sampling_mode(SamplingMode::Flat);
    }
    for &n in sizes {
        let (B, LB, v) = synthesis_plant(n);
        let vs = [v];
        let s = synthesize(B.as_ref(), LB.as_ref(), &vs, opts)
            .unwrap_or_else(|e| panic!("{name} n = {n}: {e}"));
        assert_eq!(s.status, "Solved");
        assert!(s.verification.passed);
        eprintln!(
            "{name} n = {n}: {:?} form, {} iterations, wall {:.3} s, solver {:.3} s, max|K| {:.3e}, ‖K‖₂ {:.3e}, max Re eig {:.4}, λmax(Ω) {:.2e}",
            s.form,
            s.iterations,
            s.wall_time_s,
            s.solve_time_s,
            s.K.max_abs(),
            s.K.to_faer().singular_values().expect("finite K")[0],
            s.closed_loop_max_real_eig,
            s.verification.omega_max_eig
        );
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| synthesize(black_box(B.as_ref()), LB.as_ref(), &vs, opts).unwrap())
        });
    }
    g.finish();
}

fn synthesis(c: &mut Criterion) {
    let feas = SynthesisOptions {
        objective: Objective::Feasibility { lambda: 1e-5 },
        ..Default::default()
    };
    bench_group(c, "synthesis/feasibility", &[3, 6, 12, 24], &feas);
    bench_group(
        c,
        "synthesis/min_gain",
        &[3, 6, 12, 24],
        &SynthesisOptions::default(),
    );
    let mut clarabel = SynthesisOptions::default();
    clarabel.solver.method = SdpMethod::Clarabel;
    bench_group(c, "synthesis/min_gain_clarabel", &[3, 6, 12], &clarabel);
    let two = SynthesisOptions {
        objective: Objective::TwoStage {
            decay_rate: 1.0,
            h1_min: 1e-3,
        },
        ..Default::default()
    };
    bench_group(c, "synthesis/two_stage", &[3, 6, 12, 24], &two);
}

criterion_group!(benches, synthesis);
criterion_main!(benches);
