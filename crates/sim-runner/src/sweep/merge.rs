//! `merge`: joins the output directories of all shards of one sweep into one directory whose
//! `summary.json` is byte-identical to the unsharded sweep's.

use super::args::Shard;
use super::error::SweepError;
use super::files::{self, Manifest};
use super::record::RunRecord;
use super::summary::summarize;
use std::fs;
use std::path::{Path, PathBuf};

/// Merges shard directories into `out`: checks that they are shards 0..N of the same sweep (same
/// manifest but for the shard), each one complete (every run of its slice, no torn line), then
/// writes `out/manifest.json` (unsharded), `out/runs.jsonl` (sorted by index) and
/// `out/summary.json`. `out` must be free or hold the same (merged) sweep. Nothing is written
/// unless every check passes. Returns the path of the summary.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<PathBuf, SweepError> {
    if dirs.is_empty() {
        return Err(SweepError::Merge("no shard directory given".into()));
    }
    let manifests: Vec<Manifest> = dirs
        .iter()
        .map(|d| files::read_manifest(d))
        .collect::<Result<_, _>>()?;
    let mut whole = manifests[0].clone();
    whole.shard = Shard::WHOLE;
    let count = manifests[0].shard.count;
    let mut seen = vec![None::<&Path>; count as usize];
    for (d, m) in dirs.iter().zip(&manifests) {
        let mut unsharded = m.clone();
        unsharded.shard = Shard::WHOLE;
        if unsharded.to_bytes() != whole.to_bytes() || m.shard.count != count {
            return Err(SweepError::Merge(format!(
                "{} holds a different sweep (scenario {:?}, args {}) than {} (scenario {:?}, args {})",
                d.display(),
                m.scenario.name,
                m.args_line(),
                dirs[0].display(),
                manifests[0].scenario.name,
                manifests[0].args_line()
            )));
        }
        if let Some(other) = seen[m.shard.index as usize].replace(d) {
            return Err(SweepError::Merge(format!(
                "{} and {} are both shard {}",
                other.display(),
                d.display(),
                m.shard
            )));
        }
    }
    if let Some(missing) = seen.iter().position(Option::is_none) {
        return Err(SweepError::Merge(format!(
            "shard {missing}/{count} is missing"
        )));
    }
    let mut records: Vec<RunRecord> = Vec::new();
    for (d, m) in dirs.iter().zip(&manifests) {
        let runs = files::read_runs(d, m, false).map_err(|e| SweepError::Merge(format!("{e}")))?;
        let expected = files::config_of(m, d).shard_runs();
        if runs.len() as u64 != expected {
            return Err(SweepError::Merge(format!(
                "{} (shard {}) is incomplete: {} of {expected} runs; resume it first",
                d.display(),
                m.shard,
                runs.len()
            )));
        }
        records.extend(runs.into_values());
    }
    records.sort_by_key(|r| r.index);

    let merged_config = files::config_of(&whole, out);
    match files::inspect_dir(&merged_config)? {
        files::DirState::Fresh | files::DirState::Resume => {}
    }
    fs::create_dir_all(out).map_err(SweepError::io(out))?;
    files::write_atomic(&out.join(files::MANIFEST), &whole.to_bytes())?;
    let journal: String = records.iter().map(RunRecord::to_line).collect();
    files::write_atomic(&out.join(files::RUNS), journal.as_bytes())?;
    let summary = out.join(files::SUMMARY);
    files::write_atomic(&summary, &summarize(&whole, &records))?;
    Ok(summary)
}
