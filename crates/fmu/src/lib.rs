//! The sampled controller of a scenario as an FMI 3.0 co-simulation FMU (docs/fmu.md).
//!
//! Built as a cdylib, this crate is the FMU's binary: the FMI 3.0 C functions ([`fmi3`])
//! around one [`SampledController`](sim_runner::SampledController) per instance
//! ([`instance`]), the loop's own controller (eq. 20 with K, the observer, the controller's
//! limiter, the delay line). As an rlib it makes the archive ([`package`]): the model
//! description ([`description`], variables in [`layout`]), the resources ([`resources`]: the
//! scenario file and the gain K as bit patterns, so that instantiation solves no LMI) and a
//! stored zip ([`zip`]). `cargo xtask fmu SCENARIO --out DIR` builds the library and writes
//! `DIR/<scenario name>.fmu`.

pub mod description;
pub mod fmi3;
pub mod instance;
pub mod layout;
pub mod package;
pub mod resources;
pub mod zip;

/// The FMU's model identifier: the name of its binary and of the co-simulation interface.
pub const MODEL_IDENTIFIER: &str = "urt_dobc_controller";
