//! The sweep's error type: bad input (exit code 2 in the CLI) versus failures (exit code 1).

use std::path::PathBuf;

/// What can go wrong in a sweep or a merge.
///
/// [`SweepError::is_input`] tells the CLI which errors are the user's input (exit code 2,
/// detected before any work) and which are failures while working (exit code 1).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A sweep argument is malformed or out of range (`--rho`, `--rho-grid`, `--shard`, `--seeds`, …).
    #[error("{field}: {message}")]
    Argument {
        /// The argument or field, e.g. `--rho-grid`.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The output directory holds another sweep (different scenario or arguments).
    #[error(
        "{dir} holds a sweep of scenario {scenario} with args {args}, but this one is of scenario \
         {asked_scenario} with args {asked_args}; use another --out or delete it",
        dir = dir.display()
    )]
    OtherSweep {
        /// The output directory.
        dir: PathBuf,
        /// The scenario name recorded in its manifest.
        scenario: String,
        /// The recorded sweep arguments (compact JSON).
        args: String,
        /// The scenario of the sweep that was asked for.
        asked_scenario: String,
        /// The arguments of the sweep that was asked for (compact JSON).
        asked_args: String,
    },
    /// The output path exists but is not a sweep directory.
    #[error("{}: {message}", path.display())]
    NotASweepDir {
        /// The offending path.
        path: PathBuf,
        /// Why it cannot be used.
        message: String,
    },
    /// Shards given to `merge` do not fit together (different sweeps, missing, duplicated or incomplete).
    #[error("merge: {0}")]
    Merge(String),
    /// A sweep file is damaged beyond the torn last line that resume repairs.
    #[error("{}: line {line}: {message}", path.display())]
    Corrupt {
        /// The damaged file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// An I/O failure, with the path it concerned.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The rayon thread pool could not be built.
    #[error("thread pool: {0}")]
    ThreadPool(String),
}

impl SweepError {
    /// True when the error is the user's input (the CLI exits with code 2), false for failures (code 1).
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            SweepError::Argument { .. }
                | SweepError::OtherSweep { .. }
                | SweepError::NotASweepDir { .. }
                | SweepError::Merge(_)
        )
    }

    pub(crate) fn arg(field: &str, message: impl Into<String>) -> SweepError {
        SweepError::Argument {
            field: field.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> SweepError {
        let path = path.into();
        move |source| SweepError::Io { path, source }
    }
}
