//! End-to-end tests of the `tmpnav` binary and of plugin loading live in `tests/tests/`.
//!
//! This library holds only what those tests share: where the workspace and the built
//! binaries are.

use std::path::{Path, PathBuf};

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The target directory cargo builds into (respects `CARGO_TARGET_DIR`).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"))
}

/// Path of the `tmpnav` binary built by `cargo build --workspace` (debug profile).
pub fn tmpnav_binary() -> PathBuf {
    target_dir().join("debug").join("tmpnav")
}
