#!/usr/bin/env bash
# The main job on the default scene: installs what is missing, builds, prints the Enskog
# prediction for scenes/default.toml (the paper's Fig. 2b point) and draws the paper's four theory
# panels into out/. Idempotent. Extra arguments are passed to `granmix theory`.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/bootstrap.sh"
cd "$ROOT"
SCENE="${GRANMIX_SCENE:-scenes/default.toml}"
echo "== Enskog theory for $SCENE"
./build/bin/granmix theory "$SCENE" "$@"
mkdir -p out
echo "== Theory panels of the paper (Figs. 2a, 2b, 3a, 3b)"
/usr/bin/python3 scripts/plot_theory.py --granmix ./build/bin/granmix --out out
if [ -x ./build/bin/granmix ] && ./build/bin/granmix run --help >/dev/null 2>&1; then
  echo "== Event-driven simulation of $SCENE beside the theory"
  # 16 seeds (under a second here): means with standard errors, and the detector's verdict per seed
  ./build/bin/granmix run "$SCENE" --replicates "${GRANMIX_REPLICATES:-16}" --out out/default.h5
fi
