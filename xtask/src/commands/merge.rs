//! `cargo xtask merge DIR... --out OUT`: joins the shard outputs of one sweep.

use crate::error::CliError;
use std::path::PathBuf;

/// Arguments of `merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The shard directories (`sweep --shard I/N` outputs), all N of them, any order.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Output directory: manifest.json, runs.jsonl (by index), summary.json (byte-identical to the unsharded sweep's).
    #[arg(long, value_name = "OUT")]
    pub out: PathBuf,
}

/// `cargo xtask merge`.
pub fn main(args: MergeArgs) -> Result<(), CliError> {
    let summary = sim_runner::sweep::merge(&args.dirs, &args.out)?;
    outln!(
        "merged {} shards; wrote {}",
        args.dirs.len(),
        summary.display()
    );
    Ok(())
}
