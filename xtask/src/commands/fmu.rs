//! `cargo xtask fmu SCENARIO --out DIR [--strategy S]`: the scenario's sampled controller as an
//! FMI 3.0 co-simulation FMU, `DIR/<scenario name>.fmu` (docs/fmu.md).
//!
//! Checks the arguments and the scenario first (exit 2, nothing written), then builds the FMU's
//! binary (`cargo build --release --offline -p dobc-fmu --lib`), prepares the scenario (K from
//! Theorem 2 or `synthesis.K`), assembles the archive in memory and writes it atomically.

use crate::error::CliError;
use sim_runner::{SampledController, StrategyKind, prepare};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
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

/// Builds the FMU's shared library; returns its path (from cargo's artifact messages).
fn build_library() -> Result<PathBuf, CliError> {
    if !(cfg!(target_os = "linux") && cfg!(target_arch = "x86_64")) {
        return Err(CliError::Input(
            "fmu: only x86_64-linux binaries are packaged; run it on x86_64 Linux".into(),
        ));
    }
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(crate::paths::workspace_root())
        .args([
            "build",
            "--release",
            "--offline",
            "-p",
            "dobc-fmu",
            "--lib",
            "--message-format=json-render-diagnostics",
        ])
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| CliError::Failure(format!("cannot run cargo to build the FMU binary: {e}")))?;
    if !out.status.success() {
        return Err(CliError::Failure(format!(
            "cargo build -p dobc-fmu failed ({})",
            out.status
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|m| m["reason"] == "compiler-artifact" && m["target"]["name"] == "dobc_fmu")
        .flat_map(|m| {
            m["filenames"]
                .as_array()
                .cloned()
                .unwrap_or_default()
                .into_iter()
        })
        .filter_map(|f| f.as_str().map(PathBuf::from))
        .find(|f| f.extension().is_some_and(|e| e == "so"))
        .ok_or_else(|| {
            CliError::Failure("cargo built dobc-fmu but reported no shared library".into())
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

    let library_path = build_library()?;
    let library =
        std::fs::read(&library_path).map_err(|e| crate::error::io_failure(&library_path, e))?;
    let built_s = t0.elapsed().as_secs_f64();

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
    outln!("(build the binary {built_s:.2} s, prepare and package {packaged_s:.2} s)");
    Ok(())
}
