//! The four targets: how each is built (one cargo build) and run (QEMU or node), and what its
//! report lines say.

use super::toolchain::Toolchain;
use std::collections::BTreeMap;
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How a target's programs run.
#[derive(Debug, Clone, Copy)]
pub enum Runner {
    /// `qemu-system-*` with semihosting and `-icount`.
    Qemu {
        /// The emulator.
        program: &'static str,
        /// Machine and firmware options.
        machine: &'static [&'static str],
        /// `-icount shift=` (virtual time per instruction; the counts do not depend on it).
        shift: u8,
    },
    /// `node run.mjs MODULE`.
    Node,
}

impl Runner {
    /// The program the runner needs.
    pub fn program(&self) -> &'static str {
        match self {
            Runner::Qemu { program, .. } => program,
            Runner::Node => "node",
        }
    }
}

/// One target of `cargo xtask embedded`.
#[derive(Debug, Clone, Copy)]
pub struct Target {
    /// The name in reports (`cortex-m4f`, …).
    pub name: &'static str,
    /// The Rust target triple.
    pub triple: &'static str,
    /// rustc flags of its build.
    pub rustflags: &'static [&'static str],
    /// How its programs run.
    pub runner: Runner,
}

const ARM_LINK: &[&str] = &["-C", "link-arg=-Tlink.x"];

/// Every target, in report order.
pub const TARGETS: [Target; 4] = [
    Target {
        name: "cortex-m4f",
        triple: "thumbv7em-none-eabihf",
        rustflags: ARM_LINK,
        runner: Runner::Qemu {
            program: "qemu-system-arm",
            machine: &["-machine", "mps2-an386"],
            shift: 6,
        },
    },
    Target {
        name: "cortex-m7",
        triple: "thumbv7em-none-eabihf",
        rustflags: &["-C", "link-arg=-Tlink.x", "-C", "target-cpu=cortex-m7"],
        runner: Runner::Qemu {
            program: "qemu-system-arm",
            machine: &["-machine", "mps2-an500"],
            shift: 6,
        },
    },
    Target {
        name: "riscv32imac",
        triple: "riscv32imac-unknown-none-elf",
        rustflags: &["-C", "link-arg=-Tmemory.x", "-C", "link-arg=-Tlink.x"],
        runner: Runner::Qemu {
            program: "qemu-system-riscv32",
            machine: &["-machine", "virt", "-bios", "none"],
            shift: 0,
        },
    },
    Target {
        name: "wasm32",
        triple: "wasm32-unknown-unknown",
        rustflags: &[],
        runner: Runner::Node,
    },
];

/// The no-print images (examples/firmware/images): (binary, strategy, m, float).
pub const IMAGES: [(&str, &str, usize, &str); 12] = [
    ("img-tdobc-m1", "tdobc", 1, "f64"),
    ("img-causal-m1", "causal", 1, "f64"),
    ("img-robust-m1", "robust", 1, "f64"),
    ("img-tdobc-m4", "tdobc", 4, "f64"),
    ("img-causal-m4", "causal", 4, "f64"),
    ("img-robust-m4", "robust", 4, "f64"),
    ("img-tdobc-m1-f32", "tdobc", 1, "f32"),
    ("img-causal-m1-f32", "causal", 1, "f32"),
    ("img-robust-m1-f32", "robust", 1, "f32"),
    ("img-tdobc-m4-f32", "tdobc", 4, "f32"),
    ("img-causal-m4-f32", "causal", 4, "f32"),
    ("img-robust-m4-f32", "robust", 4, "f32"),
];

/// Bytes of stack per unit of an image's exit status (examples/firmware/images).
pub const STACK_UNIT: u64 = 64;

/// The firmware workspace.
pub fn firmware_dir() -> PathBuf {
    crate::paths::workspace_root()
        .join("examples")
        .join("firmware")
}

impl Target {
    fn is_wasm(&self) -> bool {
        matches!(self.runner, Runner::Node)
    }

    /// Its build directory under `base` (one per target: their flags differ).
    pub fn target_dir(&self, base: &Path) -> PathBuf {
        base.join(self.name)
    }

