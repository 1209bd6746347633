#!/usr/bin/env bash
# The event engine of this build against the one of another git revision, timed in ONE process
# (benchmarks/event_ab_main.cpp): both engines start from the same state and advance in
# alternating chunks of 0.1 cpp, so both see the same spells of a machine whose speed drifts by
# tens of per cent within minutes. Separate processes in alternating rounds
# (scripts/bench_alternate.sh) spread by +-15 % per round on this 2-vCPU VM; the total ratio of
# this tool spread 0.966-0.986 over three runs of one pair of engines (2026-12-21; README).
#
#   scripts/event_ab.sh [REV=HEAD] [N=32000] [size_ratio=1] [cpp=40] [simd=auto] [chunk=0.1]
#   scripts/event_ab.sh HEAD 32000 1 40       # the working tree's build against the last commit
#   scripts/event_ab.sh 3266f88 256000 1 8 auto 0.05
#
# Prints speed_build_over_rev: total = REV's time per collision / this build's (> 1: this build
# is faster), and the median and quartiles of the per-chunk ratios. Build first (the script links
# against build/src/*.a: `cmake --build build`). REV's src/event/event_engine.cpp,
# include/granmix/engine/event.hpp and event_queue.hpp are compiled into the namespace
# granmix::engine_rev; every other header is this tree's, so REV must compile against them, and
# a change to one of those (core/huge_pages.hpp, physics/hard_sphere.hpp, ...) is on both sides
# and does not show in the ratio: time such a change with scripts/bench_alternate.sh.
# Environment: GRANMIX_BUILD (default build), GRANMIX_BENCH_CORE (core to pin to, default 1;
# empty: not pinned).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
REV="${1:-HEAD}"
shift || true
BUILD="${GRANMIX_BUILD:-$ROOT/build}"
core="${GRANMIX_BENCH_CORE-1}"
for lib in granmix_event granmix_core granmix_theory; do
  if [ ! -f "$BUILD/src/lib$lib.a" ]; then
    echo "event_ab: $BUILD/src/lib$lib.a not found: build first (cmake --build $BUILD)" >&2
    exit 2
  fi
done
CXX="$(sed -n 's/^CMAKE_CXX_COMPILER:FILEPATH=//p' "$BUILD/CMakeCache.txt" 2>/dev/null || true)"
CXX="${CXX:-c++}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/inc/granmix/engine_rev"
# REV's engine files, renamed into granmix::engine_rev (which sees granmix::engine's names, e.g.
# Engine and Observables, through a using-directive)
rename() {  # rename SRC DST: one file of REV
  if ! git -C "$ROOT" show "$REV:$1" > "$tmp/orig" 2>"$tmp/err"; then
    echo "event_ab: cannot read $1 at revision '$REV': $(head -1 "$tmp/err")" >&2
    exit 2
  fi
  {
    echo "namespace granmix::engine {}"
    sed -e 's|namespace granmix::engine {|namespace granmix::engine_rev {\nusing namespace granmix::engine;|' \
        -e 's|"granmix/engine/event.hpp"|"granmix/engine_rev/event.hpp"|' \
        -e 's|"granmix/engine/event_queue.hpp"|"granmix/engine_rev/event_queue.hpp"|' "$tmp/orig"
  } > "$2"
}
rename include/granmix/engine/event.hpp "$tmp/inc/granmix/engine_rev/event.hpp"
rename include/granmix/engine/event_queue.hpp "$tmp/inc/granmix/engine_rev/event_queue.hpp"
rename src/event/event_engine.cpp "$tmp/rev_engine.cpp"
FLAGS=(-O3 -DNDEBUG -std=c++17 -ffp-contract=off -Wall -Wextra -I"$tmp/inc" -I"$ROOT/include" -I/usr/include/eigen3)
echo "event_ab: compiling the event engine of $(git -C "$ROOT" rev-parse --short "$REV")" >&2
"$CXX" "${FLAGS[@]}" -c "$tmp/rev_engine.cpp" -o "$tmp/rev_engine.o"
"$CXX" "${FLAGS[@]}" -c "$ROOT/benchmarks/event_ab_main.cpp" -o "$tmp/main.o"
"$CXX" "$tmp/main.o" "$tmp/rev_engine.o" "$BUILD/src/libgranmix_event.a" "$BUILD/src/libgranmix_core.a" \
  "$BUILD/src/libgranmix_theory.a" -pthread -o "$tmp/event_ab"
if [ -n "$core" ]; then taskset -c "$core" "$tmp/event_ab" "$@"; else "$tmp/event_ab" "$@"; fi
