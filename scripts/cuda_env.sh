# Sourced by scripts/bootstrap.sh and scripts/cuda_check.sh: where nvcc is.
# find_nvcc prints the path of nvcc (PATH first, then $CUDA_HOME, $CUDA_PATH, /usr/local/cuda)
# and fails when there is none.
find_nvcc() {
  if command -v nvcc >/dev/null 2>&1; then command -v nvcc; return 0; fi
  local d
  for d in "${CUDA_HOME:-}" "${CUDA_PATH:-}" /usr/local/cuda; do
    if [ -n "$d" ] && [ -x "$d/bin/nvcc" ]; then echo "$d/bin/nvcc"; return 0; fi
  done
  return 1
}
