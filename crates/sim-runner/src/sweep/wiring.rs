//! The thin wiring between the generic sweep core and the simulator: the scenario's identity,
//! one [`Prepared`] per fault vector, and the run function `key → Prepared::run`.

use super::error::SweepError;
use super::params::{Points, expanded_json};
use super::plan::{RunKey, ScenarioId, fnv1a64_hex};
use super::record::RunRecordBody;
use super::run::SweepRuns;
use crate::config::scenario::Scenario;
use crate::runner::{Prepared, RunSpec, SimError, StrategyKind, prepare_with_gain};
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

/// The run function of a sweep over `prepared` (indexed by [`RunKey::case_index`], which is
/// the fault vector's index without swept parameters) and
/// `strategies` (by [`RunKey::strategy_index`]): the run's disturbance draw comes from its seed.
/// Runs are batched where the case allows it ([`Prepared::batch_kernel`]); use
/// [`Simulation::batched`]`(false)` for the scalar path (`--no-batch`). Both give the same bits.
pub fn simulate<'a>(prepared: &'a [Prepared], strategies: &'a [StrategyKind]) -> Simulation<'a> {
    Simulation {
        prepared,
        strategies,
        batched: true,
        told: std::sync::Once::new(),
    }
}

/// The simulator as a sweep's run function ([`simulate`]).
pub struct Simulation<'a> {
    prepared: &'a [Prepared],
    strategies: &'a [StrategyKind],
    batched: bool,
    told: std::sync::Once,
}

impl Simulation<'_> {
    /// With `false`, every run takes the scalar path ([`Prepared::run`]) one at a time, as
    /// `cargo xtask sweep --no-batch`; with `true` (the default) runs are batched where the
    /// case allows it.
    pub fn batched(mut self, on: bool) -> Self {
        self.batched = on;
        self
    }

    fn spec(&self, key: &RunKey) -> RunSpec {
        RunSpec {
            strategy: self.strategies[key.strategy_index],
            seed: Some(key.seed),
            rho: None,
        }
    }

    /// Says once, on stderr, which cases run on the scalar path and why.
    fn tell_unbatched(&self) {
        self.told.call_once(|| {
            let mut reasons: Vec<(String, usize)> = Vec::new();
            for p in self.prepared {
                if let Err(e) = p.batch_kernel() {
                    let e = e.to_string();
                    match reasons.iter_mut().find(|r| r.0 == e) {
                        Some(r) => r.1 += 1,
                        None => reasons.push((e, 1)),
                    }
                }
            }
            for (why, count) in reasons {
                eprintln!(
                    "sweep: {count} of {} case(s) run one at a time on the scalar path: {why}",
                    self.prepared.len()
                );
            }
        });
    }
}

impl SweepRuns for Simulation<'_> {
    fn batch(&self, key: &RunKey) -> usize {
        if !self.batched {
            return 1;
        }
        self.tell_unbatched();
        self.prepared[key.case_index]
            .batch_kernel()
            .map_or(1, |k| k.lanes())
    }

    fn run_many(&self, keys: &[RunKey]) -> Vec<RunRecordBody> {
        let Some(first) = keys.first() else {
            return Vec::new();
        };
        let p = &self.prepared[first.case_index];
        let specs: Vec<RunSpec> = keys.iter().map(|k| self.spec(k)).collect();
        let outcomes = if self.batched && keys.len() > 1 {
            p.run_batch(&specs)
        } else {
            specs.iter().map(|s| p.run(s, None)).collect()
        };
        outcomes
            .iter()
            .map(|o| RunRecordBody::new(&o.metrics, o.diverged_at_s))
            .collect()
    }
}

impl SweepRuns for &Simulation<'_> {
    fn batch(&self, key: &RunKey) -> usize {
        (**self).batch(key)
    }

    fn run_many(&self, keys: &[RunKey]) -> Vec<RunRecordBody> {
        (**self).run_many(keys)
    }
}

/// Fields of the scenario that the synthesis of K does not read (`docs/sweep.md#swept-parameters`):
/// two scenarios equal but for these have the same K. Anything not listed here counts as part of
/// the design, so a field added to the scenario later is re-synthesized for until it is listed.
pub const NOT_READ_BY_SYNTHESIS: [&str; 18] = [
    "name",
    "disturbance",
    "observer.c",
    "observer.delta",
    "observer.predictor_gain",
    "observer.robust_noise_gain",
    "observer.robust_noise_tau_s",
    "observer.robust_predictor_gain",
    "controller",
    "sensors",
    "actuators",
    "sim.dt_s",
    "sim.integrator",
    "sim.rtol",
    "sim.atol",
    "sim.h_max_s",
    "sim.feedforward_accel",
    "sim.recovery_band_m",
];

