//! The test side of `.ci/real-parts.sh`: a test that uses a real part (Slurm, a browser, the C
//! compiler, ...) says so in the record that `.ci/run` summarizes at its end, and a test that
//! finds its part missing skips, saying why, outside CI and fails under `CI=true`.
//!
//! One file, included by path by each such test:
//! `#[path = "<to the workspace>/.ci/real_part.rs"] mod real_part;`.
#![allow(dead_code)]

use std::io::Write as _;

/// Appends `PART<TAB>TEXT` to `$URT_REAL_PARTS` when `.ci/run` set it; nothing otherwise.
fn note(part: &str, text: &str) {
    let Some(path) = std::env::var_os("URT_REAL_PARTS") else {
        return;
    };
    let line = format!("{part}\t{}\n", text.replace(['\t', '\n'], " "));
    // One write of one short line to a file opened for appending: lines of tests running in
    // parallel do not interleave.
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
    {
        let _ = f.write_all(line.as_bytes());
    }
}

/// This test used `part`; `how` is shown in `.ci/run`'s summary.
pub fn used(part: &str, how: &str) {
    note(part, &format!("used: {how}"));
}

/// Records that `part` was missing, for a test that decides itself what to do then.
pub fn note_missing(part: &str, why: &str) {
    note(part, &format!("NOT used: {why}"));
}

/// This test cannot use `part` because of `why`. Under `CI=true` that fails the test (a
/// panic); otherwise it prints a notice to stderr (written directly, so that libtest does not
/// swallow it) and returns, and the caller skips.
pub fn missing(part: &str, why: &str) {
    note(part, &format!("NOT used: {why}"));
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("{part}: {why}; under CI=true a real part that a test needs must be there");
    }
    let _ = writeln!(std::io::stderr(), "SKIPPED ({part}): {why}");
}
