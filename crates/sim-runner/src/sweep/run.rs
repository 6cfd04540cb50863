//! Running a sweep: check the directory, write the manifest, do the missing runs on a local
//! rayon pool, append each to `runs.jsonl` as it finishes, then write `summary.json`.
//!
//! The missing runs are grouped by (case, strategy), each group in index order (seed
//! ascending), and cut into batches of the width the run function asks for
//! ([`SweepRuns::batch`]; 1 for a plain closure): one rayon task per batch. A run's result
//! depends on its key only, whatever batch it shares, so the records are the same for any
//! width, thread count, resume or shard.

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
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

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

/// How a sweep computes its runs: one at a time (any `Fn(&RunKey) -> RunRecordBody`), or
/// several runs of one case and strategy at once (the simulator's batched runs,
/// [`super::Simulation`]).
pub trait SweepRuns: Sync {
    /// How many runs of `key`'s case and strategy one [`SweepRuns::run_many`] call takes
    /// (1: one at a time). Asked once per (case, strategy) group, before any run.
    fn batch(&self, key: &RunKey) -> usize {
        let _ = key;
        1
    }
    /// The results of `keys`, in order: at most [`SweepRuns::batch`] keys of one case and
    /// strategy, seeds ascending. Each result must depend on its key only.
    fn run_many(&self, keys: &[RunKey]) -> Vec<RunRecordBody>;
}

impl<F: Fn(&RunKey) -> RunRecordBody + Sync> SweepRuns for F {
    fn run_many(&self, keys: &[RunKey]) -> Vec<RunRecordBody> {
        keys.iter().map(self).collect()
    }
}

/// The missing runs cut into batches: grouped by (case, strategy) in index order, each group
/// chunked by its width; batches ordered by their first index.
fn batches<R: SweepRuns>(config: &SweepConfig, todo: &[u64], run: &R) -> Vec<Vec<u64>> {
    let mut groups: std::collections::BTreeMap<(usize, usize), Vec<u64>> = Default::default();
    for &index in todo {
        let (_, point, rho_index, strategy) = config.coordinates(index);
        let case = config.case_index(point, rho_index);
        groups.entry((case, strategy)).or_default().push(index);
    }
    let mut out: Vec<Vec<u64>> = Vec::new();
    for indices in groups.values() {
        let width = run.batch(&config.key(indices[0])).max(1);
        out.extend(indices.chunks(width).map(<[u64]>::to_vec));
    }
    out.sort_unstable_by_key(|b| b[0]);
    out
}

/// `runs.jsonl` and the records read back, written in index order: a finished run waits in
/// `pending` until every run before it in the shard's list (`todo[..next]`) is written, so the
/// journal's bytes do not depend on the thread count or on how runs are batched.
struct Journal {
    file: fs::File,
    table: super::table::RunTable,
    pending: std::collections::BTreeMap<u64, (String, RunRecord)>,
    /// Position in `todo` of the next run to write.
    next: usize,
}

impl Journal {
    /// Takes a batch's finished runs and writes every run that is now next in order.
    fn finished(
        &mut self,
        done: Vec<(u64, String, RunRecord)>,
        todo: &[u64],
        path: &std::path::Path,
        progress: &dyn SweepProgress,
    ) -> Result<(), SweepError> {
        for (index, line, back) in done {
            self.pending.insert(index, (line, back));
        }
        let mut bytes = String::new();
        let mut ready = Vec::new();
        while let Some((line, back)) = todo.get(self.next).and_then(|i| self.pending.remove(i)) {
            bytes.push_str(&line);
            ready.push(back);
            self.next += 1;
        }
        if ready.is_empty() {
            return Ok(());
        }
        // One write of whole lines: a kill leaves at most a torn last line.
        self.file
            .write_all(bytes.as_bytes())
            .and_then(|_| self.file.flush())
            .map_err(SweepError::io(path))?;
        for back in &ready {
            self.table
                .insert(back)
                .map_err(|message| SweepError::Corrupt {
                    path: path.to_path_buf(),
                    line: 0,
                    message,
                })?;
            progress.advance();
        }
        Ok(())
    }
}

