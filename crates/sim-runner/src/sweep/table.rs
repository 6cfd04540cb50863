//! The runs of a sweep held as columns, and the streaming reader of `runs.jsonl` that fills them.
//!
//! A sweep of 10⁶ runs has a `runs.jsonl` of about 1.6 GB; parsed into JSON trees it would take
//! tens of GB. What the summary needs is, per run, whether it is there and whether it diverged,
//! and per numeric metric one f64: so the journal is read line by line (one line in memory at a
//! time), and each metric leaf goes into its own `Vec<f64>` column indexed by the run's
//! position in its shard (NaN: the run has no such metric; JSON has no NaN, so it cannot clash
//! with a value). For the paper's 45 metrics that is 360 MB per 10⁶ runs
//! (`docs/performance.md#sweep-bookkeeping`).

use super::args::Shard;
use super::error::SweepError;
use super::files::{Manifest, config_of};
use super::record::RunRecord;
use serde_json::Value;
use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::Path;

/// The runs of one sweep directory (or of a merged sweep) as columns.
#[derive(Clone, Debug)]
pub struct RunTable {
    shard: Shard,
    positions: usize,
    present: Vec<bool>,
    /// Divergence time per position (NaN: did not diverge, or absent).
    diverged_at_s: Vec<f64>,
    count: usize,
    names: Vec<String>,
    ids: HashMap<String, usize>,
    columns: Vec<Vec<f64>>,
}

impl RunTable {
    /// An empty table for the runs of `manifest`'s shard.
    pub fn new(manifest: &Manifest) -> RunTable {
        let positions = config_of(manifest, Path::new(".")).shard_runs() as usize;
        RunTable {
            shard: manifest.shard,
            positions,
            present: vec![false; positions],
            diverged_at_s: vec![f64::NAN; positions],
            count: 0,
            names: Vec::new(),
            ids: HashMap::new(),
            columns: Vec::new(),
        }
    }

    /// The position of run `index` (which must belong to the shard).
    pub fn position(&self, index: u64) -> usize {
        ((index - self.shard.index) / self.shard.count) as usize
    }

    /// The run index at `position`.
    pub fn index(&self, position: usize) -> u64 {
        self.shard.index + position as u64 * self.shard.count
    }

    /// Number of positions (the shard's runs, done or not).
    pub fn positions(&self) -> usize {
        self.positions
    }

    /// Whether run `index` is in the table.
    pub fn contains(&self, index: u64) -> bool {
        self.present[self.position(index)]
    }

    /// Number of runs in the table.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether the table holds no run.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Whether the run at `position` is there and diverged.
    pub fn diverged_at(&self, position: usize) -> bool {
        !self.diverged_at_s[position].is_nan()
    }

    /// When the run at `position` diverged (None: it did not, or is absent).
    pub fn diverged_time(&self, position: usize) -> Option<f64> {
        let t = self.diverged_at_s[position];
        (!t.is_nan()).then_some(t)
    }

    /// Whether the run at `position` is there.
    pub fn present_at(&self, position: usize) -> bool {
        self.present[position]
    }

    /// Number of diverged runs.
    pub fn diverged(&self) -> usize {
        self.diverged_at_s.iter().filter(|d| !d.is_nan()).count()
    }

    /// The metric names (dotted paths, see [`super::flatten_numeric`]) in the order first seen.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The column of metric `k` of [`RunTable::names`], by position (NaN: absent).
    pub fn column(&self, k: usize) -> &[f64] {
        &self.columns[k]
    }

    /// The column of the metric named `name`, if any run has it.
    pub fn column_by_name(&self, name: &str) -> Option<&[f64]> {
        self.ids.get(name).map(|&k| &self.columns[k][..])
    }

    /// Adds a run (which must belong to the shard). Error: it is there already.
    pub fn insert(&mut self, record: &RunRecord) -> Result<(), String> {
        let pos = self.position(record.index);
        if self.present[pos] {
            return Err(format!("run {} appears twice", record.index));
        }
        self.present[pos] = true;
        // A divergence time is finite (JSON has no NaN); NaN marks "did not diverge".
        self.diverged_at_s[pos] = record.diverged_at_s.unwrap_or(f64::NAN);
        self.count += 1;
        let mut path = String::new();
        self.flatten(pos, &mut path, &record.metrics);
        Ok(())
    }

    /// The numeric leaves of `value` into the columns, by dotted path, as `flatten_numeric`
    /// does, with one path buffer and no allocation per leaf.
    fn flatten(&mut self, pos: usize, path: &mut String, value: &Value) {
        match value {
            Value::Number(n) => {
                if let Some(x) = n.as_f64() {
                    let k = match self.ids.get(path.as_str()) {
                        Some(&k) => k,
                        None => {
                            let k = self.names.len();
                            self.names.push(path.clone());
                            self.ids.insert(path.clone(), k);
                            self.columns.push(vec![f64::NAN; self.positions]);
                            k
                        }
                    };
                    self.columns[k][pos] = x;
                }
            }
            Value::Object(map) => {
                for (key, v) in map {
                    let len = path.len();
                    if len > 0 {
                        path.push('.');
                    }
                    path.push_str(key);
                    self.flatten(pos, path, v);
                    path.truncate(len);
                }
            }
            Value::Array(items) => {
                for (i, v) in items.iter().enumerate() {
                    let len = path.len();
                    if len > 0 {
                        path.push('.');
                    }
                    path.push_str(&i.to_string());
                    self.flatten(pos, path, v);
                    path.truncate(len);
                }
            }
            _ => {}
        }
    }
}

