//! `cargo xtask fmu`: bad input exits with 2, one line on stderr, nothing written; and the
//! command end to end: `xtask fmu scenarios/metro-b6.json --out DIR`, then FMPy validates and
//! simulates the FMU it wrote against the project's run (docs/fmu.md#the-test).

use crate::common;
use common::*;
#[path = "../../crates/fmu/tests/fmpy_check/mod.rs"]
mod fmpy_check;
use crate::real_part;

use sim_runner::{Scenario, StrategyKind, prepare};

/// `fmu` with `args` is refused (exit 2, one line, nothing written).
fn fmu_rejected(args: &[&str], needle: &str) {
    let args: Vec<&str> = std::iter::once("fmu").chain(args.iter().copied()).collect();
    rejected(&args, needle);
}

fn metro() -> String {
    paper_path()
        .with_file_name("metro-b6.json")
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn a_scenario_without_a_controller_block_is_refused() {
    let paper = paper_path();
    fmu_rejected(&[paper.to_str().unwrap(), "--out", "{out}"], "controller");
}

#[test]
fn bad_paths_are_refused() {
    fmu_rejected(
        &["/nonexistent/metro.json", "--out", "{out}"],
        "/nonexistent/metro.json",
    );
    let file = write_text("fmu-not-a-dir", "x");
    let f = file.to_str().unwrap();
    let under = format!("{f}/sub");
    fmu_rejected(&[&metro(), "--out", f], "not a directory");
    fmu_rejected(&[&metro(), "--out", &under], "not a directory");
    let _ = std::fs::remove_file(&file);
}

#[test]
fn the_oracle_and_unknown_strategies_are_refused() {
    fmu_rejected(
        &[&metro(), "--out", "{out}", "--strategy", "idobc_oracle"],
        "oracle",
    );
    fmu_rejected(
        &[&metro(), "--out", "{out}", "--strategy", "pid"],
        "--strategy \"pid\"",
    );
}

/// The real command, end to end: the xtask binary (what `cargo xtask` runs) exports metro-b6
/// with its default observer, and FMPy validates the FMU and replays the project's run of the
/// same scenario through it, bit for bit (scripts/fmpy/check_fmu.py). Needs the FMPy venv
/// (real part `fmpy`: skips outside CI saying so, fails under CI=true).
#[test]
fn the_exported_metro_b6_fmu_passes_fmpy() {
    let py = match fmpy_check::python() {
        Ok(p) => p,
        Err(why) => return real_part::missing("fmpy", &why),
    };
    let out = temp_path("fmu-e2e");
    let o = run(&["fmu", &metro(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "xtask fmu: {}", stderr(&o));
    let fmu = out.join("metro-b6.fmu");
    assert!(fmu.is_file(), "{}: {}", fmu.display(), stdout(&o));
    assert!(
        stdout(&o).contains("idobc_robust observer"),
        "{}",
        stdout(&o)
    );

    let p = prepare(&Scenario::load(std::path::Path::new(&metro())).unwrap()).unwrap();
    let csv = out.join("samples.csv");
    fmpy_check::write_run(&p, StrategyKind::IdobcRobust, &csv);
    fmpy_check::check(&py, &fmu, &csv);
    real_part::used(
        "fmpy",
        "xtask/tests/fmu.rs: xtask fmu scenarios/metro-b6.json --out DIR, then validate_fmu, FMU3Slave and simulate_fmu, bit for bit",
    );
    let _ = std::fs::remove_dir_all(&out);
}
