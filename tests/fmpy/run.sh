#!/usr/bin/env bash
# Builds Touchdown.fmu and checks it with real importers from PyPI (fmpy, fmu-manipulation-
# toolbox) in a local virtual environment: validation, simulation, states, exports.
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV="${TOUCHDOWN_VENV:-.venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
# The Python package (python/: the fmpy master and the sweep) with its test extras, editable so
# the tests run this checkout's code.
"$VENV/bin/pip" install --quiet --disable-pip-version-check -e "./python[test]"
# fmu_build packs documentation/licenses/ with cargo-about (into target/tools, once).
[ -x "${CARGO_TARGET_DIR:-target}/tools/bin/cargo-about" ] || bash tests/licenses.sh
cargo run --release -p fmu_build
# test_land.py compares the fmpy master with `touchdown land`.
cargo build --release --bin touchdown
TARGET="${CARGO_TARGET_DIR:-target}"
case "$TARGET" in /*) ;; *) TARGET="$PWD/$TARGET" ;; esac
export TOUCHDOWN_FMU="$TARGET/fmu/Touchdown.fmu"
# Beds the tests settle go with the packer's, not into the user's cache folder.
export TOUCHDOWN_BEDS="${TOUCHDOWN_BEDS:-$TARGET/fmu/beds}"
# The shell step the issue asks for; the pytest suite checks its output again.
"$VENV/bin/fmutool" -input "$TOUCHDOWN_FMU" -check
if [ "$#" -gt 0 ]; then
  "$VENV/bin/python" -m pytest -q "$@"
else
  "$VENV/bin/python" -m pytest -q tests/fmpy
fi
