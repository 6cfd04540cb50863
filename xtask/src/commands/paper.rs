//! `cargo xtask paper`: the paper case, Tables 3 and 4 side by side, report and figures in target/paper/.

use crate::error::CliError;
use crate::paths;

/// `cargo xtask paper`.
pub fn main() -> Result<(), CliError> {
    let scenario_path = paths::paper_scenario();
    let scenario = super::load_scenario(&scenario_path)?;
    let out = paths::paper_out();
    let sim = super::run::simulate(&scenario, &sim_runner::StrategyKind::ALL, &out, true, true)?;
    outln!("{}", sim_runner::paper_comparison(&sim.report));
    outln!("scenario: {}", scenario_path.display());
    super::run::print_written(&sim);
    Ok(())
}
