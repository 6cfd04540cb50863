//! The scenario file: its sections and defaults (`scenario`) and their validation
//! (`validate`), on top of the blocks' parameters.

pub mod scenario;
mod validate;
