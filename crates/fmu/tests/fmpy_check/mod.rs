//! The FMPy check of an exported controller against the project's run, shared by
//! `crates/fmu/tests/fmpy.rs` and `xtask/tests/fmu.rs` (included by path): the venv's Python,
//! the recorded run written as `scripts/fmpy/check_fmu.py` reads it, and the script's verdict.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use sim_runner::{Prepared, RunSpec, StrategyKind, TraceRecorder};

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|d| d.join("scripts/fmpy/check_fmu.py").is_file())
        .expect("the workspace root above CARGO_MANIFEST_DIR")
        .to_path_buf()
}

/// The venv's Python (`scripts/fmpy/setup.sh`: target/fmpy-venv, or $FMPY_VENV), or why there
/// is none.
pub fn python() -> Result<PathBuf, String> {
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

/// Runs `p` with `strategy`, recording the controller at every sample, and writes the samples
/// to `csv` (one row per sample: t, x_m[i], v_m[i], u[i], d_hat[i], each as the 16 hex digits
/// of its bits).
pub fn write_run(p: &Prepared, strategy: StrategyKind, csv: &Path) {
    let mut rec = TraceRecorder::new(usize::MAX).with_controller_samples();
    let out = p.run(&RunSpec::new(strategy), Some(&mut rec));
    assert_eq!(out.diverged_at_s, None);
    let c = rec.take().controller.expect("controller samples");
    let n = p.scenario().n();
    let mut w = std::io::BufWriter::new(std::fs::File::create(csv).unwrap());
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
    w.flush().unwrap();
}

/// `scripts/fmpy/check_fmu.py FMU CSV` with `py`: panics unless every check holds; returns its
/// report.
pub fn check(py: &Path, fmu: &Path, csv: &Path) -> String {
    let script = workspace().join("scripts/fmpy/check_fmu.py");
    let o = Command::new(py)
        .arg(&script)
        .arg(fmu)
        .arg(csv)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&o.stderr);
    eprintln!("{stdout}{stderr}");
    assert!(
        o.status.success(),
        "check_fmu.py {} failed ({}):\n{stdout}\n{stderr}",
        fmu.display(),
        o.status
    );
    assert!(stdout.contains("bit for bit"), "{stdout}");
    stdout
}
