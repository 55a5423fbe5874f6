#!/usr/bin/env bash
# Landing throughput, this build against an earlier commit's, in one run on one machine.
#
#   scripts/bench-landing.sh [--base COMMIT] [--two-rate auto|N] [--no-single] [--no-two-rate]
#                            [-- LAND-FLAGS...]
#
# Builds COMMIT (default: 38967ae, the commit the landing speed-up started from) in a git
# worktree under target/bench-base/, builds this tree, then runs the same `touchdown land`
# with each: the base, this build single-rate, and this build with --two-rate (default
# auto); --no-single leaves out the middle run (it gives the base's bits when nothing but
# the stepping changed), --no-two-rate the last (the default, single-rate landing against the
# base alone). Prints wall time, particle-steps per second, simulated particle-seconds per wall
# second, each step group, and the landing's answers beside the base's.
# Default LAND-FLAGS: --scene cobweb-lander --duration 0.03.
set -euo pipefail
cd "$(dirname "$0")/.."

base=38967ae
two_rate=auto
single=1
two=1
while [[ $# -gt 0 ]]; do
    case "$1" in
        --base) base="$2"; shift 2 ;;
        --two-rate) two_rate="$2"; shift 2 ;;
        --no-single) single=0; shift ;;
        --no-two-rate) two=0; shift ;;
        --) shift; break ;;
        *) echo "bench-landing: unknown flag $1 (see the comment at the top of $0)" >&2; exit 2 ;;
    esac
done
flags=("$@")
[[ ${#flags[@]} -eq 0 ]] && flags=(--scene cobweb-lander --duration 0.03)

rev=$(git rev-parse --short "$base")
src=target/bench-base/src-$rev
bin_base=target/bench-base/$rev/release/touchdown
if [[ ! -x $bin_base ]]; then
    echo "bench-landing: building $rev in $src (once)" >&2
    [[ -d $src ]] || git worktree add --detach "$src" "$rev" >&2
    (cd "$src" && CARGO_TARGET_DIR="$PWD/../$rev" cargo build --release --bin touchdown >&2)
fi
cargo build --release --bin touchdown >&2
bin_new=target/release/touchdown

out=$(mktemp -d)
run() { # label binary extra-flags...
    local label=$1 bin=$2; shift 2
    echo "bench-landing: $label: touchdown land ${flags[*]} $*" >&2
    "$bin" land "${flags[@]}" "$@" --json --out "$out/$label" > "$out/$label.json"
}
run base "$bin_base"
[[ $single == 1 ]] && run single "$bin_new"
[[ $two == 1 ]] && run two-rate "$bin_new" --two-rate "$two_rate"

python3 - "$out" "$rev" <<'PY'
import json, sys
out, rev = sys.argv[1], sys.argv[2]
import os
runs = {k: json.load(open(f"{out}/{k}.json")) for k in ("base", "single", "two-rate") if os.path.exists(f"{out}/{k}.json")}
def steps(v):
    g = v.get("groups")
    return g[0]["steps"] if g else v["time_s"] / v["dem_dt_s"]
print(f"landing: {runs['base']['scene']} ({runs['base']['fidelity']}), {runs['base']['time_s']:.4f} s simulated, {runs['base']['particles']} particles")
print(f"{'run':<16}{'wall s':>9}{'x base':>8}{'M p-steps/s':>13}{'p-s/wall s':>12}  groups")
b = runs["base"]["wall_s"]
for k, v in runs.items():
    n, w = v["particles"], v["wall_s"]
    label = f"{k} ({rev})" if k == "base" else k
    groups = "; ".join(f"{g['group']} {g['particles']} at {g['step_s']:.3e} s ({g['steps']} steps)" for g in v.get("groups", [])) or f"all at {v['dem_dt_s']:.3e} s"
    print(f"{label:<16}{w:>9.1f}{b / w:>8.2f}{n * steps(v) / w / 1e6:>13.2f}{n * v['time_s'] / w:>12.3f}  {groups}")
keys = ["peak_overload_g", "peak_overload_t", "stroke_m", "sinkage_m", "buffer_energy_j", "soil_energy_j", "energy_residual_j"]
print(f"\n{'answer':<20}" + "".join(f"{k:>14}" for k in runs) + f"{'last/base':>15}")
for key in keys:
    vals = [runs[k][key] for k in runs]
    rel = f"{100 * (vals[-1] / vals[0] - 1):+.1f}%" if vals[0] and key != "energy_residual_j" else ""
    print(f"{key:<20}" + "".join(f"{x:>14.5g}" for x in vals) + f"{rel:>15}")
PY
echo "bench-landing: runs kept in $out" >&2
