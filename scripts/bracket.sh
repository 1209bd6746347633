#!/usr/bin/env bash
# The paper's bracket of L_vortex (README, "Vortex detector"): replicate ensembles of a scene at box
# sizes around the theory's L_vortex, one `granmix run` per point, and a table of the verdicts.
#   bash scripts/bracket.sh [SCENE] [CPP] [REPLICATES] [POINTS] [OUT_DIR] [-- extra granmix args]
# defaults: scenes/default.toml, 400 cpp, 24 replicates, "0.6 0.8 0.9 1.0 1.1 1.25 1.6 2.0 3.0",
# out/bracket. Each point writes OUT_DIR/L<point>.json and .h5; the table is printed at the end
# (clusters: the replicates with a cluster_onset_cpp). Replicates run on all cores unless the
# extra arguments say otherwise (-- --threads 1).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
scene="${1:-$ROOT/scenes/default.toml}"
cpp="${2:-400}"
reps="${3:-24}"
points="${4:-0.6 0.8 0.9 1.0 1.1 1.25 1.6 2.0 3.0}"
out="${5:-$ROOT/out/bracket}"
shift $(( $# < 5 ? $# : 5 ))
[ "${1:-}" = "--" ] && shift
bin="${GRANMIX_BUILD:-$ROOT/build}/bin/granmix"
[ -x "$bin" ] || { echo "bracket: no $bin: build first (README, set-up)" >&2; exit 1; }
mkdir -p "$out"
for L in $points; do
  SECONDS=0
  "$bin" run "$scene" --set box.L_over_L_vortex="$L" --set run.cpp="$cpp" --replicates "$reps" --json --quiet \
    --out "$out/L$L.h5" "$@" >"$out/L$L.json"
  echo "L/L_vortex = $L done in ${SECONDS} s" >&2
done
/usr/bin/python3 - "$out" $points <<'PY'
import json, sys, math
import h5py
out, points = sys.argv[1], sys.argv[2:]
print("| L/L_vortex | N | replicates | unstable / judged | onset cpp: earliest, median | clusters |")
print("|---|---|---|---|---|---|")
for L in points:
    j = json.load(open(f"{out}/L{L}.json"))
    with h5py.File(f"{out}/L{L}.h5", "r") as h:
        v = h["granmix/replicates/vortex_unstable"][()]
        on = sorted(o for o, u in zip(h["granmix/replicates/vortex_onset_cpp"][()], v) if u == 1)
        clusters = sum(1 for c in h["granmix/replicates/cluster_onset_cpp"][()] if not math.isnan(c))
    med = (on[len(on) // 2] if len(on) % 2 else 0.5 * (on[len(on) // 2 - 1] + on[len(on) // 2])) if on else None
    f = lambda x: "–" if x is None else f"{x:.0f}"
    print(f"| {L} | {j['N']} | {j['replicates']} | {j['unstable_replicates']} / {j['judged_replicates']} | "
          f"{f(on[0] if on else None)}, {f(med)} | {clusters} |")
PY