/// The part of `scenario` that its K depends on, as canonical JSON: the scenario with defaults
/// ([`expanded_json`]) without the fields of [`NOT_READ_BY_SYNTHESIS`] nor `sim.trace_stride`.
/// The drive-aware gain (`controller.drive_model` with `"gain"`) also reads the controller's
/// period, delay and drive model (τ̂, L̂, the robust interval): those then stay in the key
/// (as `"drive_gain"`), so that its K and predictive law serve only that design. Without
/// `"gain"` the key is as before.
pub fn design_key(scenario: &Scenario) -> String {
    let mut v = expanded_json(scenario);
    let drive_gain = scenario.drive_gain().map(|d| {
        let c = scenario
            .controller
            .as_ref()
            .expect("a drive model is in a controller");
        serde_json::json!({
            "period_s": c.period_s,
            "delay_samples": c.delay_samples,
            "time_constant_s": d.time_constant_s,
            "delay_s": d.delay_s,
            "robust_time_constant_s": d.robust_time_constant_s,
        })
    });
    for path in NOT_READ_BY_SYNTHESIS.iter().chain(&["sim.trace_stride"]) {
        let mut cur = &mut v;
        let parts: Vec<&str> = path.split('.').collect();
        for (k, part) in parts.iter().enumerate() {
            let Some(map) = cur.as_object_mut() else {
                break;
            };
            if k + 1 == parts.len() {
                map.remove(*part);
                break;
            }
            match map.get_mut(*part) {
                Some(next) => cur = next,
                None => break,
            }
        }
    }
    if let (Some(g), Some(map)) = (drive_gain, v.as_object_mut()) {
        map.insert("drive_gain".into(), g);
    }
    serde_json::to_string(&v).expect("JSON always serializes")
}

/// Why the `Prepared` of one case (point × fault vector) failed: the case's index
/// (`point_index · n_rho + rho_index`) and the error.
pub type CaseError = (usize, Box<SimError>);

/// What [`prepare_cases`] built.
pub struct Cases {
    /// One `Prepared` per case, point-major then fault vector (index [`RunKey::case_index`]).
    pub prepared: Vec<Prepared>,
    /// How many distinct designs K was synthesized (or verified, for a given K) for.
    pub designs: usize,
}

/// One [`Prepared`] per case (point of `points` × fault vector of `rho`), with K synthesized once
/// per distinct design ([`design_key`]): a point that changes only fields the synthesis does not
/// read shares its K. Without swept parameters this is exactly [`prepare_fault_vectors`]. Work
/// goes to a local pool of `threads`; the result does not depend on it.
pub fn prepare_cases(
    base: &Prepared,
    points: &Points,
    rho: &[Vec<f64>],
    threads: usize,
) -> Result<Result<Cases, CaseError>, SweepError> {
    if points.axes().is_empty() {
        return Ok(prepare_fault_vectors(base, rho, threads)?.map(|prepared| {
            let designs = prepared.len().min(distinct_k_of_fault_vectors(base, rho));
            Cases { prepared, designs }
        }));
    }
    let scenarios: Vec<Scenario> = (0..points.count())
        .map(|p| points.scenario(p))
        .collect::<Result<_, _>>()?;
    let mut cases: Vec<(Scenario, usize)> = Vec::with_capacity(scenarios.len() * rho.len());
    let mut designs: Vec<Scenario> = Vec::new();
    let mut index_of: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    for s in &scenarios {
        for r in rho {
            let mut case = s.clone();
            case.faults.rho = Some(r.clone());
            // As Prepared::with_rho: K follows ρ only when the controller knows the faults.
            let design = if s.faults.controller_knows && s.synthesis.K.is_none() {
                case.clone()
            } else {
                s.clone()
            };
            let next = designs.len();
            let d = *index_of.entry(design_key(&design)).or_insert(next);
            if d == next {
                designs.push(design);
            }
            cases.push((case, d));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| SweepError::ThreadPool(e.to_string()))?;
    let first_case = |d: usize| cases.iter().position(|c| c.1 == d).unwrap_or(0);
    Ok(pool.install(|| {
        let solved: Vec<Prepared> = designs
            .par_iter()
            .enumerate()
            .map(|(d, s)| crate::runner::prepare(s).map_err(|e| (first_case(d), Box::new(e))))
            .collect::<Result<_, _>>()?;
        let prepared = cases
            .par_iter()
            .enumerate()
            .map(|(k, (s, d))| prepare_with_gain(s, &solved[*d]).map_err(|e| (k, Box::new(e))))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Cases {
            prepared,
            designs: designs.len(),
        })
    }))
}

/// How many gains [`prepare_fault_vectors`] synthesizes: one per distinct vector when the
/// controller knows the faults and no K is given, else one.
fn distinct_k_of_fault_vectors(base: &Prepared, rho: &[Vec<f64>]) -> usize {
    let s = base.scenario();
    if s.faults.controller_knows && s.synthesis.K.is_none() {
        let mut seen: Vec<&Vec<f64>> = Vec::new();
        for r in rho {
            if !seen.contains(&r) {
                seen.push(r);
            }
        }
        seen.len()
    } else {
        1
    }
}
