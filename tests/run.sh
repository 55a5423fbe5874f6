#!/usr/bin/env bash
# The test command: installs what the tests need (system packages, cargo-about), checks
# the dependencies' licences, then runs the Rust tests (optimised), the
# packed FMUs through real importers (tests/fmpy/run.sh) and, where the book exists, the docs
# check. Run from anywhere: bash tests/run.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash tests/setup.sh
# cargo-about into target/tools, and every linked crate's licence accepted (about.toml).
bash tests/licenses.sh
# The tests' settled beds go with the packer's, under target/, not into the user's cache
# folder (~/.cache/touchdown/beds): the CLI and the FMU read and keep them there.
TARGET="${CARGO_TARGET_DIR:-target}"
case "$TARGET" in /*) ;; *) TARGET="$PWD/$TARGET" ;; esac
export TOUCHDOWN_BEDS="${TOUCHDOWN_BEDS:-$TARGET/fmu/beds}"
cargo test --workspace
bash tests/fmpy/run.sh
if [ -f docs/check.sh ]; then
  bash docs/check.sh
fi
