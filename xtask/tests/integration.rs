//! xtask's integration tests as one test binary: each file of `tests/` is a module here (run
//! one with `cargo test --release -p xtask --test integration slurm::`). One binary links once
//! and compiles the code the files share once; its tests run side by side, so the real parts'
//! tests (QEMU, Slurm, FMPy) overlap.

mod common;
/// The real parts' bookkeeping under CI=true (used by embedded, fmu and slurm).
#[path = "../../.ci/real_part.rs"]
mod real_part;

mod bad_input;
mod bookkeeping;
mod commands;
mod doc_links;
mod embedded;
mod fmu;
mod slurm;
mod sweep_params;
