#!/usr/bin/env bash
# Installs the system packages the tests need, once; safe to run again.
# Each is asked for only where what it gives is missing, so a machine that has the tool some
# other way (a pyenv Python, a toolchain's binutils) installs nothing:
# - python3-venv: tests/fmpy/run.sh and docs/check.sh make .venv with `python3 -m venv`,
#   which Debian's own python3 cannot do without it;
# - binutils: fmu_build/tests/glibc_floor.rs reads symbol versions with `objdump -T`.
# (The Rust importer test runs on fmi-rs, which builds with the C compiler rustc already
# needs.) Python packages are not installed here: tests/fmpy/run.sh keeps them in .venv;
# cargo-about goes to target/tools (tests/licenses.sh).
set -euo pipefail
missing=()
python3 -c "import ensurepip, venv" >/dev/null 2>&1 || missing+=(python3-venv)
command -v objdump >/dev/null 2>&1 || missing+=(binutils)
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
