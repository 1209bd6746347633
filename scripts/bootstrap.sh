#!/usr/bin/env bash
# granmix dependency bootstrap for Debian 12 (run as root, or with sudo available).
# Idempotent and non-interactive:
#   1. installs the Debian packages granmix needs (apt-get update only when one is missing);
#   2. builds Kokkos (OpenMP + Serial) once from Debian's *source* package `trilinos`
#      into .cache/kokkos-install in the checkout (git-ignored), unless GRANMIX_KOKKOS_ROOT
#      or Kokkos_ROOT points at a Kokkos of the user's own;
#   3. configures and builds granmix into build/ (build/bin/granmix).
# Environment: GRANMIX_BUILD_TYPE (default Release), GRANMIX_JOBS (default nproc),
#              Kokkos_ROOT / GRANMIX_KOKKOS_ROOT (use this Kokkos instead of building one).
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

KOKKOS_PREFIX="$CACHE/kokkos-install"
KOKKOS_ROOT_USE="${GRANMIX_KOKKOS_ROOT:-${Kokkos_ROOT:-}}"
if [ -z "$KOKKOS_ROOT_USE" ]; then
  KOKKOS_ROOT_USE="$KOKKOS_PREFIX"
  if [ ! -f "$KOKKOS_PREFIX/.granmix-complete" ]; then
    mkdir -p "$CACHE/kokkos-src"
    cd "$CACHE/kokkos-src"
    if ! ls trilinos_*.orig.tar.* >/dev/null 2>&1; then
      ensure_deb_src
      log "downloading Debian's trilinos source package (only packages/kokkos is extracted)"
      apt-get source --download-only -qq trilinos >/dev/null
    fi
    orig="$(ls trilinos_*.orig.tar.* | head -n1)"
    if [ ! -d kokkos ]; then
      log "extracting packages/kokkos from $orig"
      rm -rf extract && mkdir extract
      tar -xf "$orig" -C extract --wildcards '*/packages/kokkos/*'
      mv extract/*/packages/kokkos kokkos && rm -rf extract
    fi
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

# ---------------------------------------------------------------- 3. granmix
cd "$ROOT"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE" -DKokkos_ROOT="$KOKKOS_ROOT_USE" >/dev/null
cmake --build build -j "$JOBS"
