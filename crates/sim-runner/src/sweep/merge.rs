//! `merge`: joins the output directories of all shards of one sweep into one directory whose
//! `summary.json` is byte-identical to the unsharded sweep's.

use super::args::Shard;
use super::error::SweepError;
use super::files::{self, Manifest};
use super::summary::summarize;
use super::table::{RunTable, Span, scan_runs};
use std::fs;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Merges shard directories into `out`: checks that they are shards 0..N of the same sweep (same
/// manifest but for the shard), each one complete (every run of its slice, no torn line), then
/// writes `out/manifest.json` (unsharded), `out/runs.jsonl` (sorted by index) and
/// `out/summary.json`. The merged `runs.jsonl` is the shards' lines, byte for byte, in index
/// order; memory is the columns of the metrics plus 16 bytes per run. `out` must be free or hold the same (merged) sweep. Nothing is written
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
    // One pass over each shard's journal: its records go into the merged table's columns, and
    // where each line lies is noted, to copy the lines in index order afterwards without
    // holding them.
    let mut table = RunTable::new(&whole);
    let mut spans: Vec<(u32, Span)> =
        vec![(u32::MAX, Span { offset: 0, len: 0 }); table.positions()];
    for (s, (d, m)) in dirs.iter().zip(&manifests).enumerate() {
        let mut count = 0u64;
        scan_runs(d, m, false, |rec, span| {
            table.insert(&rec)?;
            spans[rec.index as usize] = (s as u32, span);
            count += 1;
            Ok(())
        })
        .map_err(|e| SweepError::Merge(format!("{e}")))?;
        let expected = files::config_of(m, d).shard_runs();
        if count != expected {
            return Err(SweepError::Merge(format!(
                "{} (shard {}) is incomplete: {count} of {expected} runs; resume it first",
                d.display(),
                m.shard,
            )));
        }
    }

    let merged_config = files::config_of(&whole, out);
    match files::inspect_dir(&merged_config)? {
        files::DirState::Fresh | files::DirState::Resume => {}
    }
    fs::create_dir_all(out).map_err(SweepError::io(out))?;
    files::write_atomic(&out.join(files::MANIFEST), &whole.to_bytes())?;
    let journals: Vec<(PathBuf, fs::File)> = dirs
        .iter()
        .map(|d| {
            let p = d.join(files::RUNS);
            fs::File::open(&p)
                .map(|f| (p.clone(), f))
                .map_err(SweepError::io(&p))
        })
        .collect::<Result<_, _>>()?;
    files::write_atomic_with(&out.join(files::RUNS), |w| {
        let mut line = Vec::new();
        for &(s, span) in &spans {
            let (path, file) = &journals[s as usize];
            line.resize(span.len as usize, 0);
            let mut f = file;
            f.seek(SeekFrom::Start(span.offset))
                .and_then(|_| f.read_exact(&mut line))
                .map_err(SweepError::io(path))?;
            w.write_all(&line)
                .map_err(SweepError::io(out.join(files::RUNS)))?;
        }
        Ok(())
    })?;
    let summary = out.join(files::SUMMARY);
    files::write_atomic(&summary, &summarize(&whole, &table))?;
    Ok(summary)
}
