//! lmi-synth's integration tests as one test binary: each file of `tests/` is a module here
//! (run one with `cargo test --release -p lmi-synth --test integration <file>::`). One binary
//! links once and compiles the generic code the files share once.

mod backend;
mod common;
mod drive;
mod lmi_layer;
mod normal_equations;
mod options_serde;
mod paper;
mod random_plants;
mod robust;
mod two_stage;
