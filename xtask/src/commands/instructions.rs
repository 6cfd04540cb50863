//! `cargo xtask bench --instructions`: the callgrind suite `benches/benches/instructions.rs`
//! (gungraun), its history `bench/history.jsonl` and the gate on it
//! (docs/performance.md#instruction-counts).
//!
//! The suite runs once per instruction set (`URT_ISA`, see [`isas`]); each run gives one
//! instruction count per bench. `--record` appends one [`Entry`] per instruction set to the
//! history; `--check` fails when a bench counts more than [`MAX_INCREASE`] over the history's
//! last entry of the same instruction set. The counts of the last run are kept in
//! `<target>/bench/instructions.json`, so that the summary shows them beside criterion's medians
//! whichever of the two ran last.

use crate::error::CliError;
use serde::{Deserialize, Serialize};
use sim_runner::isa::Isa;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// The gate: a count more than 3 % over the last recorded one fails `--check`.
pub const MAX_INCREASE_PERCENT: u64 = 3;

/// [`MAX_INCREASE_PERCENT`] as a fraction.
pub const MAX_INCREASE: f64 = MAX_INCREASE_PERCENT as f64 / 100.0;

/// The gungraun version of `benches/Cargo.toml`; its runner must be the same.
pub const GUNGRAUN: &str = "0.20.1";

/// Counts per bench id (`group::function::case`, e.g. `paper::continuous::tdobc`).
pub type Counts = BTreeMap<String, u64>;

/// One run of the suite on one instruction set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IsaRun {
    /// The instruction set every dispatch was forced to (`URT_ISA`).
    pub isa: String,
    /// Instructions per bench.
    pub counts: Counts,
}

/// One line of `bench/history.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// The commit measured (`git rev-parse HEAD`).
    pub commit: String,
    /// Whether tracked files differed from that commit (besides the history itself).
    pub dirty: bool,
    /// When it was recorded, UTC, `YYYY-MM-DDTHH:MM:SSZ`.
    pub date: String,
    /// Cores and CPU model.
    pub machine: String,
    /// `valgrind --version`.
    pub valgrind: String,
    /// The instruction set of every dispatch (`URT_ISA`).
    pub isa: String,
    /// Why this entry was recorded (`--note`), if said.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Instructions per bench.
    pub counts: Counts,
}

/// The instruction sets the suite runs on, as (name, value of `URT_ISA` to set): the one
/// `URT_ISA` names when it is set, else every one this CPU runs, lowest first.
pub fn isas() -> Vec<(String, Option<String>)> {
    let forced = std::env::var(sim_runner::isa::VAR)
        .ok()
        .filter(|v| !v.is_empty());
    let list: Vec<Isa> = match forced {
        // Checked at start-up (main), so it parses and this CPU runs it.
        Some(_) => Isa::current().into_iter().collect(),
        None => Isa::ALL.into_iter().filter(|i| i.supported()).collect(),
    };
    list.into_iter()
        .map(|i| (i.as_str().to_string(), Some(i.as_str().to_string())))
        .collect()
}

