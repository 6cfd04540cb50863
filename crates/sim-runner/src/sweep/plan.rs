//! What a sweep is: its configuration, and the run keys it enumerates.
//!
//! The runs of a sweep are numbered in a fixed order, seed slowest, then the point of the swept
//! parameters, then fault vector, then strategy:
//! `index = ((seed · n_points + point_index) · n_rho + rho_index) · n_strategies + strategy_index`,
//! with seeds `0..seeds` (without swept parameters n_points = 1 and point_index = 0). A run's result depends only on its key, so any schedule gives the same runs.

use super::args::Shard;
use super::error::SweepError;
use super::params::{Axis, MAX_RUNS};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Upper limit on `--threads` (a typo like 20000 should be an error, not 20000 OS threads).
pub const MAX_THREADS: usize = 1024;

/// The scenario a sweep belongs to: its name and a hash of its canonical JSON.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioId {
    /// The scenario's `name`.
    pub name: String,
    /// [`fnv1a64_hex`] of the scenario's canonical JSON (or of its file's bytes).
    pub hash: String,
}

/// 64-bit FNV-1a of `bytes`, as 16 lowercase hex digits: the scenario fingerprint in a manifest.
///
/// ```
/// assert_eq!(sim_runner::sweep::fnv1a64_hex(b""), "cbf29ce484222325");
/// ```
pub fn fnv1a64_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Everything a sweep needs besides the run function.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepConfig {
    /// The scenario swept.
    pub scenario: ScenarioId,
    /// Number of seeds; the seeds are `0..seeds`.
    pub seeds: u64,
    /// The fault vectors ρ (each of the scenario's length n).
    pub rho: Vec<Vec<f64>>,
    /// Swept scenario parameters (`--set`, `--grid`); empty: one point, the scenario itself.
    pub params: Vec<Axis>,
    /// The strategy names, in run-index order (e.g. `["tdobc", "idobc_oracle", "idobc_causal"]`).
    pub strategies: Vec<String>,
    /// Which slice of the runs this process does.
    pub shard: Shard,
    /// Worker threads of the local rayon pool (results do not depend on it).
    pub threads: usize,
    /// The output directory (`manifest.json`, `runs.jsonl`, `summary.json`).
    pub out: PathBuf,
}

/// The identity of one run: what its result depends on, and nothing else.
#[derive(Clone, Debug, PartialEq)]
pub struct RunKey {
    /// Position in the sweep's fixed order (see the module docs).
    pub index: u64,
    /// The run's seed (its disturbance draw).
    pub seed: u64,
    /// Index of its point of the swept parameters (0 without any).
    pub point_index: u64,
    /// Index of its prepared case, `point_index · n_rho + rho_index` (the list given to
    /// [`crate::sweep::simulate`]; equal to `rho_index` without swept parameters).
    pub case_index: usize,
    /// Index into [`SweepConfig::rho`].
    pub rho_index: usize,
    /// The fault vector, `SweepConfig::rho[rho_index]`.
    pub rho: Vec<f64>,
    /// Index into [`SweepConfig::strategies`].
    pub strategy_index: usize,
    /// The strategy's name.
    pub strategy: String,
}

