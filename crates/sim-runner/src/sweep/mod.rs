//! Monte Carlo sweeps: many runs of one scenario over (seed × fault vector × strategy),
//! deterministic for any thread count, resumable after a kill, and shardable across machines.
//!
//! The core is generic: [`run_sweep`] takes a [`SweepConfig`] and any `Fn(&RunKey) -> RunRecordBody`
//! (or a [`SweepRuns`], which may compute several runs at once)
//! and handles scheduling, the run journal, resume, sharding and the summary; the wiring to the
//! simulator (one `Prepared` per case, [`Prepared::run_batch`](crate::Prepared::run_batch) per batch
//! of seeds, or `Prepared::run` per key with `--no-batch`) is [`Simulation`].
//!
//! A sweep directory holds:
//! - `manifest.json`: the scenario (name and hash) and the sweep arguments, written first
//!   (atomically). Resuming with other arguments, or merging shards of different sweeps, is an error.
//! - `runs.jsonl`: one compact JSON [`RunRecord`] per finished run, appended and flushed in index
//!   order (a finished run waits until the runs before it are written). A torn last line (a kill mid-write) is cut off and redone on resume.
//! - `summary.json`: see [`summarize`] (written atomically at the end; a function of the set of
//!   runs only, so byte-identical across thread counts, resumes and shard merges).
//!
//! Runs are numbered seed-major, `index = (seed · n_rho + rho_index) · n_strategies + strategy_index`
//! (see [`SweepConfig::key`]); shard `I/N` does the runs with index mod N = I, which spreads every
//! seed, fault vector and strategy evenly over the shards.

mod args;
mod error;
mod figures;
mod files;
mod merge;
mod params;
mod plan;
mod record;
mod report;
mod run;
mod summary;
mod table;
mod wiring;

pub use args::{MAX_GRID_VECTORS, Shard, parse_rho_list, rho_axis, rho_grid};
pub use error::SweepError;
pub use figures::{Abscissae, Band, BoxGroup, Quantiles, band_chart, box_chart};
pub use files::{
    FORMAT, MANIFEST, Manifest, RUNS, SHARDS, SUMMARY, read_manifest, write_atomic,
    write_atomic_with,
};
pub use merge::merge;
pub use params::{
    Axis, MAX_RUNS, Points, expanded_json, grid_values, number_value, parse_grid, parse_set,
    point_values,
};
pub use plan::{MAX_THREADS, RunKey, ScenarioId, SweepConfig, fnv1a64_hex};
pub use record::{RunRecord, RunRecordBody};
pub use report::{DEFAULT_METRIC, MAX_BOXES, ReportFiles, sweep_report};
pub use run::{NoProgress, SweepOutcome, SweepProgress, SweepRuns, preflight, run_sweep};
pub use summary::{SUMMARY_FORMAT, flatten_numeric, nearest_rank, summarize};
pub use table::{RunTable, read_table};
pub use wiring::{
    CaseError, Cases, FaultVectorError, NOT_READ_BY_SYNTHESIS, Simulation, design_key,
    prepare_cases, prepare_fault_vectors, scenario_id, simulate, strategy_names,
};
