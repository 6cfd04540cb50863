//! One module per subcommand.

pub mod bench;
pub mod dashboard;
pub mod embedded;
pub mod fmu;
pub mod instructions;
pub mod merge;
pub mod model;
pub mod paper;
pub mod run;
pub mod sweep;
pub mod sweep_report;
pub mod synth;

use crate::error::CliError;
use sim_runner::Scenario;
use std::path::Path;

/// Loads and validates a scenario file; every problem is an input error naming the field.
pub fn load_scenario(path: &Path) -> Result<Scenario, CliError> {
    Scenario::load(path).map_err(|e| {
        CliError::Input(format!(
            "{}: {}",
            path.display(),
            crate::error::one_line(&e.to_string())
        ))
    })
}
