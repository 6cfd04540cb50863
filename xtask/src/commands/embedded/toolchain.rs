//! Which Rust builds the firmware, and the other programs the targets need.
//!
//! Two routes, as scripts/embedded/install.sh installs them:
//! - `rustup`: the toolchain on the PATH with rustup's prebuilt standard libraries for the
//!   three targets (`rustup target add`);
//! - `debian`: Debian's Rust for the browsers (`/usr/bin/rustc`, `/usr/bin/cargo` from
//!   rustc-web, cargo-web) with its library source (rust-web-src): `core` is built for each
//!   target with `-Zbuild-std=core` (`RUSTC_BOOTSTRAP=1`), so nothing but Debian's archive is
//!   needed.

use crate::error::CliError;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The route asked for on the command line.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum RouteChoice {
    /// rustup's targets when they are installed, else Debian's Rust.
    Auto,
    /// rustup's prebuilt targets.
    Rustup,
    /// Debian's rustc-web with -Zbuild-std=core.
    Debian,
}

/// The route in use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Route {
    /// rustup's prebuilt targets.
    Rustup,
    /// Debian's rustc-web with -Zbuild-std=core.
    Debian,
}

impl Route {
    /// `rustup` or `debian` (the build directory's name too).
    pub fn name(self) -> &'static str {
        match self {
            Route::Rustup => "rustup",
            Route::Debian => "debian",
        }
    }
}

/// A Rust toolchain that builds for the targets.
#[derive(Debug, Clone)]
pub struct Toolchain {
    /// The route.
    pub route: Route,
    /// The cargo to run.
    pub cargo: OsString,
    /// Environment for that cargo.
    pub env: Vec<(&'static str, OsString)>,
    /// Extra cargo arguments (`-Zbuild-std=core`).
    pub args: Vec<&'static str>,
    /// `rustc -V` of the compiler.
    pub version: String,
}

const DEBIAN_RUSTC: &str = "/usr/bin/rustc";
const DEBIAN_CARGO: &str = "/usr/bin/cargo";
const DEBIAN_SRC: &str = "/usr/lib/rustlib/src/rust/library/core";
const DEBIAN_LLD: &str = "/usr/bin/rust-lld";

/// What to install, said the same way in every error.
pub const INSTALL_HINT: &str = "run scripts/embedded/install.sh as root (Debian 12)";

fn output(cmd: &mut Command) -> Option<String> {
    let o = cmd.output().ok()?;
    o.status
        .success()
        .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// The rustup toolchain's sysroot, when `rustc` answers.
fn rustup_sysroot() -> Option<PathBuf> {
    output(Command::new("rustc").args(["--print", "sysroot"])).map(PathBuf::from)
}

/// The triples of `triples` that the rustup toolchain has no prebuilt `core` for.
fn rustup_missing<'a>(sysroot: &Path, triples: &[&'a str]) -> Vec<&'a str> {
    triples
        .iter()
        .copied()
        .filter(|t| {
            let lib = sysroot.join("lib").join("rustlib").join(t).join("lib");
            !std::fs::read_dir(&lib).is_ok_and(|mut d| {
                d.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().starts_with("libcore-")))
            })
        })
        .collect()
}

/// What Debian's route lacks, if anything.
fn debian_missing() -> Vec<&'static str> {
    let mut missing = Vec::new();
    for (path, package) in [
        (DEBIAN_RUSTC, "rustc-web"),
        (DEBIAN_CARGO, "cargo-web"),
        (DEBIAN_SRC, "rust-web-src"),
        (DEBIAN_LLD, "rust-web-llvm and lld-22"),
    ] {
        if !Path::new(path).exists() {
            missing.push(package);
        }
    }
    missing
}

fn rustup_toolchain(version: String) -> Toolchain {
    Toolchain {
        route: Route::Rustup,
        cargo: std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()),
        env: Vec::new(),
        args: Vec::new(),
        version,
    }
}

fn debian_toolchain() -> Result<Toolchain, CliError> {
    let version = output(Command::new(DEBIAN_RUSTC).arg("-V"))
        .ok_or_else(|| CliError::Failure(format!("{DEBIAN_RUSTC} -V failed; {INSTALL_HINT}")))?;
    Ok(Toolchain {
        route: Route::Debian,
        cargo: DEBIAN_CARGO.into(),
        // RUSTC: /usr/bin/cargo would otherwise call the `rustc` first on the PATH (rustup's).
        env: vec![
            ("RUSTC", DEBIAN_RUSTC.into()),
            ("RUSTDOC", "/usr/bin/rustdoc".into()),
            ("RUSTC_BOOTSTRAP", "1".into()),
        ],
        args: vec!["-Zbuild-std=core"],
        version,
    })
}

/// The toolchain for `triples`, or an input error naming what to install.
pub fn detect(choice: RouteChoice, triples: &[&str]) -> Result<Toolchain, CliError> {
    let sysroot = rustup_sysroot();
    let rustup_lacks = match &sysroot {
        Some(s) => rustup_missing(s, triples),
        None => triples.to_vec(),
    };
    let rustup = || {
        let version = output(Command::new("rustc").arg("-V")).unwrap_or_default();
        rustup_toolchain(version)
    };
    let debian_lacks = debian_missing();
    match choice {
        RouteChoice::Rustup | RouteChoice::Auto if rustup_lacks.is_empty() => Ok(rustup()),
        RouteChoice::Rustup => Err(CliError::Input(format!(
            "the rustup toolchain has no standard library for {} (rustup target add {}); {INSTALL_HINT}",
            rustup_lacks.join(", "),
            rustup_lacks.join(" ")
        ))),
        RouteChoice::Debian | RouteChoice::Auto if debian_lacks.is_empty() => debian_toolchain(),
        RouteChoice::Debian => Err(CliError::Input(format!(
            "Debian's Rust is not installed (missing {}); {INSTALL_HINT}",
            debian_lacks.join(", ")
        ))),
        RouteChoice::Auto => Err(CliError::Input(format!(
            "no Rust toolchain for {}: rustup's targets are not installed and Debian's Rust lacks {}; {INSTALL_HINT}",
            rustup_lacks.join(", "),
            debian_lacks.join(", ")
        ))),
    }
}

/// Whether `program` is on the PATH.
pub fn on_path(program: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(program).is_file()))
}
