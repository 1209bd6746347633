#!/usr/bin/env bash
# The GPU run of issue #5, on the GPU machine (the device tool), from the executables that
# scripts/gpu_prepare.sh put into .gpu/: bench_soft's throughput on the issue's scene at
# N = 10^6 and 10^7, then every CUDA kernel test (binary, sigma1/sigma2 = 1, phi = 0.2, overlap 0.01,
# 50 steps per contact, no rescaling; the host builds the initial state, which takes about a
# minute at 10^7). Everything goes to stdout and to $OUT/gpu_run.log (the device tool returns
# it as the run goes, also when the call is cut off); a failure does not stop the rest. Exit
# status: 0 when both benchmarks ran and every test passed. Not yet timed on a GPU: the first
# launch of each binary JIT-compiles its sm_80 PTX for the GPU (kept in the CUDA cache between
# the binaries, which share most kernels), so the benchmarks go first.
#
#   device run: command="bash scripts/gpu_run.sh", carry=[".gpu"], timeout_s=600
#   GRANMIX_GPU_SIZES="1000000 10000000" (default) to change the sizes.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
G="$ROOT/.gpu"
out="${OUT:-$G}"
mkdir -p "$out"
log="$out/gpu_run.log"
if [ ! -x "$G/bin/bench_soft" ]; then
  echo "gpu_run: no executables in $G: run scripts/gpu_prepare.sh on the CPU machine and carry .gpu" | tee "$log"
  exit 1
fi
export LD_LIBRARY_PATH="$G/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export CUDA_CACHE_MAXSIZE=2147483648  # keep the JIT-compiled kernels between the binaries' runs
status=0
exec > >(tee "$log") 2>&1
{
  echo "gpu_run: executables of commit $(cat "$G/commit")"
  date -u
  nvidia-smi --query-gpu=name,memory.total,driver_version,compute_cap --format=csv 2>&1 || echo "(no nvidia-smi)"
  for N in ${GRANMIX_GPU_SIZES:-1000000 10000000}; do
    steps=500
    [ "$N" -ge 5000000 ] && steps=100
    echo "== bench_soft --N $N --steps $steps --warmup 20 --repeat 3"
    s=$SECONDS
    timeout 400 "$G/bin/bench_soft" --N "$N" --steps "$steps" --warmup 20 --repeat 3 --mode-calls 5 2>&1
    rc=$?
    echo "== bench_soft N = $N: exit $rc, $((SECONDS - s)) s"
    [ "$rc" -eq 0 ] || status=1
  done
  for t in "$G"/bin/*_cuda; do
    echo "== $(basename "$t")"
    s=$SECONDS
    timeout 300 "$t" --gtest_brief=1 2>&1
    rc=$?
    echo "== $(basename "$t"): exit $rc, $((SECONDS - s)) s"
    [ "$rc" -eq 0 ] || status=1
  done
  echo "gpu_run: exit $status"
}
exit "$status"
