//! Helpers shared by the CLI tests: the xtask binary, temporary directories, scenario variants.
#![allow(dead_code)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The xtask binary under test.
pub fn xtask() -> Command {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
}

/// Runs xtask with `args`.
pub fn run(args: &[&str]) -> Output {
    xtask().args(args).output().expect("spawn xtask")
}

/// A unique, not yet existing path under the system temp dir.
pub fn temp_path(tag: &str) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let p = std::env::temp_dir().join(format!(
        "urt-xtask-test-{}-{}-{tag}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&p);
    let _ = std::fs::remove_file(&p);
    p
}

/// `scenarios/paper.json` of the workspace.
pub fn paper_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper.json")
}

/// The paper scenario as JSON.
pub fn paper() -> Value {
    serde_json::from_str(&std::fs::read_to_string(paper_path()).unwrap()).unwrap()
}

/// Writes `text` to a fresh temp file and returns its path.
pub fn write_text(tag: &str, text: &str) -> PathBuf {
    let p = temp_path(&format!("{tag}.json"));
    std::fs::write(&p, text).unwrap();
    p
}

/// The paper scenario changed by `f`, written to a temp file.
pub fn scenario_with(tag: &str, f: impl FnOnce(&mut Value)) -> PathBuf {
    let mut s = paper();
    f(&mut s);
    write_text(tag, &serde_json::to_string_pretty(&s).unwrap())
}

/// The paper case at dt = 5 ms: the same dynamics, 5× cheaper runs for sweep tests.
pub fn fast_paper(tag: &str) -> PathBuf {
    scenario_with(tag, |s| s["sim"]["dt_s"] = 0.005.into())
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs xtask with `args` (every `{out}` replaced by a fresh output path) and checks the
/// bad-input contract: exit 2, one line on stderr starting `error: ` and containing `needle`,
/// nothing on stdout, the output path not created.
pub fn rejected(args: &[&str], needle: &str) {
    let out = temp_path("out");
    let out_s = out.to_str().unwrap().to_string();
    let args: Vec<String> = args.iter().map(|a| a.replace("{out}", &out_s)).collect();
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
