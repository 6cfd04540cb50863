//! Paths relative to the workspace, so that `cargo xtask paper` works from any directory.

use std::path::{Path, PathBuf};

/// The workspace root (the parent of this crate's directory).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace root")
        .to_path_buf()
}

/// `scenarios/paper.json` of the workspace.
pub fn paper_scenario() -> PathBuf {
    workspace_root().join("scenarios").join("paper.json")
}

/// `target/paper/` of the workspace.
pub fn paper_out() -> PathBuf {
    workspace_root().join("target").join("paper")
}
