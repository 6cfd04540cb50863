//! Closed-loop simulation of DOBC-based tracking control for urban rail trains:
//! scenarios, the simulator, streaming metrics, reports, plots and Monte Carlo sweeps.
//!
//! ```no_run
//! use sim_runner::{Scenario, outputs, prepare, report};
//! let scenario = Scenario::load("scenarios/paper.json".as_ref()).unwrap();
//! let prepared = prepare(&scenario).unwrap();
//! let (rep, traces) = report::run_report(&prepared, true).unwrap();
//! println!("{}", report::paper_comparison(&rep));
//! outputs::write_outputs("target/paper".as_ref(), &rep, traces.as_ref(), true).unwrap();
//! ```

// The folders are the layers, bottom first (ARCHITECTURE.md, "sim-runner's layers"); a module
// uses its own layer and those below it only, which `tests/module_graph.rs` checks. The
// modules keep their flat public paths (`sim_runner::scenario`, `sim_runner::sensors`, …)
// through the re-exports below, so the folders are not part of the API.
mod base;
mod blocks;
mod config;
mod kernel;
pub mod metrics;
mod output;
pub mod runner;
pub mod sweep;

pub use base::{error, isa, per_unit};
pub use blocks::{actuators, disturbance, drive_model, encoder_model, rng, sensors};
pub use config::scenario;
pub use metrics::trace;
pub use output::{html, outputs, plot, report, report_page};

pub use metrics::Metrics;
pub use outputs::write_outputs;
pub use report::{Report, paper_comparison, run_report};
pub use runner::{
    BatchKernel, Prepared, RunOutcome, RunSpec, SampledController, SimError, StrategyKind,
    SynthesisReport, Unbatched, prepare, prepare_with_gain,
};
pub use scenario::{Scenario, ScenarioError};
pub use trace::{TraceRecorder, Traces};
