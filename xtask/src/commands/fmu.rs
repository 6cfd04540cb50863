//! `cargo xtask fmu SCENARIO --out DIR [--strategy S]`: the scenario's sampled controller as an
//! FMI 3.0 co-simulation FMU, `DIR/<scenario name>.fmu` (docs/fmu.md).
//!
//! Checks the arguments and the scenario first (exit 2, nothing written), then reads the FMU's
//! binary (the cdylib cargo built together with xtask, see `library`), prepares the scenario
//! (K from Theorem 2 or `synthesis.K`), assembles the archive in memory and writes it
//! atomically.

use crate::error::CliError;
use sim_runner::{SampledController, StrategyKind, prepare};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `fmu`.
#[derive(clap::Args, Debug)]
pub struct FmuArgs {
    /// The scenario file (JSON, see docs/scenario.md); it needs a `controller` block.
    pub scenario: PathBuf,
    /// Output directory: `<scenario name>.fmu`.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The observer: tdobc, idobc_causal or idobc_robust (the oracle needs the simulator's
    /// truth).
    #[arg(long, value_name = "S", default_value = "idobc_robust")]
    pub strategy: String,
}

fn parse_strategy(name: &str) -> Result<StrategyKind, CliError> {
    StrategyKind::ALL
        .into_iter()
        .find(|k| k.as_str() == name)
        .ok_or_else(|| {
            CliError::Input(format!(
                "--strategy {name:?}: expected tdobc, idobc_causal or idobc_robust"
            ))
        })
}

/// The output directory, or its nearest existing ancestor, must be a directory.
fn check_out(out: &Path) -> Result<(), CliError> {
    let existing = out
        .ancestors()
        .find(|a| a.as_os_str().is_empty() || a.exists());
    match existing {
        Some(a) if !a.as_os_str().is_empty() && !a.is_dir() => Err(CliError::Input(format!(
            "--out {}: {} exists and is not a directory",
            out.display(),
            a.display()
        ))),
        _ => Ok(()),
    }
}

/// The FMU's shared library: the cdylib that cargo built together with this xtask binary.
///
/// xtask depends on dobc-fmu, whose library target is both an rlib and a cdylib, so every
/// build of xtask compiles dobc-fmu once into both and leaves `deps/libdobc_fmu.so` beside the
/// binary: the same compilation as the packaging code linked into xtask, with the same
/// dependency features. A nested `cargo build -p dobc-fmu` would resolve the features of that
/// package alone (no `syn/full`, so other serde_derive and serde units) and recompile serde,
/// faer, clarabel and sim-runner once (docs/fmu.md#export).
fn library() -> Result<PathBuf, CliError> {
    if !(cfg!(target_os = "linux") && cfg!(target_arch = "x86_64")) {
        return Err(CliError::Input(
            "fmu: only x86_64-linux binaries are packaged; run it on x86_64 Linux".into(),
        ));
    }
    let exe = std::env::current_exe()
        .map_err(|e| CliError::Failure(format!("cannot locate the xtask binary: {e}")))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let name = "libdobc_fmu.so";
    [dir.join("deps").join(name), dir.join(name)]
        .into_iter()
        .find(|p| p.is_file())
        .ok_or_else(|| {
            CliError::Failure(format!(
                "{name} is not in {}/deps, where cargo leaves it when it builds xtask: run \
                 this through `cargo xtask fmu` (or rebuild xtask with cargo)",
                dir.display()
            ))
        })
}

/// `cargo xtask fmu`.
pub fn main(args: FmuArgs) -> Result<(), CliError> {
    let t0 = Instant::now();
    let scenario = super::load_scenario(&args.scenario)?;
    let text = std::fs::read_to_string(&args.scenario)
        .map_err(|e| CliError::Input(format!("{}: {e}", args.scenario.display())))?;
    let strategy = parse_strategy(&args.strategy)?;
    SampledController::check(&scenario, strategy).map_err(|e| {
        CliError::Input(format!(
            "{}: {}",
            args.scenario.display(),
            crate::error::one_line(&e.to_string())
        ))
    })?;
    check_out(&args.out)?;

    let library_path = library()?;
    let library =
        std::fs::read(&library_path).map_err(|e| crate::error::io_failure(&library_path, e))?;
    let read_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let prepared = prepare(&scenario)?;
    let fmu = dobc_fmu::package::archive(&text, &prepared, strategy, &library)
        .map_err(|e| CliError::Failure(e.to_string()))?;
    let packaged_s = t1.elapsed().as_secs_f64();

    std::fs::create_dir_all(&args.out)
        .map_err(|e| CliError::Input(format!("--out {}: {e}", args.out.display())))?;
    let path = args.out.join(dobc_fmu::package::file_name(&scenario.name));
    let tmp = path.with_extension("fmu.partial");
    std::fs::write(&tmp, &fmu)
        .and_then(|()| std::fs::rename(&tmp, &path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            crate::error::io_failure(&path, e)
        })?;
    outln!(
        "wrote {} ({:.1} MB; {} units, {} observer, step {} s)",
        path.display(),
        fmu.len() as f64 / 1e6,
        scenario.n(),
        strategy,
        scenario.period_steps() as f64 * scenario.sim.dt_s
    );
    outln!(
        "(checks and the binary {} {read_s:.2} s, prepare and package {packaged_s:.2} s)",
        library_path.display()
    );
    Ok(())
}
