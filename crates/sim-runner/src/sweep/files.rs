//! The files of a sweep directory: atomic writes, `manifest.json`, and the append-only `runs.jsonl`.

use super::args::Shard;
use super::error::SweepError;
use super::params::Axis;
use super::plan::{ScenarioId, SweepConfig};
use serde::{Deserialize, Serialize};
use std::fs::{self, File, OpenOptions};
use std::io::BufWriter;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Name of the manifest file in a sweep directory.
pub const MANIFEST: &str = "manifest.json";
/// Name of the run journal in a sweep directory.
pub const RUNS: &str = "runs.jsonl";
/// Name of the summary file in a sweep directory.
pub const SUMMARY: &str = "summary.json";
/// The manifest's format tag.
pub const FORMAT: &str = "urt-dobc-sweep/1";

/// A directory of that name inside a sweep directory holds the outputs of its shards (as
/// `scripts/slurm/submit.sh` lays them out: `DIR/shards/<I>`); it does not make the directory
/// "not a sweep directory" before the merge writes there.
pub const SHARDS: &str = "shards";

const TMP_PREFIX: &str = ".tmp-";

/// The temporary file beside `path` that [`write_atomic`] and [`write_atomic_with`] write
/// first: same directory (so the rename is atomic), named by [`TMP_PREFIX`] and the process id.
fn tmp_path(path: &Path) -> PathBuf {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    dir.join(format!("{TMP_PREFIX}{}-{name}", std::process::id()))
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, synced, then
/// renamed over `path`, so a reader (or a crash) sees either the old file or the whole new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    let tmp = tmp_path(path);
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(SweepError::io(path))
}

/// Writes a file atomically as [`write_atomic`] does, its bytes produced by `fill` through a
/// buffered writer (for files too large to hold in memory).
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> Result<(), SweepError>,
) -> Result<(), SweepError> {
    let tmp = tmp_path(path);
    let result = (|| {
        let f = File::create(&tmp).map_err(SweepError::io(&tmp))?;
        let mut w = BufWriter::with_capacity(1 << 20, f);
        fill(&mut w)?;
        let f = w.into_inner().map_err(|e| SweepError::Io {
            path: tmp.clone(),
            source: e.into_error(),
        })?;
        f.sync_all().map_err(SweepError::io(&tmp))?;
        fs::rename(&tmp, path).map_err(SweepError::io(path))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// `manifest.json`: what the sweep in a directory is. Written first; a resumed or merged sweep must match it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: String,
    /// The scenario.
    pub scenario: ScenarioId,
    /// Seeds `0..seeds`.
    pub seeds: u64,
    /// Fault vectors.
    pub rho: Vec<Vec<f64>>,
    /// Swept scenario parameters (absent when there are none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<Axis>,
    /// Strategy names.
    pub strategies: Vec<String>,
    /// This directory's shard.
    pub shard: Shard,
    /// Runs of the whole sweep (all shards).
    pub total_runs: u64,
}

impl Manifest {
    /// The manifest of a configuration (threads and the output path are not part of it).
    pub fn of(config: &SweepConfig) -> Result<Manifest, SweepError> {
        Ok(Manifest {
            format: FORMAT.to_string(),
            scenario: config.scenario.clone(),
            seeds: config.seeds,
            rho: config.rho.clone(),
            params: config.params.clone(),
            strategies: config.strategies.clone(),
            shard: config.shard,
            total_runs: config.total_runs()?,
        })
    }

    /// The manifest as the bytes written to `manifest.json`. Manifests are compared on these bytes,
    /// never on re-parsed floats.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut s = serde_json::to_string_pretty(self).expect("a Manifest always serializes");
        s.push('\n');
        s.into_bytes()
    }

    /// The sweep arguments as compact JSON, for error messages.
    pub fn args_line(&self) -> String {
        let mut v = serde_json::json!({
            "seeds": self.seeds, "rho": self.rho, "strategies": self.strategies, "shard": self.shard.to_string(),
        });
        if !self.params.is_empty() {
            v["params"] = serde_json::json!(self.params);
        }
        v.to_string()
    }
}

/// What [`inspect_dir`] found at a sweep's output path.
#[derive(Debug)]
pub enum DirState {
    /// Nothing there (or an empty directory, or only leftovers of an interrupted atomic write).
    Fresh,
    /// A directory holding this very sweep.
    Resume,
}

/// Checks, without writing anything, that `config.out` is free or holds the same sweep.
pub fn inspect_dir(config: &SweepConfig) -> Result<DirState, SweepError> {
    let dir = &config.out;
    let expected = Manifest::of(config)?;
    match fs::metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(DirState::Fresh),
        Err(e) => {
            return Err(SweepError::Io {
                path: dir.clone(),
                source: e,
            });
        }
        Ok(m) if !m.is_dir() => {
            return Err(SweepError::NotASweepDir {
                path: dir.clone(),
                message: "exists and is not a directory".into(),
            });
        }
        Ok(_) => {}
    }
    let manifest_path = dir.join(MANIFEST);
    match fs::read(&manifest_path) {
        Ok(bytes) => {
            if bytes == expected.to_bytes() {
                Ok(DirState::Resume)
            } else {
                Err(other_sweep(dir, &bytes, &expected))
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let foreign = fs::read_dir(dir)
                .map_err(SweepError::io(dir))?
                .filter_map(Result::ok)
                .any(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    let shards = name == SHARDS && e.file_type().is_ok_and(|t| t.is_dir());
                    !name.starts_with(TMP_PREFIX) && !shards
                });
            if foreign {
                Err(SweepError::NotASweepDir {
                    path: dir.clone(),
                    message: format!(
                        "exists, is not empty and has no {MANIFEST}; use another --out or delete it"
                    ),
                })
            } else {
                Ok(DirState::Fresh)
            }
        }
        Err(e) => Err(SweepError::Io {
            path: manifest_path,
            source: e,
        }),
    }
}

