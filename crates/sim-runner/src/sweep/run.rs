//! Running a sweep: check the directory, write the manifest, do the missing runs on a local
//! rayon pool, append each to `runs.jsonl` as it finishes, then write `summary.json`.

use super::error::SweepError;
use super::files::{self, DirState, Manifest};
use super::plan::{RunKey, SweepConfig};
use super::record::{RunRecord, RunRecordBody};
use super::summary::summarize;
use super::table::read_table;
use rayon::prelude::*;
use std::fs;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Mutex;

/// Progress callbacks of a sweep (the CLI draws a progress bar with them). Called from worker threads.
pub trait SweepProgress: Sync {
    /// Before the first run: `total` runs in this shard, of which `done` were already finished.
    fn start(&self, total: u64, done: u64) {
        let _ = (total, done);
    }
    /// After each finished run.
    fn advance(&self) {}
    /// After the last run, before the summary is written.
    fn finish(&self) {}
}

/// No progress reporting.
pub struct NoProgress;
impl SweepProgress for NoProgress {}

/// What a finished sweep did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SweepOutcome {
    /// Runs of this shard.
    pub shard_runs: u64,
    /// Runs found already done in `runs.jsonl` (resume).
    pub resumed: u64,
    /// Runs done by this call.
    pub ran: u64,
    /// Runs that diverged (of all the shard's runs).
    pub diverged: u64,
    /// The summary written.
    pub summary: PathBuf,
}

/// Checks, before any work and without writing, that a sweep can start or resume in
/// `config.out`: the configuration is valid and the directory is free or holds the same sweep.
pub fn preflight(config: &SweepConfig) -> Result<(), SweepError> {
    config.validate()?;
    files::inspect_dir(config).map(|_| ())
}

/// Runs (or resumes) the sweep `config` with `run` computing one run's result from its key.
///
/// `run` must depend on the key only (that makes the result independent of threads, order,
/// resume and sharding). Runs go to a local rayon pool of `config.threads` threads; each finished
/// run is appended to `runs.jsonl` as one line and flushed, so a kill loses at most the runs in
/// flight (a torn last line is cut off and redone on resume). The summary is computed from the
/// records as they read back from `runs.jsonl` (held as columns, [`super::RunTable`]), by index.
pub fn run_sweep<F>(
    config: &SweepConfig,
    run: F,
    progress: &dyn SweepProgress,
) -> Result<SweepOutcome, SweepError>
where
    F: Fn(&RunKey) -> RunRecordBody + Sync,
{
    config.validate()?;
    let manifest = Manifest::of(config)?;
    let dir = &config.out;
    if let DirState::Fresh = files::inspect_dir(config)? {
        fs::create_dir_all(dir).map_err(SweepError::io(dir))?;
        files::write_atomic(&dir.join(files::MANIFEST), &manifest.to_bytes())?;
    }
    // The records already there, as columns; each new run joins them as it is written.
    let table = read_table(dir, &manifest, true)?;
    let resumed = table.len() as u64;
    let todo: Vec<u64> = config
        .shard_indices()
        .filter(|&i| !table.contains(i))
        .collect();
    let shard_runs = config.shard_runs();
    progress.start(shard_runs, resumed);
    let table = Mutex::new(table);

    let journal = Mutex::new(files::open_journal(dir)?);
    let journal_path = dir.join(files::RUNS);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .thread_name(|i| format!("sweep-{i}"))
        .build()
        .map_err(|e| SweepError::ThreadPool(e.to_string()))?;
    pool.install(|| {
        todo.par_iter().with_max_len(1).try_for_each(|&index| {
            let key = config.key(index);
            let point = (!config.params.is_empty())
                .then(|| super::params::point_values(&config.params, key.point_index));
            let line = RunRecord::new(&key, point, run(&key)).to_line();
            // The summary is made from what the journal holds: the record as parsed back from
            // its line, exactly what a later read of runs.jsonl gives.
            let back: RunRecord = serde_json::from_str(&line).map_err(|e| SweepError::Corrupt {
                path: journal_path.clone(),
                line: 0,
                message: format!("run {index} does not read back: {e}"),
            })?;
            // One write of the whole line: a kill leaves at most a torn last line.
            let mut f = journal.lock().unwrap_or_else(|p| p.into_inner());
            f.write_all(line.as_bytes())
                .and_then(|_| f.flush())
                .map_err(SweepError::io(&journal_path))?;
            drop(f);
            let inserted = table
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .insert(&back);
            inserted.map_err(|message| SweepError::Corrupt {
                path: journal_path.clone(),
                line: 0,
                message,
            })?;
            progress.advance();
            Ok::<(), SweepError>(())
        })
    })?;
    let f = journal.into_inner().unwrap_or_else(|p| p.into_inner());
    f.sync_all().map_err(SweepError::io(&journal_path))?;
    drop(f);
    progress.finish();

    let table = table.into_inner().unwrap_or_else(|p| p.into_inner());
    if table.len() as u64 != shard_runs {
        return Err(SweepError::Corrupt {
            path: journal_path,
            line: 0,
            message: format!(
                "holds {} runs after the sweep, expected {shard_runs}",
                table.len()
            ),
        });
    }
    let summary = dir.join(files::SUMMARY);
    files::write_atomic(&summary, &summarize(&manifest, &table))?;
    Ok(SweepOutcome {
        shard_runs,
        resumed,
        ran: todo.len() as u64,
        diverged: table.diverged() as u64,
        summary,
    })
}
