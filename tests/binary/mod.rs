//! Running the real `fleetplan` binary from integration tests, as a user would.

// Each test binary uses some of these.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// Runs `fleetplan` with `arguments` in the repository root.
pub fn fleetplan(arguments: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fleetplan"))
        .args(arguments)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// `command` (the binary, or a shell that execs it) set up to run a server as the tests do: in
/// the repository root, none of the `FLEETPLAN_*` settings of the environment it runs in (they
/// would override the tests' flags), info logs, standard error piped for the "listening" line.
pub fn as_test_server(command: &mut Command) -> &mut Command {
    command
        .env("RUST_LOG", "info")
        .env_remove("FLEETPLAN_ADDR")
        .env_remove("FLEETPLAN_DB")
        .env_remove("FLEETPLAN_API_KEYS")
        .env_remove("FLEETPLAN_API_KEYS_FILE")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
}

/// Standard output or error as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The committed example scenario `name` (e.g. `paper.json`).
pub fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name)
}
