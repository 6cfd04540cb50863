//! train-model's integration tests as one test binary: each file of `tests/` is a module here
//! (run one with `cargo test --release -p train-model --test integration <file>::`). One binary
//! links once and compiles the generic code the files share once.

mod bad_input;
mod common;
mod dynamics;
mod jacobian;
mod paper_matrices;
mod profiles;
