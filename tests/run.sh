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
cargo test --workspace
bash tests/fmpy/run.sh
if [ -f docs/check.sh ]; then
  bash docs/check.sh
fi
