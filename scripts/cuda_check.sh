#!/usr/bin/env bash
# CUDA compile check (no GPU needed, nothing is run): configures build-cuda/ against the CUDA
# Kokkos that scripts/bootstrap.sh builds (.cache/kokkos-cuda-install, or GRANMIX_KOKKOS_CUDA_ROOT)
# with -DGRANMIX_CUDA_COMPILE_CHECK=ON and builds it: the kernels, the soft-sphere engine, the
# CUDA executables of the kernel tests and bench_soft, compiled for the device by nvcc. Any
# compiler warning in granmix's own files fails the check, as an error does.
# Prints "CUDA compile check: OK" or "CUDA compile check: FAILED" (exit 1); with
# GRANMIX_CUDA_CHECK=auto (the default) and no nvcc on the machine it prints "skipped" and
# succeeds; GRANMIX_CUDA_CHECK=1 requires nvcc, 0 skips. Run scripts/bootstrap.sh first with the
# same GRANMIX_CUDA_CHECK (scripts/test.sh does both).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/cuda_env.sh"  # find_nvcc
CUDA_CHECK="${GRANMIX_CUDA_CHECK:-auto}"
JOBS="${GRANMIX_JOBS:-$(nproc)}"
if [ "$CUDA_CHECK" = "0" ]; then
  echo "CUDA compile check: skipped (GRANMIX_CUDA_CHECK=0)"; exit 0
fi
if ! NVCC="$(find_nvcc)"; then
  if [ "$CUDA_CHECK" = "1" ]; then echo "CUDA compile check: FAILED (GRANMIX_CUDA_CHECK=1 but no nvcc found)"; exit 1; fi
  echo "CUDA compile check: skipped (no nvcc found)"; exit 0
fi
export PATH="$(dirname "$NVCC"):$PATH"
KOKKOS_CUDA="${GRANMIX_KOKKOS_CUDA_ROOT:-$ROOT/.cache/kokkos-cuda-install}"
if [ -z "${GRANMIX_KOKKOS_CUDA_ROOT:-}" ] && [ ! -f "$KOKKOS_CUDA/.granmix-complete" ]; then
  echo "CUDA compile check: FAILED (no CUDA Kokkos in $KOKKOS_CUDA: run GRANMIX_CUDA_CHECK=$CUDA_CHECK bash scripts/bootstrap.sh)"
  exit 1
fi
cd "$ROOT"
log="$ROOT/build-cuda/cuda_check.log"
mkdir -p build-cuda
t0=$SECONDS
status=0
{
  cmake -S . -B build-cuda -G Ninja -DCMAKE_BUILD_TYPE=Release -DKokkos_ROOT="$KOKKOS_CUDA" \
    -DGRANMIX_CUDA_COMPILE_CHECK=ON &&
  cmake --build build-cuda -j "$JOBS"
} >"$log" 2>&1 || status=$?
# nvcc's own diagnostics read "file(line): warning #..."; the host compiler's "file:line:col: warning:".
own="$(grep -E "^($ROOT/)?(include|kernels|src|tests|benchmarks)/[^ ]*(\([0-9]+\)|:[0-9]+:[0-9]+): *warning" "$log" || true)"
secs=$((SECONDS - t0))
if [ "$status" -ne 0 ]; then
  tail -n 60 "$log"
  echo "CUDA compile check: FAILED (build error; full log in $log)"; exit 1
fi
if [ -n "$own" ]; then
  echo "$own"
  # Clean, so that a rerun compiles the warning files again instead of passing on old objects.
  cmake --build build-cuda --target clean >/dev/null 2>&1 || true
  echo "CUDA compile check: FAILED (warnings in granmix's code; full log in $log)"; exit 1
fi
echo "CUDA compile check: OK ($("$NVCC" --version | sed -n 's/.*release \([0-9.]*\).*/CUDA \1/p'), Kokkos $KOKKOS_CUDA, $((secs / 60)) min $((secs % 60)) s)"