fn other_sweep(dir: &Path, bytes: &[u8], asked: &Manifest) -> SweepError {
    let scenario = |m: &Manifest| format!("{:?} (hash {})", m.scenario.name, m.scenario.hash);
    match serde_json::from_slice::<Manifest>(bytes) {
        Ok(m) => SweepError::OtherSweep {
            dir: dir.to_path_buf(),
            scenario: scenario(&m),
            args: m.args_line(),
            asked_scenario: scenario(asked),
            asked_args: asked.args_line(),
        },
        Err(e) => SweepError::NotASweepDir {
            path: dir.join(MANIFEST),
            message: format!(
                "is not a sweep manifest of this version ({e}); use another --out or delete it"
            ),
        },
    }
}

/// Reads and checks a manifest file (format tag, consistent sizes, a valid shard).
pub fn read_manifest(dir: &Path) -> Result<Manifest, SweepError> {
    let path = dir.join(MANIFEST);
    let bytes = match fs::read(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(SweepError::NotASweepDir {
                path,
                message: "not found: not a sweep directory".into(),
            });
        }
        r => r.map_err(SweepError::io(&path))?,
    };
    let bad = |message: String| SweepError::NotASweepDir {
        path: path.clone(),
        message,
    };
    let m: Manifest = serde_json::from_slice(&bytes)
        .map_err(|e| bad(format!("is not a sweep manifest ({e})")))?;
    if m.format != FORMAT {
        return Err(bad(format!(
            "has format {:?}, expected {FORMAT:?}",
            m.format
        )));
    }
    let config = config_of(&m, dir);
    config
        .validate()
        .map_err(|e| bad(format!("is inconsistent: {e}")))?;
    if config.total_runs()? != m.total_runs {
        return Err(bad(format!(
            "total_runs {} differs from seeds × rho × strategies",
            m.total_runs
        )));
    }
    Ok(m)
}

/// A configuration equivalent to a manifest (for key computations).
pub(crate) fn config_of(m: &Manifest, dir: &Path) -> SweepConfig {
    SweepConfig {
        scenario: m.scenario.clone(),
        seeds: m.seeds,
        rho: m.rho.clone(),
        params: m.params.clone(),
        strategies: m.strategies.clone(),
        shard: m.shard,
        threads: 1,
        out: PathBuf::from(dir),
    }
}

/// Opens `runs.jsonl` for appending finished runs.
pub(crate) fn open_journal(dir: &Path) -> Result<File, SweepError> {
    let path = dir.join(RUNS);
    OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(SweepError::io(&path))
}