    /// Where its build leaves its programs.
    pub fn out_dir(&self, base: &Path) -> PathBuf {
        self.target_dir(base).join(self.triple).join("release")
    }

    /// The program that prints the rows: the bench firmware, or the wasm module.
    pub fn bench_program(&self, base: &Path) -> PathBuf {
        if self.is_wasm() {
            self.out_dir(base).join("dobc_fw_wasm.wasm")
        } else {
            self.out_dir(base).join("dobc-fw-bench")
        }
    }

    /// Builds the target's programs (one cargo build); the error holds cargo's last lines.
    pub fn build(&self, tc: &Toolchain, base: &Path) -> Result<(), String> {
        let mut cmd = Command::new(&tc.cargo);
        cmd.current_dir(firmware_dir())
            .args(["build", "--release", "--locked", "--target", self.triple])
            .arg("--target-dir")
            .arg(self.target_dir(base))
            .args(&tc.args);
        if self.is_wasm() {
            cmd.args(["-p", "dobc-fw-wasm"]);
        } else {
            cmd.args(["-p", "dobc-fw-bench", "-p", "dobc-fw-images"]);
        }
        for (k, v) in &tc.env {
            cmd.env(k, v);
        }
        cmd.env("CARGO_ENCODED_RUSTFLAGS", self.rustflags.join("\x1f"))
            .env_remove("RUSTFLAGS")
            .env_remove("CARGO_TARGET_DIR")
            .env_remove("CARGO_BUILD_TARGET");
        let out = cmd
            .output()
            .map_err(|e| format!("cannot run {}: {e}", tc.cargo.to_string_lossy()))?;
        if out.status.success() {
            return Ok(());
        }
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(25).collect();
        Err(format!(
            "cargo build for {} failed ({}):\n{}",
            self.name,
            out.status,
            tail.into_iter().rev().collect::<Vec<_>>().join("\n")
        ))
    }

    /// Runs `program` (an image or the bench firmware) and returns its exit status and stdout.
    pub fn run(&self, program: &Path, timeout: Duration) -> Result<(i32, String), String> {
        let mut cmd = match self.runner {
            Runner::Qemu {
                program: qemu,
                machine,
                shift,
            } => {
                let mut c = Command::new(qemu);
                c.args(machine)
                    .args(["-nographic", "-monitor", "none", "-serial", "none"])
                    .args(["-semihosting-config", "enable=on,target=native"])
                    .arg("-icount")
                    .arg(format!("shift={shift}"))
                    .arg("-kernel")
                    .arg(program);
                c
            }
            Runner::Node => {
                let mut c = Command::new("node");
                c.arg(firmware_dir().join("wasm").join("run.mjs"))
                    .arg(program);
                c
            }
        };
        let what = format!("{} {}", self.runner.program(), program.display());
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("cannot start {what}: {e}"))?;
        let mut stdout = child.stdout.take().expect("piped");
        let reader = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = stdout.read_to_string(&mut s);
            s
        });
        let t0 = Instant::now();
        let status = loop {
            match child.try_wait() {
                Ok(Some(s)) => break s,
                Ok(None) if t0.elapsed() > timeout => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Err(format!("{what}: no end after {} s", timeout.as_secs()));
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(20)),
                Err(e) => return Err(format!("{what}: {e}")),
            }
        };
        let text = reader.join().unwrap_or_default();
        let mut stderr = String::new();
        if let Some(mut e) = child.stderr.take() {
            let _ = e.read_to_string(&mut stderr);
        }
        match status.code() {
            Some(code) => Ok((code, text)),
            None => Err(format!("{what}: killed by a signal; {}", stderr.trim())),
        }
    }
}

