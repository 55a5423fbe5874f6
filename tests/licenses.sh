#!/usr/bin/env bash
# Installs cargo-about into target/tools (once) and checks that every crate linked into the
# FMUs' binaries carries a licence about.toml accepts: cargo-about fails on one it cannot
# find or does not accept. fmu_build runs the same tool to pack documentation/licenses/.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-target}"
TOOL="$TARGET/tools/bin/cargo-about"
if [ ! -x "$TOOL" ]; then
  echo "tests/licenses.sh: installing cargo-about into $TARGET/tools" >&2
  cargo install cargo-about --locked --features cli --root "$TARGET/tools" --target-dir "$TARGET/tools/build"
fi
out="$TARGET/fmu/licenses"
mkdir -p "$out"
for crate in touchdown_fmu lander_body; do
  "$TOOL" about generate --fail --manifest-path "$crate/Cargo.toml" --config about.toml \
    --output-file "$out/$crate.html" about.hbs
  echo "tests/licenses.sh: $crate: every dependency's licence is accepted ($out/$crate.html)"
done
