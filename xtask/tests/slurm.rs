//! A sweep on a real Slurm: a 4-shard job array submitted through scripts/slurm/submit.sh, one
//! task cancelled mid-run (scancel) and submitted again, and the merged summary.json checked
//! byte for byte against the one-machine sweep's, with every run there exactly once.
//!
//! Runs when `sbatch` is on the PATH: it (re)starts the single-node cluster of
//! scripts/slurm/local-cluster.sh when no cluster answers. When Slurm is absent or cannot be
//! started it prints "SKIPPED (slurm): …" and passes, except under `CI=true`, where it fails
//! (`.ci/run` installs and starts the cluster). Every wait has a deadline; on failure the
//! test's jobs are cancelled.

use crate::common;
use crate::real_part;
use common::*;
use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const SHARDS: usize = 4;
const SEEDS: &str = "120";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `cmd args` under coreutils `timeout`, so that nothing here can hang.
fn timed(secs: u32, cmd: &str, args: &[&str]) -> Option<Output> {
    Command::new("timeout")
        .arg("-k")
        .arg("5")
        .arg(secs.to_string())
        .arg(cmd)
        .args(args)
        .output()
        .ok()
}

fn on_path(name: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(name).is_file()))
}

fn cluster_answers() -> bool {
    timed(10, "sinfo", &["-h", "-o", "%T"]).is_some_and(|o| {
        let s = String::from_utf8_lossy(&o.stdout);
        o.status.success()
            && s.lines()
                .any(|l| l.starts_with("idle") || l.starts_with("mixed") || l.starts_with("alloc"))
    })
}

/// The state of a job (or array task "J_I"), None once Slurm has forgotten it.
fn job_state(id: &str) -> Option<String> {
    let o = timed(10, "scontrol", &["show", "job", id])?;
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    text.split_whitespace()
        .find_map(|w| w.strip_prefix("JobState="))
        .map(str::to_string)
}

const FINAL: [&str; 6] = [
    "COMPLETED",
    "FAILED",
    "CANCELLED",
    "TIMEOUT",
    "NODE_FAIL",
    "OUT_OF_MEMORY",
];

fn is_final(s: &Option<String>) -> bool {
    s.as_deref().is_none_or(|s| FINAL.contains(&s))
}

/// Cancels the jobs it holds when dropped (a failed assertion leaves nothing queued).
struct Jobs(Vec<String>);
impl Drop for Jobs {
    fn drop(&mut self) {
        if !self.0.is_empty() {
            let ids: Vec<&str> = self.0.iter().map(String::as_str).collect();
            let _ = timed(20, "scancel", &ids);
        }
    }
}

fn submit(scenario: &Path, out: &Path, extra: &[&str]) -> (String, String) {
    let script = root().join("scripts/slurm/submit.sh");
    let mut args = vec![
        scenario.to_str().unwrap(),
        "--shards",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--seeds",
        SEEDS,
    ];
    args.extend(extra);
    let o = Command::new("timeout")
        .args(["-k", "5", "60"])
        .arg(&script)
        .args(&args)
        .env("XTASK", env!("CARGO_BIN_EXE_xtask"))
        .output()
        .unwrap();
    assert!(o.status.success(), "submit.sh: {}", stderr(&o));
    let text = stdout(&o);
    let id = |what: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(what))
            .unwrap_or_else(|| panic!("no {what:?} in {text}"))
            .trim()
            .to_string()
    };
    (id("array "), id("merge "))
}

fn lines(path: &Path) -> usize {
    fs::read(path).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
}

