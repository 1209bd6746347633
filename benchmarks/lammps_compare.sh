#!/usr/bin/env bash
# Soft-sphere throughput: granmix against LAMMPS (Debian's package, pair gran/hooke, 1 MPI rank)
# on the scene of issue #5: x1 = 0.5, m1/m2 = 2, sigma1/sigma2 = R, alpha = 0.9, phi = 0.2,
# overlap 0.01 (k = 3T/(0.01 sigma12)^2 at T = 1), dt = shortest contact time / 50, no rescaling,
# smooth spheres (no tangential force), skin 0.3 sigma12 (granmix's default).
# Installs Debian's lammps package when missing. Prints particle-steps per second of both and the ratio,
# measured in the same run of this script, one after the other (quote what else was running).
# Usage: benchmarks/lammps_compare.sh [N=32768] [R=1] [STEPS=2000] [THREADS=1]
set -euo pipefail
N="${1:-32768}"; R="${2:-1}"; STEPS="${3:-2000}"; THREADS="${4:-1}"
# each argument checked before anything runs ("abc" gave a Python traceback, STEPS = 0 a
# ZeroDivisionError after both programs had run, N = 0 "Aborted")
usage="usage: benchmarks/lammps_compare.sh [N=32768] [R=1] [STEPS=2000] [THREADS=1]"
[[ "$N" =~ ^[0-9]+$ ]] && [ "$N" -ge 2 ] && [ "$N" -le 2147483647 ] || { echo "N = '$N' must be an integer in [2, 2147483647]; $usage" >&2; exit 2; }
[[ "$R" =~ ^([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?$ ]] && python3 -c "import sys; r=float(sys.argv[1]); sys.exit(0 if 0 < r <= 1e100 else 1)" "$R" || { echo "R = '$R' must be a number in (0, 1e100]; $usage" >&2; exit 2; }
[[ "$STEPS" =~ ^[0-9]+$ ]] && [ "$STEPS" -ge 1 ] || { echo "STEPS = '$STEPS' must be an integer >= 1; $usage" >&2; exit 2; }
[[ "$THREADS" =~ ^[0-9]+$ ]] && [ "$THREADS" -ge 1 ] && [ "$THREADS" -le 512 ] || { echo "THREADS = '$THREADS' must be an integer in [1, 512]; $usage" >&2; exit 2; }
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${GRANMIX_BUILD:-$ROOT/build}/bin"
BENCH="$BIN/bench_soft"
[ -x "$BENCH" ] && [ -x "$BIN/write_lammps_data" ] || { echo "build first: bash scripts/test.sh" >&2; exit 1; }
if ! command -v lmp >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq lammps >/dev/null || {
    $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq lammps >/dev/null; }
fi
WORK="$(mktemp -d)"; trap 'rm -rf "$WORK"' EXIT
# The same physical parameters as granmix (physics/spring_dashpot.hpp): sigma2 = m2 = 1, sigma1 = R, m1 = 2,
# n from phi, k = 3 T/(overlap sigma12)^2, beta from alpha, gamma_n (LAMMPS: force = m_eff gamma_n v_n)
# set for the 1-2 pair: gamma_n = 2 beta sqrt(k/m_eff12); dt = min_ij t_c / 50.
read -r L K GAMMA DT CUT < <(python3 - "$N" "$R" <<'PY'
import math, sys
N, R = int(sys.argv[1]), float(sys.argv[2])
phi, x1, m1, m2, s1, s2, alpha, overlap = 0.2, 0.5, 2.0, 1.0, R, 1.0, 0.9, 0.01
n = 6 * phi / (math.pi * (x1 * s1**3 + (1 - x1) * s2**3))
L = (N / n) ** (1 / 3)
s12 = 0.5 * (s1 + s2)
k = 3.0 / (overlap * s12) ** 2
beta = -math.log(alpha) / math.sqrt(math.pi**2 + math.log(alpha)**2)
m12 = m1 * m2 / (m1 + m2)
gamma = 2 * beta * math.sqrt(k / m12)
tc = min(math.pi / (math.sqrt(k / m) * math.sqrt(1 - beta**2)) for m in (m1 / 2, m2 / 2, m12))
print(L, k, gamma, tc / 50, 0.3 * s12)
PY
)
cat > "$WORK/in.gran" <<LMP
units lj
atom_style sphere
boundary p p p
comm_modify vel yes
read_data data.gran
pair_style gran/hooke $K 0.0 $GAMMA 0.0 0.0 0
pair_coeff * *
neighbor $CUT bin
neigh_modify delay 0 every 1 check yes
fix 1 all nve/sphere
timestep $DT
thermo 1000
run 200
run $STEPS
LMP
echo "scene: N = $N, sigma1/sigma2 = $R, $STEPS steps, $THREADS thread(s); load: $(cut -d' ' -f1-3 /proc/loadavg)"
"$BIN/write_lammps_data" "$N" "$R" "$WORK/data.gran"  # the same initial state as bench_soft
( cd "$WORK" && OMP_NUM_THREADS=1 lmp -in in.gran -log log.lammps > out.txt 2>&1 ) || { tail -20 "$WORK/out.txt"; exit 1; }
LOOP=$(grep "^Loop time" "$WORK/log.lammps" | tail -1)
LT=$(echo "$LOOP" | awk '{print $4}')
LAMMPS_RATE=$(python3 -c "print($N * $STEPS / $LT)")
echo "LAMMPS  gran/hooke: $LOOP -> $(printf '%.3g' "$LAMMPS_RATE") particle-steps/s"
G=$(OMP_PROC_BIND=false "$BENCH" --N "$N" --size-ratio "$R" --steps "$STEPS" --kokkos-threads="$THREADS")
echo "granmix soft:       $G"
GR=$(echo "$G" | python3 -c "import json,sys; print(json.load(sys.stdin)['particle_steps_per_second'])")
python3 -c "print('ratio granmix / LAMMPS = %.2f (granmix %d thread(s), LAMMPS 1 rank)' % ($GR / $LAMMPS_RATE, $THREADS))"
