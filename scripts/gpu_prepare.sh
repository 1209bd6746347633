#!/usr/bin/env bash
# Prepare the GPU run of issue #5 on this (CPU) machine: copies the CUDA executables that the
# CUDA compile check built (build-cuda/bin: the Kokkos kernel tests *_cuda and bench_soft,
# compiled by nvcc for Kokkos_ARCH_AMPERE80, i.e. sm_80 code plus compute_80 PTX, which the
# driver compiles for a newer GPU such as an H100 when it loads them) and the CUDA runtime
# library they load into .gpu/, which git ignores (.git/info/exclude), with the commit they were
# built from. The GPU machine has no Debian packages and reaches no network: it runs these
# binaries (scripts/gpu_run.sh), nothing is built there.
#
#   GRANMIX_CUDA_CHECK=1 bash scripts/test.sh      # once: the CUDA Kokkos and build-cuda/ (or
#                                                  # bootstrap.sh + cuda_check.sh with it set)
#   bash scripts/gpu_prepare.sh [BIN_DIR]          # BIN_DIR: default build-cuda/bin
#   then, with the device tool: run(command="bash scripts/gpu_run.sh", carry=[".gpu"], timeout_s=600)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
src="${1:-$ROOT/build-cuda/bin}"
if [ ! -x "$src/bench_soft" ] || ! ls "$src"/*_cuda >/dev/null 2>&1; then
  echo "gpu_prepare: no CUDA executables in $src: run GRANMIX_CUDA_CHECK=1 bash scripts/test.sh first" >&2
  exit 1
fi
if ! ldd "$src/bench_soft" | grep -q libcudart; then
  echo "gpu_prepare: $src/bench_soft does not load the CUDA runtime: not a CUDA build" >&2
  exit 1
fi
# the CUDA Kokkos they were built against must carry the bootstrap's patch (d) (Kokkos 3.4.1
# would refuse to run AMPERE80 kernels on a Hopper GPU): its marker names the patch set
kokkos_dir="$(sed -n 's/^Kokkos_DIR:[A-Z]*=//p' "$src/../CMakeCache.txt" 2>/dev/null | head -n1)"
marker="${kokkos_dir%/lib*/cmake/Kokkos}/.granmix-complete"
if [ -n "$kokkos_dir" ] && ! grep -q "patches a-d" "$marker" 2>/dev/null; then
  echo "gpu_prepare: the CUDA Kokkos of $src ($kokkos_dir) predates patch (d) of scripts/bootstrap.sh" >&2
  echo "  (marker $marker: $(cat "$marker" 2>/dev/null || echo missing)); rerun GRANMIX_CUDA_CHECK=1 bash scripts/test.sh" >&2
  exit 1
fi
rm -rf "$ROOT/.gpu"
mkdir -p "$ROOT/.gpu/bin" "$ROOT/.gpu/lib"
cp "$src"/*_cuda "$src/bench_soft" "$ROOT/.gpu/bin/"
# the CUDA runtime the binaries were linked with (the GPU machine's may be another version)
ldd "$src/bench_soft" | awk '/libcudart/ {print $3}' | while read -r lib; do cp -L "$lib" "$ROOT/.gpu/lib/"; done
# the checkout that built them (BIN_DIR may lie in another clone, e.g. a fresh CI clone)
built="$(git -C "$src" rev-parse --show-toplevel 2>/dev/null || echo "$ROOT")"
git -C "$built" rev-parse HEAD >"$ROOT/.gpu/commit"
if [ -n "$(git -C "$built" status --porcelain --untracked-files=no)" ]; then
  echo "(with uncommitted changes in the working tree)" >>"$ROOT/.gpu/commit"
fi
exclude="$(git -C "$ROOT" rev-parse --git-path info/exclude)"
case "$exclude" in /*) ;; *) exclude="$ROOT/$exclude" ;; esac
mkdir -p "$(dirname "$exclude")"
grep -qx '/.gpu/' "$exclude" 2>/dev/null || echo '/.gpu/' >>"$exclude"
echo "gpu_prepare: $(ls "$ROOT/.gpu/bin" | wc -l) executables and $(ls "$ROOT/.gpu/lib" | tr '\n' ' ')in .gpu ($(du -sh "$ROOT/.gpu" | cut -f1)), commit $(head -c 12 "$ROOT/.gpu/commit")"
