#!/usr/bin/env bash
# The full test suite: installs what is missing, builds (Release), compiles the Kokkos code for
# CUDA when nvcc is on the machine (scripts/cuda_check.sh: no GPU needed, nothing runs on one),
# runs every ctest (unit, kernel tests on each enabled Kokkos backend, CLI, physics at CI size,
# quick benchmark runs) and prints the time of each phase.
# Full-size physics checks: GRANMIX_FULL=1 bash scripts/test.sh
# CUDA compile check: GRANMIX_CUDA_CHECK=auto (default: when nvcc is found), 1 (nvcc required), 0 (off).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export GRANMIX_CUDA_CHECK="${GRANMIX_CUDA_CHECK:-auto}"
took() { printf '[test] %s: %d min %02d s\n' "$1" $(( (SECONDS - $2) / 60 )) $(( (SECONDS - $2) % 60 )); }
t_all=$SECONDS
t=$SECONDS
bash "$ROOT/scripts/bootstrap.sh"
took "bootstrap (packages, Kokkos, OpenMP build)" "$t"
t=$SECONDS
bash "$ROOT/scripts/cuda_check.sh"
took "CUDA compile check" "$t"
t=$SECONDS
cd "$ROOT/build"
ctest --output-on-failure -j "${GRANMIX_TEST_JOBS:-2}" --timeout 1500
took "ctest" "$t"
took "total" "$t_all"