fn output_of(cmd: &str, args: &[&str]) -> Option<String> {
    let o = Command::new(cmd).args(args).output().ok()?;
    o.status
        .success()
        .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// Checks that valgrind and the runner of the right version are there.
pub fn tools() -> Result<String, CliError> {
    let hint = "install both with scripts/bench/install-gungraun.sh";
    let valgrind = output_of("valgrind", &["--version"]).ok_or_else(|| {
        CliError::Failure(format!(
            "valgrind is not installed (or does not run); {hint}"
        ))
    })?;
    let runner = std::env::var("GUNGRAUN_RUNNER").unwrap_or_else(|_| "gungraun-runner".into());
    match output_of(&runner, &["--version"]) {
        Some(v) if v.split_whitespace().last() == Some(GUNGRAUN) => Ok(valgrind),
        Some(v) => Err(CliError::Failure(format!(
            "{runner} is {v:?}, the suite needs gungraun-runner {GUNGRAUN}; {hint}"
        ))),
        None => Err(CliError::Failure(format!(
            "{runner} is not installed (or does not run); {hint}"
        ))),
    }
}

/// `cargo bench --workspace --bench instructions` plus `extra`, run from the workspace root.
fn cargo_bench(extra: &[&str]) -> Command {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(crate::paths::workspace_root())
        // --workspace: features resolved as for `cargo test --workspace` (`-p urt-benches`
        // resolves others, which rebuilds the dependencies).
        .args(["bench", "--workspace", "--bench", "instructions"])
        .args(extra);
    cmd
}

/// Builds the suite once (`--no-run`), so that the runs of [`run_suite`], which may go at the
/// same time, find it built and do not wait for each other's build.
pub fn build_suite() -> Result<(), CliError> {
    let status = cargo_bench(&["--no-run"])
        .status()
        .map_err(|e| CliError::Failure(format!("cannot run cargo bench: {e}")))?;
    if !status.success() {
        return Err(CliError::Failure(format!(
            "building the instruction-count suite failed ({status})"
        )));
    }
    Ok(())
}

/// Runs the suite with `URT_ISA` set to `isa` (or left alone for None) and returns its counts.
/// Its output files go under `home` (`GUNGRAUN_HOME`): runs that go at the same time need one
/// each, since gungraun renames and removes a bench's previous files by its name alone, and two
/// instruction sets writing into one tree at once failed on each other's files now and then.
pub fn run_suite(isa: Option<&str>, home: &Path) -> Result<Counts, CliError> {
    let mut cmd = cargo_bench(&["--"]);
    cmd
        // Counts do not depend on the load, so the benches may share the cores.
        .args(["--output-format=json", "--parallel=auto"])
        .env("GUNGRAUN_HOME", home)
        .stderr(std::process::Stdio::inherit());
    match isa {
        Some(v) => cmd.env("URT_ISA", v),
        None => cmd.env_remove("URT_ISA"),
    };
    let out = cmd
        .output()
        .map_err(|e| CliError::Failure(format!("cannot run cargo bench: {e}")))?;
    if !out.status.success() {
        return Err(CliError::Failure(format!(
            "the instruction-count suite failed ({})",
            out.status
        )));
    }
    parse(&String::from_utf8_lossy(&out.stdout))
}

/// The counts in gungraun's JSON output: one summary object per line, its callgrind total
/// `Ir` (instructions executed).
pub fn parse(stdout: &str) -> Result<Counts, CliError> {
    let mut counts = Counts::new();
    for line in stdout.lines().filter(|l| l.trim_start().starts_with('{')) {
        let v: serde_json::Value = serde_json::from_str(line)
            .map_err(|e| CliError::Failure(format!("gungraun output: {e}: {line}")))?;
        let path = v["module_path"].as_str().unwrap_or_default();
        let path = path.split_once("::").map_or(path, |(_, rest)| rest);
        let id = match v["id"].as_str() {
            Some(case) => format!("{path}::{case}"),
            None => path.to_string(),
        };
        let ir = v["profiles"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|p| p["tool"] == "Callgrind")
            .and_then(|p| instructions(&p["data"]["total"]["metrics"]))
            .ok_or_else(|| CliError::Failure(format!("gungraun output: no Ir for {id}")))?;
        counts.insert(id, ir);
    }
    if counts.is_empty() {
        return Err(CliError::Failure(
            "the instruction-count suite printed no result".into(),
        ));
    }
    Ok(counts)
}

/// The new `Ir` (instructions executed) of callgrind's total metrics,
/// `{"Ir": {"values": {"new": n, ...}}, ...}`.
fn instructions(metrics: &serde_json::Value) -> Option<u64> {
    metrics["Ir"]["values"]["new"].as_u64()
}

/// `bench/history.jsonl`, oldest first; a bad line is an input error naming it.
pub fn read_history(path: &Path) -> Result<Vec<Entry>, CliError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(crate::error::io_failure(path, e)),
    };
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| {
                CliError::Input(format!(
                    "{} line {}: {e} (expected one JSON object per line: commit, dirty, date, \
                     machine, valgrind, isa, counts)",
                    path.display(),
                    i + 1
                ))
            })
        })
        .collect()
}

/// The history's last entry of instruction set `isa`.
pub fn last_of<'a>(history: &'a [Entry], isa: &str) -> Option<&'a Entry> {
    history.iter().rev().find(|e| e.isa == isa)
}

/// The history's first entry of instruction set `isa`: issue 19's reference (each bench at most
/// 1.03 × its count there), shown beside the gate's comparison.
pub fn first_of<'a>(history: &'a [Entry], isa: &str) -> Option<&'a Entry> {
    history.iter().find(|e| e.isa == isa)
}

/// One bench against the last recorded count of its instruction set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InstructionRow {
    /// Bench id.
    pub id: String,
    /// Instruction set.
    pub isa: String,
    /// Instructions of this run.
    pub instructions: u64,
    /// The history's last count of this bench and instruction set.
    pub recorded: Option<u64>,
    /// `instructions / recorded − 1`.
    pub change: Option<f64>,
    /// The count of this bench in the history's first entry of this instruction set.
    pub first: Option<u64>,
    /// `instructions / first − 1`.
    pub change_first: Option<f64>,
}