fn wait_until(deadline: Instant, what: &str, mut done: impl FnMut() -> bool) {
    while !done() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn four_shard_array_on_slurm_merges_to_the_one_machine_summary_after_a_cancelled_task() {
    let t0 = Instant::now();
    if !on_path("sbatch") {
        return real_part::missing(
            "slurm",
            "sbatch is not on the PATH (Slurm absent; scripts/slurm/local-cluster.sh install, then start, sets up a local one)",
        );
    }
    if !cluster_answers() {
        let script = root().join("scripts/slurm/local-cluster.sh");
        let started = timed(180, script.to_str().unwrap(), &["start"]);
        if !started.as_ref().is_some_and(|o| o.status.success()) || !cluster_answers() {
            return real_part::missing(
                "slurm",
                &format!(
                    "no Slurm cluster answers and scripts/slurm/local-cluster.sh start failed: {}",
                    started.map_or("could not run it".into(), |o| stderr(&o))
                ),
            );
        }
    }
    let scenario = paper_path();
    let p = scenario.to_str().unwrap();

    // The one-machine sweep.
    let single = temp_path("slurm-single");
    let o = timed(
        300,
        env!("CARGO_BIN_EXE_xtask"),
        &[
            "sweep",
            p,
            "--seeds",
            SEEDS,
            "--threads",
            "2",
            "--out",
            single.to_str().unwrap(),
        ],
    )
    .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let total = lines(&single.join("runs.jsonl"));
    assert_eq!(total, 360);

    let out = temp_path("slurm-out");
    let deadline = Instant::now() + Duration::from_secs(240);
    let (array, merge) = submit(&scenario, &out, &[]);
    let tasks: Vec<String> = (0..SHARDS).map(|i| format!("{array}_{i}")).collect();
    let mut jobs = Jobs(vec![array.clone(), merge.clone()]);

    // Cancel the last task once it has written some of its runs (mid-run).
    let victim = &tasks[SHARDS - 1];
    let victim_runs = out.join(format!("shards/{}/runs.jsonl", SHARDS - 1));
    wait_until(deadline, "the last task to start writing", || {
        lines(&victim_runs) >= 3 || is_final(&job_state(victim))
    });
    assert!(
        !is_final(&job_state(victim)),
        "task {victim} finished before it could be cancelled"
    );
    let o = timed(20, "scancel", &[victim]).unwrap();
    assert!(o.status.success(), "scancel: {}", stderr(&o));
    wait_until(deadline, "the array and the merge to end", || {
        tasks.iter().all(|t| is_final(&job_state(t))) && is_final(&job_state(&merge))
    });
    let done = lines(&victim_runs);
    assert!(
        done < total / SHARDS,
        "the cancelled shard has all its runs: {done}"
    );
    assert!(
        !out.join("summary.json").exists(),
        "merged although a shard was cancelled"
    );
    assert_ne!(
        job_state(&merge).as_deref(),
        Some("COMPLETED"),
        "the merge ran after a cancelled task"
    );

    // Submit the cancelled task again (and a merge after it): it resumes.
    let (array2, merge2) = submit(&scenario, &out, &["--only", &(SHARDS - 1).to_string()]);
    jobs.0.extend([array2.clone(), merge2.clone()]);
    wait_until(deadline, "the resubmitted task and its merge", || {
        is_final(&job_state(&merge2))
    });
    let log =
        |name: &str| fs::read_to_string(out.join("shards/logs").join(name)).unwrap_or_default();
    assert_eq!(
        job_state(&merge2).as_deref(),
        Some("COMPLETED"),
        "merge: {}\ntask: {}",
        log("merge.out"),
        log(&format!("shard-{}.out", SHARDS - 1))
    );
    jobs.0.clear();
    let task_log = log(&format!("shard-{}.out", SHARDS - 1));
    let resumed: Vec<u64> = task_log
        .lines()
        .filter_map(|l| {
            l.split_once(" runs (")?
                .1
                .split_once(" resumed")?
                .0
                .parse()
                .ok()
        })
        .collect();
    // Its log (appended) ends with the resumed run: it found exactly the runs it had written.
    assert_eq!(
        resumed.last().map(|&r| r as usize),
        Some(done),
        "the resubmitted task did not resume from its {done} runs: {task_log}"
    );

    // Nothing lost or doubled; the summary is the one-machine sweep's, byte for byte.
    let text = fs::read_to_string(out.join("runs.jsonl")).unwrap();
    let indices: Vec<u64> = text
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["index"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert_eq!(indices.len(), total);
    assert_eq!(indices.iter().collect::<BTreeSet<_>>().len(), total);
    for i in 0..SHARDS {
        let shard = out.join(format!("shards/{i}/runs.jsonl"));
        assert_eq!(lines(&shard), total / SHARDS, "shard {i}");
    }
    assert!(
        fs::read(out.join("summary.json")).unwrap()
            == fs::read(single.join("summary.json")).unwrap(),
        "the merged summary.json differs from the one-machine sweep's"
    );
    println!(
        "slurm: array {array} (task {victim} cancelled after {done} runs), resubmitted as {array2}, merged by {merge2}: summary identical"
    );
    real_part::used(
        "slurm",
        &format!(
            "xtask/tests/slurm.rs, a {SHARDS}-task array (one task cancelled and resubmitted) merged to the one-machine summary, {:.0} s",
            t0.elapsed().as_secs_f64()
        ),
    );
    let _ = fs::remove_dir_all(&out);
    let _ = fs::remove_dir_all(&single);
}