/// Computes one batch and turns each run into its journal line and the record read back.
fn run_batch<R: SweepRuns>(
    config: &SweepConfig,
    run: &R,
    batch: &[u64],
    journal_path: &std::path::Path,
) -> Result<Vec<(u64, String, RunRecord)>, SweepError> {
    let keys: Vec<RunKey> = batch.iter().map(|&i| config.key(i)).collect();
    let bodies = run.run_many(&keys);
    debug_assert_eq!(bodies.len(), keys.len());
    let mut done = Vec::with_capacity(keys.len());
    for (key, body) in keys.iter().zip(bodies) {
        let index = key.index;
        let point = (!config.params.is_empty())
            .then(|| super::params::point_values(&config.params, key.point_index));
        let line = RunRecord::new(key, point, body).to_line();
        // The summary is made from what the journal holds: the record as parsed back from its
        // line, exactly what a later read of runs.jsonl gives.
        let back: RunRecord = serde_json::from_str(&line).map_err(|e| SweepError::Corrupt {
            path: journal_path.to_path_buf(),
            line: 0,
            message: format!("run {index} does not read back: {e}"),
        })?;
        done.push((index, line, back));
    }
    Ok(done)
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

/// Runs (or resumes) the sweep `config` with `run` computing the runs' results from their keys
/// (a closure for one run at a time, or a [`SweepRuns`] such as [`super::simulate`]'s, which
/// batches).
///
/// `run` must depend on the key only (that makes the result independent of threads, order,
/// resume and sharding). Runs go to a local rayon pool of `config.threads` threads, in batches
/// (see the module docs); each finished run is appended to `runs.jsonl` as one line and flushed
/// as soon as every run before it in index order is written, so the journal's bytes do not
/// depend on threads or batching, and a kill loses at most the runs in flight and the finished
/// runs waiting for them (a torn last line is cut off; they are all redone on resume). The summary is computed from the
/// records as they read back from `runs.jsonl` (held as columns, [`super::RunTable`]), by index.
pub fn run_sweep<R: SweepRuns>(
    config: &SweepConfig,
    run: R,
    progress: &dyn SweepProgress,
) -> Result<SweepOutcome, SweepError> {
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
    let journal_path = dir.join(files::RUNS);
    let journal = Mutex::new(Journal {
        file: files::open_journal(dir)?,
        table,
        pending: std::collections::BTreeMap::new(),
        next: 0,
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .thread_name(|i| format!("sweep-{i}"))
        .build()
        .map_err(|e| SweepError::ThreadPool(e.to_string()))?;
    let batches = batches(config, &todo, &run);
    // Workers take the batches in order from a shared counter (not rayon's range splitting),
    // so the runs in flight are always the oldest ones and few finished runs wait in the
    // journal's queue.
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    pool.install(|| {
        (0..config.threads)
            .into_par_iter()
            .with_max_len(1)
            .try_for_each(|_| {
                loop {
                    let b = next.fetch_add(1, Ordering::Relaxed);
                    if b >= batches.len() || failed.load(Ordering::Relaxed) {
                        return Ok(());
                    }
                    let done = run_batch(config, &run, &batches[b], &journal_path);
                    let written = done.and_then(|done| {
                        let mut j = journal.lock().unwrap_or_else(|p| p.into_inner());
                        j.finished(done, &todo, &journal_path, progress)
                    });
                    if written.is_err() {
                        failed.store(true, Ordering::Relaxed);
                        return written;
                    }
                }
            })
    })?;
    let Journal {
        file: f,
        table,
        pending,
        ..
    } = journal.into_inner().unwrap_or_else(|p| p.into_inner());
    debug_assert!(pending.is_empty());
    f.sync_all().map_err(SweepError::io(&journal_path))?;
    drop(f);
    progress.finish();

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
