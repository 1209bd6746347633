#!/usr/bin/env bash
# granmix dependency bootstrap for Debian 12 (run as root, or with sudo available).
# Idempotent and non-interactive:
#   1. installs the Debian packages granmix needs (apt-get update only when one is missing);
#   2. builds Kokkos (OpenMP + Serial) once from Debian's *source* package `trilinos`
#      into .cache/kokkos-install in the checkout (git-ignored), unless GRANMIX_KOKKOS_ROOT
#      or Kokkos_ROOT points at a Kokkos of the user's own;
#   2b. with GRANMIX_CUDA_CHECK=auto|1 and nvcc found: also builds Kokkos (CUDA + Serial) once
#      into .cache/kokkos-cuda-install, for the CUDA compile check (scripts/cuda_check.sh);
#   3. configures and builds granmix into build/ (build/bin/granmix).
# Environment: GRANMIX_BUILD_TYPE (default Release), GRANMIX_JOBS (default nproc),
#              Kokkos_ROOT / GRANMIX_KOKKOS_ROOT (use this Kokkos instead of building one),
#              GRANMIX_CUDA_CHECK (0 default, auto, 1), GRANMIX_CUDA_ARCH, GRANMIX_KOKKOS_CUDA_ROOT
#              (see 2b).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CACHE="$ROOT/.cache"
JOBS="${GRANMIX_JOBS:-$(nproc)}"
BUILD_TYPE="${GRANMIX_BUILD_TYPE:-Release}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive

log() { printf '[bootstrap] %s\n' "$*" >&2; }

# ---------------------------------------------------------------- 1. Debian packages
PACKAGES=(g++ cmake ninja-build pkg-config dpkg-dev xz-utils
          libeigen3-dev libfftw3-dev libhdf5-dev libgtest-dev libbenchmark-dev
          libcli11-dev libtomlplusplus-dev python3 python3-matplotlib python3-h5py python3-numpy)
missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ "${#missing[@]}" -gt 0 ]; then
  log "installing: ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# ---------------------------------------------------------------- 2. Kokkos
# A deb-src entry is derived at run time from the machine's own Debian sources
# (same URIs, suites and components), so no registry host is written anywhere.
ensure_deb_src() {
  local src=/etc/apt/sources.list.d/granmix-deb-src.sources
  if [ -f "$src" ] || grep -rqs '^[[:space:]]*deb-src\|^Types:.*deb-src' /etc/apt/sources.list /etc/apt/sources.list.d/ 2>/dev/null; then
    return 0
  fi
  local tmp; tmp="$(mktemp)"
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then
    # deb822 format: copy each stanza whose Types has "deb", as Types: deb-src.
    sed -e 's/^Types:.*/Types: deb-src/' /etc/apt/sources.list.d/debian.sources > "$tmp"
  elif [ -f /etc/apt/sources.list ]; then
    # one-line format: turn every "deb URI suite comps" into "deb-src URI suite comps".
    src=/etc/apt/sources.list.d/granmix-deb-src.list
    grep -E '^[[:space:]]*deb[[:space:]]' /etc/apt/sources.list | sed -E 's/^[[:space:]]*deb[[:space:]]/deb-src /' > "$tmp"
  else
    log "no Debian sources file found to derive a deb-src entry from"; exit 1
  fi
  log "adding a deb-src entry derived from the machine's Debian sources ($src)"
  $SUDO cp "$tmp" "$src"; rm -f "$tmp"
  $SUDO apt-get update -qq
}

