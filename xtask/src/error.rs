//! The CLI's two kinds of failure and their exit codes.

use sim_runner::sweep::SweepError;
use sim_runner::{ScenarioError, SimError};
use std::process::ExitCode;

/// Why a command failed.
#[derive(Debug)]
pub enum CliError {
    /// Bad input (arguments, scenario, output directory of another sweep): detected before any
    /// work, nothing written. Exit code 2.
    Input(String),
    /// A failure while working (synthesis infeasible, I/O). Exit code 1.
    Failure(String),
}

impl CliError {
    /// The process exit code.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            CliError::Input(_) => ExitCode::from(2),
            CliError::Failure(_) => ExitCode::from(1),
        }
    }

    /// The one-line message.
    pub fn message(&self) -> &str {
        match self {
            CliError::Input(m) | CliError::Failure(m) => m,
        }
    }
}

impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> Self {
        // An unreadable scenario file is an input error too: the path given is wrong.
        CliError::Input(one_line(&e.to_string()))
    }
}

impl From<SimError> for CliError {
    fn from(e: SimError) -> Self {
        let m = one_line(&e.to_string());
        match e {
            SimError::Scenario(_)
            | SimError::Model(_)
            | SimError::Observer(_)
            | SimError::Invalid { .. } => CliError::Input(m),
            SimError::Synthesis(_) | SimError::Verify(_) | SimError::Io { .. } => {
                CliError::Failure(m)
            }
        }
    }
}

impl From<SweepError> for CliError {
    fn from(e: SweepError) -> Self {
        let m = one_line(&e.to_string());
        if e.is_input() {
            CliError::Input(m)
        } else {
            CliError::Failure(m)
        }
    }
}

/// Folds a message onto one line (the CLI prints exactly one line per error).
pub fn one_line(s: &str) -> String {
    s.split('\n')
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// An I/O failure on `path`.
pub fn io_failure(path: &std::path::Path, e: std::io::Error) -> CliError {
    CliError::Failure(format!("{}: {e}", path.display()))
}
