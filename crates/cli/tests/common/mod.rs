//! Shared helpers of the `pathlab` binary's end-to-end tests.

#![allow(dead_code)] // Each test file uses its own subset.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `pathlab` binary built for these tests.
pub fn pathlab(arguments: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pathlab")).args(arguments).output().expect("pathlab runs")
}

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The bundled Cornell box scene file.
pub fn cornell() -> String {
    workspace().join("assets/scenes/cornell-box.toml").display().to_string()
}
