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
            | SimError::Isa(_)
            | SimError::Invalid { .. } => CliError::Input(m),
            SimError::Synthesis(ref s) => CliError::Failure(format!("{m}{}", synthesis_hint(s))),
            SimError::Verify(_) | SimError::SampledLoop { .. } | SimError::Io { .. } => {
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

/// What a user can change when the LMI gives no gain (the scenario fields of docs/scenario.md).
fn synthesis_hint(e: &lmi_synth::SynthError) -> &'static str {
    use lmi_synth::SynthError as E;
    match e {
        E::Infeasible { .. } => {
            "; the plant cannot meet the objective: lower synthesis.objective.decay_rate, check \
             faults.rho and the observer gain, or give a gain of your own as synthesis.K"
        }
        E::SolverFailed { .. } | E::VerificationFailed { .. } => {
            "; try synthesis.objective {\"kind\": \"two_stage\", ...}, a larger synthesis.margin, or \
             give a gain of your own as synthesis.K"
        }
        _ => "",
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
