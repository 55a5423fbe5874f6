#!/usr/bin/env bash
# Installs the system packages the tests need, once; safe to run again.
# The place for the Debian packages the tests need; today none. (The Rust importer test,
# touchdown_fmu/tests/fmu_importer.rs, runs on fmi-rs, which builds with the C compiler
# rustc already needs; the `fmi` crate it replaced ran bindgen, which needed libclang.)
# Python packages are not installed here: tests/fmpy/run.sh keeps them in .venv; cargo-about
# goes to target/tools (tests/licenses.sh).
set -euo pipefail
PKGS=()
missing=()
for p in "${PKGS[@]+"${PKGS[@]}"}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
[ "${#missing[@]}" -eq 0 ] && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
  echo "tests/setup.sh: install ${missing[*]} (Debian names) by hand; this system has no apt-get" >&2
  exit 1
fi
SUDO=()
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO=(sudo); else
    echo "tests/setup.sh: run as root or install sudo, to apt-get install ${missing[*]}" >&2
    exit 1
  fi
fi
echo "tests/setup.sh: installing ${missing[*]}" >&2
"${SUDO[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
