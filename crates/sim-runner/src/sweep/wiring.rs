//! The thin wiring between the generic sweep core and the simulator: the scenario's identity,
//! one [`Prepared`] per fault vector, and the run function `key → Prepared::run`.

use super::error::SweepError;
use super::plan::{RunKey, ScenarioId, fnv1a64_hex};
use super::record::RunRecordBody;
use crate::runner::{Prepared, RunSpec, SimError, StrategyKind};
use crate::scenario::Scenario;
use rayon::prelude::*;

impl RunRecordBody {
    /// A body from any serializable metrics (e.g. [`crate::Metrics`]).
    pub fn new(metrics: &impl serde::Serialize, diverged_at_s: Option<f64>) -> RunRecordBody {
        RunRecordBody {
            metrics: serde_json::to_value(metrics).unwrap_or(serde_json::Value::Null),
            diverged_at_s,
        }
    }
}

/// The scenario's name and the FNV-1a hash of its canonical JSON (after defaults), so that a
/// reformatted but equal file is the same sweep and any changed value is another.
pub fn scenario_id(scenario: &Scenario) -> ScenarioId {
    let canonical = serde_json::to_string(scenario).expect("a Scenario always serializes");
    ScenarioId {
        name: scenario.name.clone(),
        hash: fnv1a64_hex(canonical.as_bytes()),
    }
}

/// The strategy names of a sweep, in run-index order.
pub fn strategy_names(strategies: &[StrategyKind]) -> Vec<String> {
    strategies.iter().map(|k| k.as_str().to_string()).collect()
}

/// Why the `Prepared` of one fault vector failed: the vector's index and the error.
pub type FaultVectorError = (usize, Box<SimError>);

/// One [`Prepared`] per fault vector, in the vectors' order: `base` itself where the vector is
/// the scenario's own, else [`Prepared::with_rho`] (which re-synthesizes K once when the
/// controller knows the faults). Computed in parallel on a local pool of `threads` threads;
/// the result does not depend on `threads`. On failure: the vector's index and the error.
pub fn prepare_fault_vectors(
    base: &Prepared,
    rho: &[Vec<f64>],
    threads: usize,
) -> Result<Result<Vec<Prepared>, FaultVectorError>, SweepError> {
    let own = base.scenario().rho();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| SweepError::ThreadPool(e.to_string()))?;
    Ok(pool.install(|| {
        rho.par_iter()
            .enumerate()
            .map(|(k, r)| {
                if *r == own {
                    Ok(base.clone())
                } else {
                    base.with_rho(r).map_err(|e| (k, Box::new(e)))
                }
            })
            .collect()
    }))
}

/// The run function of a sweep over `prepared` (indexed by [`RunKey::rho_index`]) and
/// `strategies` (by [`RunKey::strategy_index`]): the run's disturbance draw comes from its seed.
pub fn simulate<'a>(
    prepared: &'a [Prepared],
    strategies: &'a [StrategyKind],
) -> impl Fn(&RunKey) -> RunRecordBody + Sync + 'a {
    move |key: &RunKey| {
        let spec = RunSpec {
            strategy: strategies[key.strategy_index],
            seed: Some(key.seed),
            rho: None,
        };
        let outcome = prepared[key.rho_index].run(&spec, None);
        RunRecordBody::new(&outcome.metrics, outcome.diverged_at_s)
    }
}
