//! `touchdown sweep`: a landing-envelope study through the packed FMU, run by
//! `examples/sweep.py` (fmpy masters on Dask workers) with the project's Python.
//!
//! The flags are the script's, passed through unchanged (`touchdown sweep --help` prints
//! them). The interpreter is `$TOUCHDOWN_PYTHON`, else `.venv/bin/python` when the
//! repository has one, else `python3`.

use std::path::{Path, PathBuf};
use std::process::Command;

use clap::Args;

/// Arguments of `touchdown sweep`: everything goes to `examples/sweep.py`.
#[derive(Args, Debug)]
#[command(disable_help_flag = true)]
pub struct SweepArgs {
    /// Flags of examples/sweep.py (--grid, --cases N, --scheduler ADDRESS, --serial, --json, ...;
    /// --help lists them).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, num_args = 0..)]
    args: Vec<String>,
}

/// The repository holding `examples/sweep.py`: the current folder when it has one, else the
/// source tree this binary was built from.
fn root() -> PathBuf {
    let here = PathBuf::from(".");
    if here.join("examples/sweep.py").is_file() {
        here
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }
}

fn python(root: &Path) -> PathBuf {
    if let Some(p) = std::env::var_os("TOUCHDOWN_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = root.join(".venv/bin/python");
    if venv.is_file() {
        venv
    } else {
        PathBuf::from("python3")
    }
}

pub(super) fn run(a: SweepArgs) -> Result<(), String> {
    let root = root();
    let script = root.join("examples/sweep.py");
    if !script.is_file() {
        return Err(format!("{} missing", script.display()));
    }
    let py = python(&root);
    let status = Command::new(&py)
        .arg(&script)
        .args(&a.args)
        .status()
        .map_err(|e| {
            format!(
                "cannot run Python '{}' ({e}): set TOUCHDOWN_PYTHON, or make .venv with \
                 `bash tests/fmpy/run.sh` (it installs fmpy, dask[distributed], pyarrow, matplotlib)",
                py.display()
            )
        })?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "{} {} failed ({status})",
            py.display(),
            script.display()
        ))
    }
}