/// The rows of `runs` against the history.
pub fn rows(runs: &[IsaRun], history: &[Entry]) -> Vec<InstructionRow> {
    let mut rows = Vec::new();
    for run in runs {
        let last = last_of(history, &run.isa);
        let first_entry = first_of(history, &run.isa);
        for (id, &n) in &run.counts {
            let recorded = last.and_then(|e| e.counts.get(id).copied());
            let first = first_entry.and_then(|e| e.counts.get(id).copied());
            rows.push(InstructionRow {
                id: id.clone(),
                isa: run.isa.clone(),
                instructions: n,
                recorded,
                change: recorded.map(|r| n as f64 / r as f64 - 1.0),
                first,
                change_first: first.map(|r| n as f64 / r as f64 - 1.0),
            });
        }
    }
    rows
}

/// What `--check` rejects: a count more than [`MAX_INCREASE`] over the last recorded one, and a
/// recorded bench the run lacks. A bench or instruction set not yet recorded passes.
pub fn regressions(runs: &[IsaRun], history: &[Entry]) -> Vec<String> {
    let mut bad = Vec::new();
    for r in rows(runs, history) {
        // In integers, so that exactly +3 % passes: n / rec > 1.03 ⇔ 100·n > 103·rec.
        if let (Some(c), Some(rec)) = (r.change, r.recorded)
            && u128::from(r.instructions) * 100
                > u128::from(rec) * (100 + u128::from(MAX_INCREASE_PERCENT))
        {
            bad.push(format!(
                "{} [{}]: {} instructions, {:+.2} % over the recorded {}",
                r.id,
                r.isa,
                r.instructions,
                100.0 * c,
                rec
            ));
        }
    }
    for run in runs {
        if let Some(last) = last_of(history, &run.isa) {
            for id in last
                .counts
                .keys()
                .filter(|id| !run.counts.contains_key(*id))
            {
                bad.push(format!(
                    "{id} [{}]: recorded in the history, missing from this run",
                    run.isa
                ));
            }
        }
    }
    bad
}

/// The Markdown table of the counts.
pub fn markdown(rows: &[InstructionRow], history: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "## Instruction counts (callgrind)\n\nChange against the last entry of `{history}` for \
         the same instruction set; `--check` fails above +{:.0} %. The last column: against \
         that instruction set's first entry.\n",
        100.0 * MAX_INCREASE
    );
    let _ = writeln!(
        out,
        "| bench | ISA | instructions | recorded | change | first entry | change |"
    );
    let _ = writeln!(out, "|---|---|---:|---:|---:|---:|---:|");
    let count = |n: Option<u64>| n.map_or_else(|| "–".into(), |n| n.to_string());
    let change = |c: Option<f64>| c.map_or_else(|| "–".into(), |c| format!("{:+.2} %", 100.0 * c));
    for r in rows {
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} | {} | {} |",
            r.id,
            r.isa,
            r.instructions,
            count(r.recorded),
            change(r.change),
            count(r.first),
            change(r.change_first)
        );
    }
    out
}

/// Now, UTC, as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc(secs)
}

