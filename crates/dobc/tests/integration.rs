//! dobc's integration tests as one test binary: each file of `tests/` is a module here (run
//! one with `cargo test --release -p dobc --test integration lyapunov::`). One binary links once
//! and compiles the code the files share once. The modules that need the `std` observer (faer)
//! are left out without the `std` feature, so that `cargo test --no-default-features --tests`
//! runs the rest. `alloc.rs` stays a binary of its own: its counting global allocator would
//! count every other test's allocations.

mod common;

#[cfg(feature = "std")]
mod avx_bits;
#[cfg(feature = "std")]
mod construction;
#[cfg(feature = "std")]
mod discrete_convergence;
mod drive_model;
#[cfg(feature = "std")]
mod exactness;
mod f32_error;
mod fixed_core;
#[cfg(feature = "std")]
mod fixed_core_bits;
#[cfg(feature = "std")]
mod iss_proptest;
#[cfg(feature = "std")]
mod lanes_bits;
#[cfg(feature = "std")]
mod lyapunov;
#[cfg(feature = "std")]
mod oracle_vs_tdobc;
#[cfg(feature = "std")]
mod reduced_predictor;
#[cfg(feature = "std")]
mod robust;