/// One `row …` line of a report.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Channels.
    pub m: usize,
    /// `tdobc`, `causal` or `robust`.
    pub strategy: String,
    /// `f64` or `f32`.
    pub float: String,
    /// The hash of every estimate.
    pub hash: u64,
    /// The bits of the last estimate.
    pub d_hat: Vec<u64>,
    /// The bits of the settled error.
    pub settled_err: u64,
    /// The bits of `max |d̂_f32 − d̂_f64| / max |d|` over the run (`f32` rows; 0 for `f64`).
    pub rel_err: u64,
    /// Guest instructions per step: mean, min, max (bare-metal targets).
    pub insns: Option<[u64; 3]>,
    /// Stack of one step call, bytes (bare-metal targets).
    pub stack: Option<u64>,
    /// `size_of` the observer.
    pub observer: Option<u64>,
}

fn hex(s: &str) -> Result<u64, String> {
    u64::from_str_radix(s, 16).map_err(|_| format!("{s:?} is not a 64-bit hexadecimal word"))
}

fn int(s: &str) -> Result<u64, String> {
    s.parse().map_err(|_| format!("{s:?} is not an integer"))
}

impl Row {
    /// Parses the text after `row `.
    pub fn parse(line: &str) -> Result<Row, String> {
        let kv: BTreeMap<&str, &str> = line
            .split_whitespace()
            .filter_map(|w| w.split_once('='))
            .collect();
        let get = |k: &str| {
            kv.get(k)
                .copied()
                .ok_or_else(|| format!("no {k}= in {line:?}"))
        };
        let opt_int = |k: &str| kv.get(k).map(|v| int(v)).transpose();
        let insns = match (
            opt_int("insns_mean")?,
            opt_int("insns_min")?,
            opt_int("insns_max")?,
        ) {
            (Some(a), Some(b), Some(c)) => Some([a, b, c]),
            _ => None,
        };
        Ok(Row {
            m: int(get("m")?)? as usize,
            strategy: get("strategy")?.to_string(),
            float: get("float")?.to_string(),
            hash: hex(get("hash")?)?,
            d_hat: get("d_hat")?
                .split(',')
                .map(hex)
                .collect::<Result<_, _>>()?,
            settled_err: hex(get("settled_err")?)?,
            rel_err: hex(get("rel_err")?)?,
            insns,
            stack: opt_int("stack")?,
            observer: opt_int("observer")?,
        })
    }
}

/// The rows and the `core …` line of a report.
pub fn parse_report(text: &str) -> Result<(String, Vec<Row>), String> {
    let mut core = String::new();
    let mut rows = Vec::new();
    for line in text.lines() {
        if let Some(r) = line.strip_prefix("row ") {
            rows.push(Row::parse(r)?);
        } else if let Some(c) = line.strip_prefix("core ") {
            core = c.to_string();
        } else if let Some(e) = line.strip_prefix("error") {
            return Err(format!("the target reported: error{e}"));
        }
    }
    Ok((core, rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_row() {
        let r = Row::parse(
            "m=4 strategy=causal float=f64 hash=139ad18eb1228f20 d_hat=bfd3313069a7bcbe,3feccca82c55033d \
             settled_err=3f27443a4a5f8000 rel_err=3ea60d6549955555 insns_mean=51738 insns_min=49327 insns_max=53085 stack=996 observer=1528",
        )
        .unwrap();
        assert_eq!(r.m, 4);
        assert_eq!(r.hash, 0x139ad18eb1228f20);
        assert_eq!(r.d_hat, vec![0xbfd3313069a7bcbe, 0x3feccca82c55033d]);
        assert_eq!(
            f64::from_bits(r.rel_err),
            f64::from_bits(0x3ea60d6549955555)
        );
        assert_eq!(r.insns, Some([51738, 49327, 53085]));
        assert_eq!((r.stack, r.observer), (Some(996), Some(1528)));
        let wasm = Row::parse("m=1 strategy=tdobc float=f64 hash=1 d_hat=2 settled_err=3 rel_err=0 observer=440 wall_ns_per_row=9").unwrap();
        assert_eq!((wasm.insns, wasm.stack), (None, None));
        assert!(
            Row::parse("m=1 strategy=tdobc float=f64 hash=zz d_hat=2 settled_err=3 rel_err=0")
                .is_err()
        );
        assert!(Row::parse("m=1 strategy=tdobc").is_err());
    }
}
