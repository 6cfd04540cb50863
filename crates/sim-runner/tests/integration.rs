//! sim-runner's integration tests as one test binary: each file of `tests/` is a module here
//! (run one with `cargo test --release -p sim-runner --test integration golden::`). One binary
//! links once and compiles the generic code the files share once; its tests run side by side.
//! `alloc.rs` stays a binary of its own: its counting global allocator would count every
//! other test's allocations.

mod ato_sensors;
mod batch;
mod browser_report;
mod closed_loop;
mod drive_aware;
mod fixed_instances;
mod golden;
mod isa;
mod module_graph;
mod paper;
mod report_page;
mod robust_noise;
mod sampled;
mod scenario;
mod standalone;
mod sweep;
mod sweep_params;
