//! One line of `runs.jsonl`: a run's inputs and its result.

use super::plan::RunKey;
use serde::{Deserialize, Serialize};

/// What a run function returns: the run's metrics (any JSON; numeric leaves are summarized) and,
/// when the state became non-finite, the time it did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecordBody {
    /// The run's metrics as JSON (e.g. `serde_json::to_value(&outcome.metrics)`).
    pub metrics: serde_json::Value,
    /// `Some(t)`: the run diverged (non-finite state) at time t (seconds); its metrics cover the samples before t.
    pub diverged_at_s: Option<f64>,
}

/// One finished run as stored in `runs.jsonl` (one compact JSON object per line).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// The run's index in the sweep's fixed order.
    pub index: u64,
    /// Its seed.
    pub seed: u64,
    /// Index of its point of the swept parameters (absent when the sweep has none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point_index: Option<u64>,
    /// Its point, `{path: value}` (for reading; the key is `point_index`; absent without swept parameters).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<serde_json::Map<String, serde_json::Value>>,
    /// Index of its fault vector in the sweep's list.
    pub rho_index: usize,
    /// Its fault vector (for reading; the key is `rho_index`).
    pub rho: Vec<f64>,
    /// Its strategy.
    pub strategy: String,
    /// Divergence time, if it diverged.
    pub diverged_at_s: Option<f64>,
    /// Its metrics.
    pub metrics: serde_json::Value,
}

impl RunRecord {
    /// Joins a key, its point (`None` when the sweep has no swept parameters) and the run's result.
    pub fn new(
        key: &RunKey,
        point: Option<serde_json::Map<String, serde_json::Value>>,
        body: RunRecordBody,
    ) -> RunRecord {
        RunRecord {
            index: key.index,
            seed: key.seed,
            point_index: point.as_ref().map(|_| key.point_index),
            point,
            rho_index: key.rho_index,
            rho: key.rho.clone(),
            strategy: key.strategy.clone(),
            diverged_at_s: body.diverged_at_s,
            metrics: body.metrics,
        }
    }

    /// The record as one line of `runs.jsonl`, with its trailing newline.
    pub fn to_line(&self) -> String {
        let mut s = serde_json::to_string(self).expect("a RunRecord always serializes");
        s.push('\n');
        s
    }
}