/// Seconds since the Unix epoch as `YYYY-MM-DDTHH:MM:SSZ` (the proleptic Gregorian calendar).
pub fn utc(secs: u64) -> String {
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Days to civil date (H. Hinnant's algorithm), from 0000-03-01.
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// (HEAD, whether tracked files other than `history` differ from it).
pub fn commit(history: &Path) -> Result<(String, bool), CliError> {
    let root = crate::paths::workspace_root();
    let head = output_of("git", &["-C", &root.to_string_lossy(), "rev-parse", "HEAD"]).ok_or_else(
        || CliError::Failure("--record needs a git checkout (git rev-parse HEAD)".into()),
    )?;
    let status = output_of(
        "git",
        &[
            "-C",
            &root.to_string_lossy(),
            "status",
            "--porcelain",
            "--untracked-files=no",
        ],
    )
    .unwrap_or_default();
    let rel = history
        .strip_prefix(&root)
        .unwrap_or(history)
        .to_string_lossy()
        .to_string();
    let dirty = status
        .lines()
        .any(|l| l.get(3..).is_some_and(|p| p.trim() != rel));
    Ok((head, dirty))
}

/// Appends `entries` to the history file, one line each.
pub fn append(path: &Path, entries: &[Entry]) -> Result<(), CliError> {
    use std::io::Write as _;
    let mut text = String::new();
    for e in entries {
        let line = serde_json::to_string(e)
            .map_err(|err| CliError::Failure(format!("history entry: {err}")))?;
        text.push_str(&line);
        text.push('\n');
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| crate::error::io_failure(dir, e))?;
    }
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| crate::error::io_failure(path, e))?;
    f.write_all(text.as_bytes())
        .map_err(|e| crate::error::io_failure(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(isa: &str, counts: &[(&str, u64)]) -> Entry {
        Entry {
            commit: "abc".into(),
            dirty: false,
            date: utc(0),
            machine: "m".into(),
            valgrind: "valgrind-3.19.0".into(),
            isa: isa.into(),
            note: None,
            counts: counts.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        }
    }

    fn run(isa: &str, counts: &[(&str, u64)]) -> IsaRun {
        IsaRun {
            isa: isa.into(),
            counts: counts.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        }
    }

    #[test]
    fn dates_are_utc_civil() {
        assert_eq!(utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc(1_798_761_599), "2026-12-31T23:59:59Z");
    }

    #[test]
    fn the_gate_compares_with_the_last_entry_of_the_same_isa() {
        let history = [
            entry("avx2", &[("a", 100), ("b", 100)]),
            entry("scalar", &[("a", 200)]),
            entry("avx2", &[("a", 1000), ("b", 1000)]),
        ];
        // +3 % exactly passes, above fails; the scalar entry is not the avx2 one's reference.
        assert!(regressions(&[run("avx2", &[("a", 1030), ("b", 900)])], &history).is_empty());
        let bad = regressions(&[run("avx2", &[("a", 1031), ("b", 1000)])], &history);
        assert_eq!(bad.len(), 1, "{bad:?}");
        assert!(
            bad[0].starts_with("a [avx2]: 1031 instructions, +3.10 %"),
            "{bad:?}"
        );
        assert_eq!(
            regressions(&[run("scalar", &[("a", 207)])], &history).len(),
            1
        );
        // A recorded bench missing from the run fails; a new bench or ISA passes.
        let bad = regressions(&[run("avx2", &[("a", 1000), ("c", 5)])], &history);
        assert_eq!(
            bad,
            ["b [avx2]: recorded in the history, missing from this run"]
        );
        assert!(regressions(&[run("other", &[("a", 9)])], &history).is_empty());
    }

    #[test]
    fn rows_show_the_last_and_the_first_entry_of_the_same_isa() {
        let history = [
            entry("avx2", &[("a", 100)]),
            entry("scalar", &[("a", 400)]),
            entry("avx2", &[("a", 200), ("b", 10)]),
        ];
        let rows = rows(
            &[
                run("avx2", &[("a", 206), ("b", 10)]),
                run("scalar", &[("a", 404)]),
            ],
            &history,
        );
        let a = &rows[0];
        assert_eq!((a.recorded, a.first), (Some(200), Some(100)), "{a:?}");
        assert!(
            (a.change.unwrap() - 0.03).abs() < 1e-12
                && (a.change_first.unwrap() - 1.06).abs() < 1e-12
        );
        // A bench added after the first entry has no first count.
        assert_eq!((rows[1].recorded, rows[1].first), (Some(10), None));
        let s = &rows[2];
        assert_eq!(
            (s.isa.as_str(), s.recorded, s.first),
            ("scalar", Some(400), Some(400))
        );
    }

    #[test]
    fn gungraun_json_lines_give_the_total_ir() {
        // Abridged from gungraun 0.20.1's `--output-format=json`.
        let line = r#"{"module_path":"instructions::paper::continuous","id":"tdobc","profiles":[{"data":{"parts":[],"total":{"metrics":{"Dr":{"values":{"new":5}},"Ir":{"values":{"new":195963884}}},"regressions":[]}},"tool":"Callgrind"}]}"#;
        let old = r#"{"module_path":"instructions::synthesis::min_gain","id":"n12","profiles":[{"data":{"parts":[],"total":{"metrics":{"Ir":{"values":{"new":7,"old":6}}},"regressions":[]}},"tool":"Callgrind"}]}"#;
        let c = parse(&format!("noise\n{line}\n{old}\n")).unwrap();
        assert_eq!(c["paper::continuous::tdobc"], 195_963_884);
        assert_eq!(c["synthesis::min_gain::n12"], 7);
        assert!(parse("nothing").is_err());
    }

    #[test]
    fn a_bad_history_line_is_an_input_error_naming_it() {
        let p = std::env::temp_dir().join(format!("urt-history-{}.jsonl", std::process::id()));
        let good = serde_json::to_string(&entry("avx2", &[("a", 1)])).unwrap();
        std::fs::write(&p, format!("{good}\n{{\"commit\": 1}}\n")).unwrap();
        let e = read_history(&p).unwrap_err();
        let _ = std::fs::remove_file(&p);
        assert!(
            matches!(&e, CliError::Input(m) if m.contains("line 2")),
            "{e:?}"
        );
    }
}
