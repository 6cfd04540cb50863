//! The exported metro-b6 controller in FMPy (docs/fmu.md#the-test): FMPy validates the FMU, and
//! driven with the measured signals of the project's own metro-b6 run it sends that run's
//! commands and estimates bit for bit (scripts/fmpy/check_fmu.py says exactly what is compared).
//!
//! Needs the venv of `scripts/fmpy/setup.sh` (target/fmpy-venv, or $FMPY_VENV); without it the
//! test says so and passes, except under CI=true, where a skip fails (real part `fmpy`,
//! docs/ci.md#real-parts).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use sim_runner::{RunSpec, Scenario, StrategyKind, TraceRecorder, prepare};

#[path = "../../../.ci/real_part.rs"]
mod real_part;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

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

/// The venv's Python, or why there is none.
fn python() -> Result<PathBuf, String> {
    let venv = std::env::var_os("FMPY_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target/fmpy-venv"));
    let py = venv.join("bin/python");
    if !py.is_file() {
        return Err(format!(
            "{} not found: run scripts/fmpy/setup.sh",
            py.display()
        ));
    }
    let ok = Command::new(&py)
        .args(["-c", "import fmpy"])
        .status()
        .is_ok_and(|s| s.success());
    if ok {
        Ok(py)
    } else {
        Err(format!(
            "{} cannot import fmpy: run scripts/fmpy/setup.sh",
            py.display()
        ))
    }
}

fn hex(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

#[test]
fn fmpy_validates_and_replays_metro_b6_bit_for_bit() {
    let py = match python() {
        Ok(p) => p,
        Err(why) => return real_part::missing("fmpy", &why),
    };
    let scenario_path = workspace().join("scenarios/metro-b6.json");
    let text = std::fs::read_to_string(&scenario_path).unwrap();
    let scenario = Scenario::from_json_str(&text).unwrap();
    let p = prepare(&scenario).unwrap();
    let strategy = StrategyKind::IdobcRobust;

    // The project's run, with the controller's signals at every sample.
    let mut rec = TraceRecorder::new(usize::MAX).with_controller_samples();
    let out = p.run(&RunSpec::new(strategy), Some(&mut rec));
    assert_eq!(out.diverged_at_s, None);
    let c = rec.take().controller.expect("controller samples");
    let n = scenario.n();

    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fmpy-metro-b6");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("samples.csv");
    let mut w = std::io::BufWriter::new(std::fs::File::create(&csv).unwrap());
    let names = |s: &'static str| (1..=n).map(move |i| format!("{s}[{i}]"));
    let header: Vec<String> = std::iter::once("t".to_string())
        .chain(names("x_m"))
        .chain(names("v_m"))
        .chain(names("u"))
        .chain(names("d_hat"))
        .collect();
    writeln!(w, "{}", header.join(",")).unwrap();
    for k in 0..c.t.len() {
        let row = k * n..(k + 1) * n;
        let fields: Vec<String> = std::iter::once(c.t[k])
            .chain(c.x_m[row.clone()].iter().copied())
            .chain(c.v_m[row.clone()].iter().copied())
            .chain(c.u[row.clone()].iter().copied())
            .chain(c.d_hat[row].iter().copied())
            .map(hex)
            .collect();
        writeln!(w, "{}", fields.join(",")).unwrap();
    }
    drop(w);

    let library = std::fs::read(library()).unwrap();
    let fmu = dobc_fmu::package::archive(&text, &p, strategy, &library).unwrap();
    let fmu_path = dir.join("metro-b6.fmu");
    std::fs::write(&fmu_path, &fmu).unwrap();

    let script = workspace().join("scripts/fmpy/check_fmu.py");
    let o = Command::new(&py)
        .arg(&script)
        .arg(&fmu_path)
        .arg(&csv)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    eprintln!("{stdout}{stderr}");
    assert!(
        o.status.success(),
        "check_fmu.py failed ({}):\n{stdout}\n{stderr}",
        o.status
    );
    assert!(stdout.contains("bit for bit"), "{stdout}");
    real_part::used(
        "fmpy",
        "crates/fmu/tests/fmpy.rs: validate_fmu, FMU3Slave and simulate_fmu on the metro-b6 FMU, bit for bit",
    );
}