# Debian's trilinos source package, unpacked once: only packages/kokkos (Kokkos 3.4.1 in Debian 12)
# goes to .cache/kokkos-src/kokkos.
ensure_kokkos_source() {
  mkdir -p "$CACHE/kokkos-src"
  cd "$CACHE/kokkos-src"
  if ! ls trilinos_*.orig.tar.* >/dev/null 2>&1; then
    ensure_deb_src
    log "downloading Debian's trilinos source package (only packages/kokkos is extracted)"
    apt-get source --download-only -qq trilinos >/dev/null
  fi
  local orig; orig="$(ls trilinos_*.orig.tar.* | head -n1)"
  if [ ! -d kokkos ]; then
    log "extracting packages/kokkos from $orig"
    rm -rf extract && mkdir extract
    tar -xf "$orig" -C extract --wildcards '*/packages/kokkos/*'
    mv extract/*/packages/kokkos kokkos && rm -rf extract
  fi
  cd "$ROOT"
}

KOKKOS_PREFIX="$CACHE/kokkos-install"
KOKKOS_ROOT_USE="${GRANMIX_KOKKOS_ROOT:-${Kokkos_ROOT:-}}"
if [ -z "$KOKKOS_ROOT_USE" ]; then
  KOKKOS_ROOT_USE="$KOKKOS_PREFIX"
  if [ ! -f "$KOKKOS_PREFIX/.granmix-complete" ]; then
    ensure_kokkos_source
    cd "$CACHE/kokkos-src"
    log "building Kokkos (OpenMP + Serial) into $KOKKOS_PREFIX"
    cmake -S kokkos -B kokkos-build -G Ninja \
      -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_STANDARD=17 -DCMAKE_CXX_COMPILER=g++ \
      -DKokkos_ENABLE_OPENMP=ON -DKokkos_ENABLE_SERIAL=ON -DKokkos_ENABLE_TESTS=OFF \
      -DCMAKE_INSTALL_PREFIX="$KOKKOS_PREFIX" >/dev/null
    cmake --build kokkos-build -j "$JOBS" >/dev/null
    cmake --install kokkos-build >/dev/null
    touch "$KOKKOS_PREFIX/.granmix-complete"
    cd "$ROOT"
  fi
fi

# ---------------------------------------------------------------- 2b. Kokkos with CUDA (optional)
# For the CUDA compile check (scripts/cuda_check.sh): Kokkos (CUDA + Serial) built once into
# .cache/kokkos-cuda-install from a patched copy of the same source, when GRANMIX_CUDA_CHECK is
# "auto" (only if nvcc is found) or "1" (nvcc required); "0" (the default here) skips it. Only the
# compiler is needed, no GPU. GRANMIX_CUDA_ARCH (default AMPERE80) is the Kokkos_ARCH_* to build for;
# GRANMIX_KOKKOS_CUDA_ROOT=/path/to/a/CUDA/Kokkos uses that one instead (nothing is built).
# Kokkos 3.4.1 predates CUDA 12/13; three small source changes, each guarded by the nvcc version
# and each failing loudly if its pattern is not found:
#   (a) CUDA >= 12 dropped sm_35: nvcc_wrapper's default arch becomes sm_80 (CMake's compiler
#       check runs nvcc_wrapper before Kokkos adds its -arch flag);
#   (b) CUDA >= 13: Kokkos' CUDA half type (Kokkos_Cuda_Half.hpp, on __half) no longer compiles;
#       KOKKOS_IMPL_HALF_TYPE_DEFINED is defined in the generated KokkosCore_config.h, so it is
#       skipped in Kokkos' own sources and in every code that includes the installed headers
#       (nothing in Kokkos core/containers/algorithms uses half_t);
#   (c) CUDA >= 13: cudaMemPrefetchAsync takes a cudaMemLocation and a flags argument.
# And one for running on a GPU newer than the build's arch (Kokkos 3.4.1 has no Hopper arch:
# AMPERE80 code is sm_80 machine code plus compute_80 PTX, which the driver compiles for an H100):
#   (d) Kokkos::Cuda::initialize aborts unless the kernels' compute capability has the device's
#       major version; it now aborts only for kernels newer than the device (CUDA's own rule).
# The install's marker .granmix-complete names the patch set; another set rebuilds it.
source "$ROOT/scripts/cuda_env.sh"  # find_nvcc

# Replace `old` by `new` in a file exactly once; exit with a message if `old` is not there.
patch_once() {
  python3 - "$@" <<'PY'
import sys
path, old, new, what = sys.argv[1:5]
text = open(path).read()
if text.count(old) != 1:
    sys.exit(f"[bootstrap] CUDA patch '{what}': expected exactly one match of {old!r} in {path}, found {text.count(old)}")
open(path, "w").write(text.replace(old, new))
PY
}

KOKKOS_CUDA_PREFIX="$CACHE/kokkos-cuda-install"
KOKKOS_CUDA_PATCHES="granmix CUDA patches a-d"  # the marker's content; change it with the patches
CUDA_CHECK="${GRANMIX_CUDA_CHECK:-0}"
case "$CUDA_CHECK" in 0|1|auto) ;; *) log "GRANMIX_CUDA_CHECK must be 0, 1 or auto (is '$CUDA_CHECK')"; exit 1 ;; esac
NVCC=""
if [ "$CUDA_CHECK" != "0" ]; then
  if NVCC="$(find_nvcc)"; then
    export PATH="$(dirname "$NVCC"):$PATH"
  elif [ "$CUDA_CHECK" = "1" ]; then
    log "GRANMIX_CUDA_CHECK=1 but no nvcc found (PATH, CUDA_HOME, CUDA_PATH, /usr/local/cuda)"; exit 1
  else
    log "no nvcc found: the CUDA Kokkos build and compile check are skipped"
  fi
fi
if [ -n "$NVCC" ] && [ -z "${GRANMIX_KOKKOS_CUDA_ROOT:-}" ] &&
  ! grep -qxF "$KOKKOS_CUDA_PATCHES" "$KOKKOS_CUDA_PREFIX/.granmix-complete" 2>/dev/null; then
  cuda_version="$("$NVCC" --version | sed -n 's/.*release \([0-9][0-9]*\)\.\([0-9][0-9]*\).*/\1.\2/p' | head -n1)"
  cuda_major="${cuda_version%%.*}"
  if [ -z "$cuda_major" ]; then log "cannot read the CUDA version from $NVCC --version"; exit 1; fi
  ensure_kokkos_source
  cd "$CACHE/kokkos-src"
  t0=$SECONDS
  log "building Kokkos (CUDA $cuda_version + Serial, ${GRANMIX_CUDA_ARCH:-AMPERE80}) into $KOKKOS_CUDA_PREFIX"
  rm -rf kokkos-cuda kokkos-cuda-build "$KOKKOS_CUDA_PREFIX"
  cp -a kokkos kokkos-cuda
  if [ "$cuda_major" -ge 12 ]; then
    patch_once kokkos-cuda/bin/nvcc_wrapper 'default_arch="sm_35"' 'default_arch="sm_80"' "(a) nvcc_wrapper arch"
  fi
  if [ "$cuda_major" -ge 13 ]; then
    patch_once kokkos-cuda/cmake/KokkosCore_config.h.in '#define KOKKOS_CORE_CONFIG_H' \
      '#define KOKKOS_CORE_CONFIG_H
/* granmix bootstrap, CUDA >= 13: skip Kokkos_Cuda_Half.hpp (its __half type no longer compiles) */
#define KOKKOS_IMPL_HALF_TYPE_DEFINED' "(b) half type"
    patch_once kokkos-cuda/core/src/Cuda/Kokkos_CudaSpace.cpp \
      'cudaMemPrefetchAsync(ptr, bytes, space.cuda_device(),
                                        space.cuda_stream())' \
      'cudaMemPrefetchAsync(ptr, bytes,
                                        cudaMemLocation{cudaMemLocationTypeDevice,
                                                        space.cuda_device()},
                                        0 /*flags*/, space.cuda_stream())' "(c) cudaMemPrefetchAsync"
  fi
  patch_once kokkos-cuda/core/src/Cuda/Kokkos_Cuda_Instance.cpp \
    'if (compiled_major != cudaProp.major || compiled_minor > cudaProp.minor) {' \
    'if (compiled_major > cudaProp.major ||
        (compiled_major == cudaProp.major && compiled_minor > cudaProp.minor)) {' "(d) newer GPUs"
  # Only what granmix needs: no tests, no examples (core, containers and the small algorithms
  # library are Kokkos' whole build then).
  cmake -S kokkos-cuda -B kokkos-cuda-build -G Ninja \
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_STANDARD=17 \
    -DCMAKE_CXX_COMPILER="$CACHE/kokkos-src/kokkos-cuda/bin/nvcc_wrapper" \
    -DKokkos_ENABLE_CUDA=ON -DKokkos_ENABLE_SERIAL=ON -DKokkos_ENABLE_CUDA_LAMBDA=ON \
    -DKokkos_ARCH_"${GRANMIX_CUDA_ARCH:-AMPERE80}"=ON \
    -DKokkos_ENABLE_TESTS=OFF -DKokkos_ENABLE_EXAMPLES=OFF \
    -DCMAKE_INSTALL_PREFIX="$KOKKOS_CUDA_PREFIX" >/dev/null
  if [ "$cuda_major" -ge 13 ] && ! grep -q '^#define KOKKOS_IMPL_HALF_TYPE_DEFINED' kokkos-cuda-build/KokkosCore_config.h; then
    log "CUDA patch (b): KOKKOS_IMPL_HALF_TYPE_DEFINED is missing from the generated KokkosCore_config.h"; exit 1
  fi
  cmake --build kokkos-cuda-build -j "$JOBS" >/dev/null
  cmake --install kokkos-cuda-build >/dev/null
  echo "$KOKKOS_CUDA_PATCHES" >"$KOKKOS_CUDA_PREFIX/.granmix-complete"
  log "Kokkos CUDA build: $(( (SECONDS - t0) / 60 )) min $(( (SECONDS - t0) % 60 )) s"
  cd "$ROOT"
fi

# ---------------------------------------------------------------- 3. granmix
cd "$ROOT"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE" -DKokkos_ROOT="$KOKKOS_ROOT_USE" >/dev/null
cmake --build build -j "$JOBS"
