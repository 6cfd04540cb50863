//! `cargo xtask fmu`: bad input exits with 2, one line on stderr, nothing written. (The export
//! itself is tested with FMPy in crates/fmu/tests/fmpy.rs.)

mod common;
use common::*;

/// Runs `fmu` with `args` (`{out}` a fresh output path) and checks the bad-input contract.
fn rejected(args: &[&str], needle: &str) {
    let out = temp_path("fmu-out");
    let out_s = out.to_str().unwrap().to_string();
    let args: Vec<String> = std::iter::once("fmu".to_string())
        .chain(args.iter().map(|a| a.replace("{out}", &out_s)))
        .collect();
    let o = xtask().args(&args).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: stderr {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: expected {needle:?} in {err}"
    );
    assert!(stdout(&o).is_empty(), "{args:?}: stdout {}", stdout(&o));
    assert!(!out.exists(), "{args:?}: {} was created", out.display());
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
    rejected(&[paper.to_str().unwrap(), "--out", "{out}"], "controller");
}

#[test]
fn bad_paths_are_refused() {
    rejected(
        &["/nonexistent/metro.json", "--out", "{out}"],
        "/nonexistent/metro.json",
    );
    let file = write_text("fmu-not-a-dir", "x");
    let f = file.to_str().unwrap();
    let under = format!("{f}/sub");
    rejected(&[&metro(), "--out", f], "not a directory");
    rejected(&[&metro(), "--out", &under], "not a directory");
    let _ = std::fs::remove_file(&file);
}

#[test]
fn the_oracle_and_unknown_strategies_are_refused() {
    rejected(
        &[&metro(), "--out", "{out}", "--strategy", "idobc_oracle"],
        "oracle",
    );
    rejected(
        &[&metro(), "--out", "{out}", "--strategy", "pid"],
        "--strategy \"pid\"",
    );
}
