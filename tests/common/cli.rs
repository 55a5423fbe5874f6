//! The `touchdown` binary as the command-line tests run it.

use std::process::Command;

/// Runs `touchdown` with `args`: whether it succeeded, its stdout and its stderr.
pub fn touchdown(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_touchdown"))
        .args(args)
        .output()
        .expect("the touchdown binary runs");
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}
