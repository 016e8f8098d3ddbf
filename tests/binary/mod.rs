//! Running the real `fleetplan` binary from integration tests, as a user would.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `fleetplan` with `arguments` in the repository root.
pub fn fleetplan(arguments: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fleetplan"))
        .args(arguments)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// Standard output or error as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The committed example scenario `name` (e.g. `paper.json`).
pub fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name)
}
