//! `cargo xtask sweep-report DIR [--metric PATH] [--out OUT]`: figures, runs.csv and index.html
//! of a sweep directory.

use crate::error::CliError;
use std::path::PathBuf;

/// Arguments of `sweep-report`.
#[derive(clap::Args, Debug)]
pub struct SweepReportArgs {
    /// The sweep directory (of `sweep`, or of `merge`).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// The metric to draw: a key of summary.json's metrics, e.g. position_m.mae (default),
    /// energy_kwh, per_unit.0.coupler_m.max.
    #[arg(long, value_name = "PATH", default_value = sim_runner::sweep::DEFAULT_METRIC)]
    pub metric: String,
    /// Where to write (default: DIR itself, beside summary.json).
    #[arg(long, value_name = "OUT")]
    pub out: Option<PathBuf>,
}

/// `cargo xtask sweep-report`.
pub fn main(args: SweepReportArgs) -> Result<(), CliError> {
    let written = sim_runner::sweep::sweep_report(&args.dir, args.out.as_deref(), &args.metric)?;
    outln!("{} runs; wrote", written.runs);
    for f in &written.files {
        outln!("  {}", f.display());
    }
    Ok(())
}
