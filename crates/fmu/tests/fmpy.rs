//! The exported metro-b6 controllers in FMPy (docs/fmu.md#the-test), without and with the
//! drive model: FMPy validates the FMU, and driven with the measured signals of the project's
//! own run it sends that run's commands and estimates bit for bit (scripts/fmpy/check_fmu.py
//! says exactly what is compared).
//!
//! Needs the venv of `scripts/fmpy/setup.sh` (target/fmpy-venv, or $FMPY_VENV); without it the
//! test says so and passes, except under CI=true, where a skip fails (real part `fmpy`,
//! docs/ci.md#real-parts).

use std::path::PathBuf;

use sim_runner::{Scenario, StrategyKind, prepare};

mod fmpy_check;
#[path = "../../../.ci/real_part.rs"]
mod real_part;

/// The cdylib of this crate, built with the test (target/<profile>/[deps/]libdobc_fmu.so).
fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let deps = exe.parent().expect("deps directory");
    let name = "libdobc_fmu.so";
    [deps.join(name), deps.join("..").join(name)]
        .into_iter()
        .find(|p| p.is_file())
        .unwrap_or_else(|| panic!("{name} not found beside {}", exe.display()))
}

/// The text of `scenarios/<file>`.
fn scenario_text(file: &str) -> String {
    std::fs::read_to_string(fmpy_check::workspace().join("scenarios").join(file)).unwrap()
}

/// Exports the scenario `text` with `strategy` (the packaging code on this crate's own
/// cdylib), records the project's run, and has check_fmu.py compare the two in FMPy.
fn fmpy_replays(text: &str, strategy: StrategyKind) {
    let py = match fmpy_check::python() {
        Ok(p) => p,
        Err(why) => return real_part::missing("fmpy", &why),
    };
    let scenario = Scenario::from_json_str(text).unwrap();
    let p = prepare(&scenario).unwrap();

    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("fmpy-{}", scenario.name));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("samples.csv");
    fmpy_check::write_run(&p, strategy, &csv);

    let library = std::fs::read(library()).unwrap();
    let fmu = dobc_fmu::package::archive(text, &p, strategy, &library).unwrap();
    let fmu_path = dir.join(dobc_fmu::package::file_name(&scenario.name));
    std::fs::write(&fmu_path, &fmu).unwrap();

    fmpy_check::check(&py, &fmu_path, &csv);
    real_part::used(
        "fmpy",
        &format!(
            "crates/fmu/tests/fmpy.rs: validate_fmu, FMU3Slave and simulate_fmu on the {} FMU ({strategy}), bit for bit",
            scenario.name
        ),
    );
}

#[test]
fn fmpy_validates_and_replays_metro_b6_bit_for_bit() {
    fmpy_replays(&scenario_text("metro-b6.json"), StrategyKind::IdobcRobust);
}

/// With the drive model as shipped (observer input F̂, the drive-aware gain robust over τ̂,
/// feed-forward through the drive).
#[test]
fn fmpy_validates_and_replays_metro_b6_drive_aware_bit_for_bit() {
    fmpy_replays(
        &scenario_text("metro-b6-drive-aware.json"),
        StrategyKind::IdobcRobust,
    );
}

/// The drive model in the observer and the feed-forward only (the drive-blind K), under its own
/// name.
#[test]
fn fmpy_validates_and_replays_metro_b6_drive_no_gain_bit_for_bit() {
    let mut v: serde_json::Value =
        serde_json::from_str(&scenario_text("metro-b6-drive-aware.json")).unwrap();
    v["name"] = "metro-b6-drive-no-gain".into();
    v["controller"]["drive_model"]["use"] = serde_json::json!(["observer", "feedforward"]);
    let dm = v["controller"]["drive_model"].as_object_mut().unwrap();
    dm.remove("robust_time_constant_s");
    v.as_object_mut().unwrap().remove("synthesis");
    fmpy_replays(
        &serde_json::to_string_pretty(&v).unwrap(),
        StrategyKind::IdobcRobust,
    );
}
