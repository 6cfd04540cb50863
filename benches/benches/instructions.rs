//! Instruction counts (callgrind, through gungraun) of the closed-loop runs the criterion benches
//! time, for a gate that does not depend on the machine's load (docs/performance.md#instruction-counts).
//!
//! Each bench runs in its own valgrind process; the scenario is loaded and prepared (its LMI
//! solved) in a setup function whose instructions are not counted, so a count is one call of
//! the run itself:
//! - `paper::continuous`: the paper case (`scenarios/paper.json`, 150 s at dt = 1 ms, RK4), per
//!   strategy;
//! - `paper::sampled_metro_b6`: the sampled controller with sensors and actuators
//!   (`scenarios/metro-b6.json`, 120 s, a 20 ms controller), per strategy;
//! - `batch::paper_4_lanes`: four seeds of the paper case, idobc_causal, through
//!   `Prepared::run_batch` (one group of 4 lanes on AVX2, four scalar runs otherwise);
//! - `units::n12`: the paper case scaled to n = 12 units (`urt_benches::scaled`), 150 s, per
//!   observer derivative; `units::n48`: n = 48 over a shortened 30 s profile (150 m), the same,
//!   to keep the suite short under callgrind. Per derivative, not per strategy: in the
//!   continuous loop idobc_robust runs idobc_causal's compiled instance with other parameters
//!   (docs/observer.md#robust), so its counts were idobc_causal's to 0.005 %;
//! - `synthesis::min_gain`: Theorem 2's default objective at n = 12 (the normal-equations
//!   method).
//!
//! `URT_ISA` is passed through to the benches, so `URT_ISA=scalar cargo bench --bench
//! instructions` counts the portable path.

// The macros generate public items without docs.
#![allow(missing_docs)]

use faer::Mat;
use gungraun::{
    Callgrind, LibraryBenchmarkConfig, library_benchmark, library_benchmark_group, main,
};
use lmi_synth::{PlantVertex, Synthesis, SynthesisOptions, synthesize};
use sim_runner::{Prepared, RunOutcome, RunSpec, Scenario, StrategyKind, prepare};
use std::hint::black_box;
use urt_benches::{scaled, scaled_over, scenario, synthesis_plant};

/// A prepared scenario and the run to count.
type Case = (Prepared, RunSpec);

fn case(s: &Scenario, k: StrategyKind) -> Case {
    let p = prepare(s).unwrap_or_else(|e| panic!("{}: {e}", s.name));
    (p, RunSpec::new(k))
}

fn paper(k: StrategyKind) -> Case {
    case(&scenario("paper.json"), k)
}

fn metro_b6(k: StrategyKind) -> Case {
    case(&scenario("metro-b6.json"), k)
}

fn n12(k: StrategyKind) -> Case {
    case(&scaled(12), k)
}

fn n48(k: StrategyKind) -> Case {
    case(&scaled_over(48, 30.0, 150.0), k)
}

/// Returns the case too, so that it is dropped after the count.
fn run(case: Case) -> (Case, RunOutcome) {
    let out = black_box(case.0.run(black_box(&case.1), None));
    (case, out)
}

#[library_benchmark]
#[bench::tdobc(args = (StrategyKind::Tdobc), setup = paper)]
#[bench::idobc_oracle(args = (StrategyKind::IdobcOracle), setup = paper)]
#[bench::idobc_causal(args = (StrategyKind::IdobcCausal), setup = paper)]
#[bench::idobc_robust(args = (StrategyKind::IdobcRobust), setup = paper)]
fn continuous(case: Case) -> (Case, RunOutcome) {
    run(case)
}

#[library_benchmark]
#[bench::tdobc(args = (StrategyKind::Tdobc), setup = metro_b6)]
#[bench::idobc_oracle(args = (StrategyKind::IdobcOracle), setup = metro_b6)]
#[bench::idobc_causal(args = (StrategyKind::IdobcCausal), setup = metro_b6)]
#[bench::idobc_robust(args = (StrategyKind::IdobcRobust), setup = metro_b6)]
fn sampled_metro_b6(case: Case) -> (Case, RunOutcome) {
    run(case)
}

fn four_seeds(k: StrategyKind) -> (Prepared, Vec<RunSpec>) {
    let (p, spec) = paper(k);
    let specs = (1..=4)
        .map(|seed| RunSpec {
            seed: Some(seed),
            ..spec.clone()
        })
        .collect();
    (p, specs)
}

#[library_benchmark]
#[bench::idobc_causal(args = (StrategyKind::IdobcCausal), setup = four_seeds)]
fn paper_4_lanes(case: (Prepared, Vec<RunSpec>)) -> ((Prepared, Vec<RunSpec>), Vec<RunOutcome>) {
    let out = black_box(case.0.run_batch(black_box(&case.1)));
    (case, out)
}

#[library_benchmark]
#[bench::tdobc(args = (StrategyKind::Tdobc), setup = n12)]
#[bench::idobc_oracle(args = (StrategyKind::IdobcOracle), setup = n12)]
#[bench::idobc_causal(args = (StrategyKind::IdobcCausal), setup = n12)]
fn units_12(case: Case) -> (Case, RunOutcome) {
    run(case)
}

#[library_benchmark]
#[bench::tdobc(args = (StrategyKind::Tdobc), setup = n48)]
#[bench::idobc_oracle(args = (StrategyKind::IdobcOracle), setup = n48)]
#[bench::idobc_causal(args = (StrategyKind::IdobcCausal), setup = n48)]
fn units_48_30s(case: Case) -> (Case, RunOutcome) {
    run(case)
}

/// Theorem 2's data for n units, with the default options (MinGain).
type Lmi = ((Mat<f64>, Mat<f64>, PlantVertex), SynthesisOptions);

fn lmi(n: usize) -> Lmi {
    (synthesis_plant(n), SynthesisOptions::default())
}

#[library_benchmark]
#[bench::n12(args = (12), setup = lmi)]
fn min_gain(data: Lmi) -> (Lmi, Synthesis) {
    let ((B, LB, v), opts) = &data;
    let s = synthesize(
        black_box(B.as_ref()),
        LB.as_ref(),
        std::slice::from_ref(v),
        opts,
    )
    .expect("n = 12 synthesizes");
    (data, black_box(s))
}

library_benchmark_group!(name = paper; benchmarks = continuous, sampled_metro_b6);
library_benchmark_group!(name = batch; benchmarks = paper_4_lanes);
library_benchmark_group!(name = units; benchmarks = units_12, units_48_30s);
library_benchmark_group!(name = synthesis; benchmarks = min_gain);

// No cache simulation (gungraun turns it on by default): the gate reads the instruction count
// (Ir) alone, which the simulation does not change, and callgrind runs about 4.7 times faster
// without it (docs/performance.md#instruction-counts).
main!(
    config = LibraryBenchmarkConfig::default()
        .pass_through_env("URT_ISA")
        .tool(Callgrind::with_args(["--cache-sim=no"]));
    library_benchmark_groups = paper, batch, units, synthesis
);