/// Where one record lies in its file.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Span {
    pub offset: u64,
    pub len: u32,
}

/// The length of the complete lines of `file` (up to and including its last newline), found
/// by reading backwards from the end in blocks, never the whole file.
fn complete_len(file: &mut File, size: u64) -> std::io::Result<u64> {
    const BLOCK: u64 = 1 << 16;
    let mut end = size;
    let mut buf = vec![0u8; BLOCK as usize];
    while end > 0 {
        let start = end.saturating_sub(BLOCK);
        let n = (end - start) as usize;
        file.seek(SeekFrom::Start(start))?;
        file.read_exact(&mut buf[..n])?;
        if let Some(p) = buf[..n].iter().rposition(|&b| b == b'\n') {
            return Ok(start + p as u64 + 1);
        }
        end = start;
    }
    Ok(0)
}

/// Reads `runs.jsonl` of `dir` line by line, checks each record against `manifest` (belongs to
/// its shard, matches its key) and hands it to `each` with where it lies. With `repair`, a torn
/// last line (no newline: the process was killed while writing it) is cut off by truncating the
/// file to its last complete line; without, it is an error. `each` may refuse a record (a
/// duplicate): that is reported as a damaged line.
pub(crate) fn scan_runs(
    dir: &Path,
    manifest: &Manifest,
    repair: bool,
    mut each: impl FnMut(RunRecord, Span) -> Result<(), String>,
) -> Result<(), SweepError> {
    let path = dir.join(super::files::RUNS);
    let mut file = match File::open(&path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(SweepError::Io { path, source: e }),
    };
    let size = file.metadata().map_err(SweepError::io(&path))?.len();
    let complete = complete_len(&mut file, size).map_err(SweepError::io(&path))?;
    if complete < size {
        if !repair {
            let mut lines = 0usize;
            file.seek(SeekFrom::Start(0))
                .map_err(SweepError::io(&path))?;
            for b in BufReader::new(&file).take(complete).bytes() {
                lines += usize::from(b.map_err(SweepError::io(&path))? == b'\n');
            }
            return Err(SweepError::Corrupt {
                path,
                line: lines + 1,
                message:
                    "torn last line (an interrupted run); resume the sweep of this directory first"
                        .into(),
            });
        }
        let f = OpenOptions::new()
            .write(true)
            .open(&path)
            .map_err(SweepError::io(&path))?;
        f.set_len(complete).map_err(SweepError::io(&path))?;
        f.sync_all().map_err(SweepError::io(&path))?;
    }
    file.seek(SeekFrom::Start(0))
        .map_err(SweepError::io(&path))?;
    let config = config_of(manifest, dir);
    let mut reader = BufReader::with_capacity(1 << 20, file).take(complete);
    let mut line = Vec::new();
    let (mut offset, mut k) = (0u64, 0usize);
    loop {
        line.clear();
        let n = reader
            .read_until(b'\n', &mut line)
            .map_err(SweepError::io(&path))?;
        if n == 0 {
            return Ok(());
        }
        k += 1;
        let span = Span {
            offset,
            len: n as u32,
        };
        offset += n as u64;
        let body = line.strip_suffix(b"\n").unwrap_or(&line);
        if body.is_empty() {
            continue;
        }
        let corrupt = |message: String| SweepError::Corrupt {
            path: path.clone(),
            line: k,
            message,
        };
        let rec: RunRecord =
            serde_json::from_slice(body).map_err(|e| corrupt(format!("not a run record: {e}")))?;
        if rec.index >= manifest.total_runs || !manifest.shard.contains(rec.index) {
            return Err(corrupt(format!(
                "run {} does not belong to shard {}",
                rec.index, manifest.shard
            )));
        }
        let key = config.key(rec.index);
        let point = (!manifest.params.is_empty()).then_some(key.point_index);
        if key.seed != rec.seed
            || key.rho_index != rec.rho_index
            || key.strategy != rec.strategy
            || point != rec.point_index
        {
            return Err(corrupt(format!(
                "run {} does not match its key (seed, point_index, rho_index, strategy)",
                rec.index
            )));
        }
        each(rec, span).map_err(corrupt)?;
    }
}

/// The table of `runs.jsonl` of `dir`, read line by line. Every record must belong to
/// `manifest`'s shard, match its key and appear once (else a damaged-file error naming the line).
/// With `repair`, a torn last line (a kill mid-write) is cut off by truncating the file to its
/// last complete line; without, it is an error.
pub fn read_table(dir: &Path, manifest: &Manifest, repair: bool) -> Result<RunTable, SweepError> {
    let mut table = RunTable::new(manifest);
    scan_runs(dir, manifest, repair, |rec, _| table.insert(&rec))?;
    Ok(table)
}