impl SweepConfig {
    /// Checks the configuration: at least one seed, fault vector and strategy; all vectors of one
    /// length with entries in (0, 1]; distinct strategy names; at least one thread.
    pub fn validate(&self) -> Result<(), SweepError> {
        if self.seeds == 0 {
            return Err(SweepError::arg("--seeds", "must be at least 1"));
        }
        if self.rho.is_empty() {
            return Err(SweepError::arg("--rho", "no fault vector"));
        }
        let n = self.rho[0].len();
        for (k, r) in self.rho.iter().enumerate() {
            if r.len() != n || n == 0 {
                return Err(SweepError::arg(
                    "--rho",
                    format!("vector {} has {} entries, expected {n}", k + 1, r.len()),
                ));
            }
            if let Some(v) = r
                .iter()
                .find(|v| !(v.is_finite() && **v > 0.0 && **v <= 1.0))
            {
                return Err(SweepError::arg(
                    "--rho",
                    format!("vector {} has entry {v}, outside (0, 1]", k + 1),
                ));
            }
        }
        for (k, a) in self.params.iter().enumerate() {
            if a.values.is_empty() {
                return Err(SweepError::arg(&a.path, "empty list of values"));
            }
            if self.params[..k].iter().any(|b| b.path == a.path) {
                return Err(SweepError::arg(&a.path, "two options on the same path"));
            }
        }
        if self.strategies.is_empty() {
            return Err(SweepError::arg("strategies", "no strategy"));
        }
        for (i, s) in self.strategies.iter().enumerate() {
            if self.strategies[..i].contains(s) {
                return Err(SweepError::arg(
                    "strategies",
                    format!("{s:?} appears twice"),
                ));
            }
        }
        if self.shard.count == 0 || self.shard.index >= self.shard.count {
            return Err(SweepError::arg(
                "--shard",
                format!("{} is not I/N with 0 <= I < N", self.shard),
            ));
        }
        if self.threads == 0 || self.threads > MAX_THREADS {
            return Err(SweepError::arg(
                "--threads",
                format!("{} is not in 1..={MAX_THREADS}", self.threads),
            ));
        }
        self.total_runs()?;
        Ok(())
    }

    /// Number of points of the swept parameters (1 without any).
    pub fn points(&self) -> u64 {
        self.params
            .iter()
            .fold(1u64, |acc, a| acc.saturating_mul(a.values.len() as u64))
    }

    /// Number of runs of the whole sweep (all shards), at most [`MAX_RUNS`].
    pub fn total_runs(&self) -> Result<u64, SweepError> {
        let total = u128::from(self.seeds)
            * u128::from(self.points())
            * self.rho.len() as u128
            * self.strategies.len() as u128;
        if total > u128::from(MAX_RUNS) {
            let field = if self.params.is_empty() {
                "--seeds"
            } else {
                "--seeds/--set/--grid"
            };
            return Err(SweepError::arg(
                field,
                format!(
                    "{} seeds × {} points × {} fault vectors × {} strategies = {total} runs, more than {MAX_RUNS}",
                    self.seeds,
                    self.points(),
                    self.rho.len(),
                    self.strategies.len()
                ),
            ));
        }
        Ok(total as u64)
    }

    /// The coordinates of run `index`: (seed, point_index, rho_index, strategy_index).
    pub fn coordinates(&self, index: u64) -> (u64, u64, usize, usize) {
        let ns = self.strategies.len() as u64;
        let nr = self.rho.len() as u64;
        let np = self.points();
        (
            index / ns / nr / np,
            (index / ns / nr) % np,
            ((index / ns) % nr) as usize,
            (index % ns) as usize,
        )
    }

    /// The case of a point and fault vector: [`RunKey::case_index`].
    pub fn case_index(&self, point_index: u64, rho_index: usize) -> usize {
        point_index as usize * self.rho.len() + rho_index
    }

    /// The key of run `index` of the whole sweep.
    pub fn key(&self, index: u64) -> RunKey {
        let (seed, point_index, rho_index, strategy_index) = self.coordinates(index);
        RunKey {
            index,
            seed,
            point_index,
            case_index: self.case_index(point_index, rho_index),
            rho_index,
            rho: self.rho[rho_index].clone(),
            strategy_index,
            strategy: self.strategies[strategy_index].clone(),
        }
    }

    /// The run indices of this shard, ascending.
    pub fn shard_indices(&self) -> impl Iterator<Item = u64> + '_ {
        let total = self.total_runs().unwrap_or(0);
        (self.shard.index..total).step_by(self.shard.count.max(1) as usize)
    }

    /// How many runs this shard has.
    pub fn shard_runs(&self) -> u64 {
        let total = self.total_runs().unwrap_or(0);
        if total <= self.shard.index {
            0
        } else {
            (total - self.shard.index).div_ceil(self.shard.count)
        }
    }
}
