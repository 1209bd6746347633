#!/usr/bin/env bash
# The full test suite: installs what is missing, builds (Release), runs every ctest (unit, kernel
# tests on each enabled Kokkos backend, CLI, physics at CI size, quick benchmark runs).
# Full-size physics checks: GRANMIX_FULL=1 bash scripts/test.sh
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/bootstrap.sh"
cd "$ROOT/build"
ctest --output-on-failure -j "${GRANMIX_TEST_JOBS:-2}" --timeout 1500
