#!/usr/bin/env bash
# Compare benchmark binaries (two builds, or one build with different arguments) the way the
# README's speed figures are measured on a noisy machine: in alternating rounds, each run pinned
# to one core, and the ratio taken within each round (a round's runs see the same spell of the
# machine), then the median over the rounds.
#
#   scripts/bench_alternate.sh ROUNDS "ARGS" BIN_A [BIN_B ...]
#   scripts/bench_alternate.sh 8 "32000 1 40" /tmp/old/bench_event build/bin/bench_event
#   scripts/bench_alternate.sh 5 "--N 32768 --steps 1000 --repeat 3 --kokkos-threads=1" old/bench_soft build/bin/bench_soft
#
# A BIN may carry its own arguments after a '|': "build/bin/bench_event|32000 1 40 0 sse2"
# (then ARGS is not used for it). Reads the figure `collisions_per_second=` (bench_event) or
# `"particle_steps_per_second": ` (bench_soft) from each run. Environment: GRANMIX_BENCH_CORE
# (the core to pin to, default 1; empty: not pinned, e.g. for 2-thread runs).
set -euo pipefail

if [[ $# -lt 3 ]]; then
  sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
# ("abc" ended in "unbound variable", 0 in a StatisticsError traceback)
[[ "$1" =~ ^[0-9]+$ ]] && [[ "$1" -ge 1 ]] || { echo "bench_alternate: ROUNDS = '$1' must be an integer >= 1" >&2; exit 2; }
rounds=$1
args=$2
shift 2
core="${GRANMIX_BENCH_CORE-1}"

figure() {  # the throughput figure printed by one run of "$@"
  local out
  if [[ -n "$core" ]]; then out=$(taskset -c "$core" "$@" 2>&1); else out=$("$@" 2>&1); fi
  local v
  v=$(grep -oE '^collisions_per_second=[0-9.e+-]+' <<<"$out" | head -1 | cut -d= -f2 || true)
  [[ -z "$v" ]] && v=$(grep -oE '"particle_steps_per_second": [0-9.e+-]+' <<<"$out" | head -1 | awk '{print $2}' || true)
  if [[ -z "$v" ]]; then
    echo "bench_alternate: no throughput figure in the output of: $*" >&2
    echo "$out" | tail -5 >&2
    exit 1
  fi
  echo "$v"
}

table=""
for ((r = 1; r <= rounds; ++r)); do
  line=""
  for spec in "$@"; do
    bin="${spec%%|*}"
    if [[ "$spec" == *"|"* ]]; then a="${spec#*|}"; else a="$args"; fi
    # shellcheck disable=SC2086  # the arguments are meant to split
    line+="$(figure "$bin" $a) "
  done
  echo "round $r: $line" >&2
  table+="$line"$'\n'
done

python3 - "$@" <<EOF
import statistics as st, sys
rows = [list(map(float, l.split())) for l in """$table""".splitlines() if l.strip()]
names = sys.argv[1:]
for k, name in enumerate(names):
    vals = [r[k] for r in rows]
    line = f"{name}: median {st.median(vals):.4g} ({min(vals):.4g}-{max(vals):.4g})"
    if k > 0:
        ratios = [r[k] / r[0] for r in rows]
        line += f", ratio to the first: median {st.median(ratios):.3f} ({min(ratios):.3f}-{max(ratios):.3f}), faster in {sum(x > 1 for x in ratios)} of {len(ratios)} rounds"
    print(line)
EOF
