#pragma once
/// \file integrate.hpp
/// Velocity-Verlet integration of the soft-sphere engine. Between steps the velocity View holds
/// the half-step velocity v(t - dt/2) (the second half-kick of the previous step is not stored:
/// the kinetic sums of v + a dt/2 are computed where the accelerations are), so a step completes
/// it and starts the next one:
///   u = v + a dt/2 * complete   (the full-step velocity v(t); complete = 0 when v already is it)
///   v <- s u + a dt/2 = s v + a (s complete + dt/2)   (s: the last step's rescaling factor)
///   x <- x + v dt, wrapped into [0, L)
/// Only the particles of the touched list (those with a force at the last step) have a != 0, so
/// the step is two passes: kick_drift over every particle streams x and v only (v <- s v,
/// x <- x + v dt), and touched_kick adds a (s complete + dt/2) to v and its dt multiple to x for
/// the touched ones. Both write into a step-sum View (step_sum_count(S) doubles): the largest
/// |v|^2 (NaN if any is NaN or Inf; the host bounds every displacement since the last
/// neighbour-list build by the sum of sqrt(max |v|^2) dt, the one scalar it reads every step) and
/// the kinetic sums of the new v (kick_drift: of s v; touched_kick: the change its kick makes).
#include <Kokkos_Core.hpp>
#include <utility>

#include "kernels/array_reduce.hpp"
#include "kernels/neighbor.hpp"

// On host compilers with OpenMP (the OpenMP backend), `omp simd` lets the loop below vectorise
// with its reductions (reordering a max is exact; the sums are kinetic sums of one chunk).
#if defined(_OPENMP) && !defined(__CUDACC__)
#define GRANMIX_KICK_DRIFT_SIMD \
  _Pragma("omp simd reduction(max : wc) reduction(+ : bad, ke, mx, my, mz)")
#else
#define GRANMIX_KICK_DRIFT_SIMD
#endif

namespace granmix::kernels {

/// Layout of a step-sum block: [0] largest |v|^2, then the kinetic sums in contact_forces'
/// layout (S sums of m |v|^2, then 3 S momentum components).
inline unsigned step_sum_count(int S) { return static_cast<unsigned>(1 + 4 * S); }

/// Pass 1 of a step, every particle: v <- s v, x <- x + v dt (wrapped); the largest |v|^2 and
/// the per-species kinetic sums of the new v. Particles are in bin order, species by species, so
/// a work item of `chunk` particles holds one species (rarely two: then it takes the slow path).
template <class PosView, class SpeciesView, class MassView, class MemSpace>
struct KickDrift : ArraySum<KickDrift<PosView, SpeciesView, MassView, MemSpace>, true> {
  PosView x, y, z, vx, vy, vz;
  SpeciesView species;
  MassView mass;
  Kokkos::View<double*, MemSpace> state;
  int scale_index, S, n, chunk;
  double dt, L;

  KickDrift(unsigned count) : ArraySum<KickDrift, true>(count) {}

  KOKKOS_FORCEINLINE_FUNCTION void contribute(const int c, double* sums) const {
    const double s = state(scale_index);
    const int i0 = c * chunk, i1 = i0 + chunk < n ? i0 + chunk : n;
    if (i0 >= i1) return;
    const int s0 = species(i0);
    if (species(i1 - 1) == s0) {
      run(i0, i1, s0, s, sums);
    } else {
      int a = i0;
      for (int i = i0 + 1; i <= i1; ++i)
        if (i == i1 || species(i) != species(a)) {
          run(a, i, species(a), s, sums);
          a = i;
        }
    }
  }

  /// Particles [i0, i1), all of species sp.
  KOKKOS_FORCEINLINE_FUNCTION void run(const int i0, const int i1, const int sp, const double s,
                                       double* sums) const {
    // Raw pointers to distinct contiguous arrays (no store can alias a later load) and the
    // captured scalars in registers: the loop vectorises.
    double* KOKKOS_RESTRICT qx = x.data();
    double* KOKKOS_RESTRICT qy = y.data();
    double* KOKKOS_RESTRICT qz = z.data();
    double* KOKKOS_RESTRICT wx = vx.data();
    double* KOKKOS_RESTRICT wy = vy.data();
    double* KOKKOS_RESTRICT wz = vz.data();
    const double step = dt, side = L, m = mass(sp);
    double wc = 0.0, bad = 0.0, ke = 0.0, mx = 0.0, my = 0.0, mz = 0.0;
    GRANMIX_KICK_DRIFT_SIMD
    for (int i = i0; i < i1; ++i) {
      const double ux = s * wx[i], uy = s * wy[i], uz = s * wz[i];
      wx[i] = ux;
      wy[i] = uy;
      wz[i] = uz;
      // A particle moves far less than L per step (the skin check guarantees it), so one
      // conditional shift wraps it; a tiny negative coordinate can round to exactly L.
      // Selects, not branches: the loop has none but its own.
      double px = qx[i] + ux * step, py = qy[i] + uy * step, pz = qz[i] + uz * step;
      px += px < 0 ? side : 0.0;
      py += py < 0 ? side : 0.0;
      pz += pz < 0 ? side : 0.0;
      px -= px >= side ? side : 0.0;
      py -= py >= side ? side : 0.0;
      pz -= pz >= side ? side : 0.0;
      qx[i] = px < side ? px : 0.0;
      qy[i] = py < side ? py : 0.0;
      qz[i] = pz < side ? pz : 0.0;
      const double u2 = ux * ux + uy * uy + uz * uz;
      wc = wc > u2 ? wc : u2;
      bad += u2 * 0.0;  // NaN once any |v|^2 is NaN or Inf
      ke += u2;
      mx += ux;
      my += uy;
      mz += uz;
    }
    const double w = bad == 0.0 ? wc : bad;
    sums[0] = (w > sums[0] || w != w) ? w : sums[0];
    sums[1 + sp] += m * ke;
    sums[1 + S + 3 * sp + 0] += m * mx;
    sums[1 + S + 3 * sp + 1] += m * my;
    sums[1 + S + 3 * sp + 2] += m * mz;
  }
};

/// Pass 1 of a step (see the file comment) into `out`, a step-sum block (step_sum_count(S)).
template <class ExecSpace, class PosView, class SpeciesView, class MassView, class MemSpace, class SumView>
void kick_drift(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z, const PosView& vx,
                const PosView& vy, const PosView& vz, const SpeciesView& species, const MassView& mass,
                const Kokkos::View<double*, MemSpace>& state, int scale_index, double dt, double L, int S,
                const SumView& out) {
  KickDrift<PosView, SpeciesView, MassView, MemSpace> f(step_sum_count(S));
  f.x = x;
  f.y = y;
  f.z = z;
  f.vx = vx;
  f.vy = vy;
  f.vz = vz;
  f.species = species;
  f.mass = mass;
  f.state = state;
  f.scale_index = scale_index;
  f.S = S;
  f.n = static_cast<int>(x.extent(0));
  f.chunk = host_chunk<ExecSpace>();
  f.dt = dt;
  f.L = L;
  Kokkos::parallel_reduce("granmix::soft::kick_drift",
                          Kokkos::RangePolicy<ExecSpace>(exec, 0, (f.n + f.chunk - 1) / f.chunk), f, out);
}

/// Pass 2 of a step, the touched particles list(t), t < count(): v += a (s complete + dt/2),
/// x += that dt (wrapped); into the step-sum block: the largest new |v|^2 and the change of the
/// kinetic sums. `launch` >= count() work items are started (the host may not know count).
template <class PosView, class SpeciesView, class MassView, class MemSpace>
struct TouchedKick : ArraySum<TouchedKick<PosView, SpeciesView, MassView, MemSpace>, true> {
  PosView x, y, z, vx, vy, vz, ax, ay, az;
  SpeciesView species;
  MassView mass;
  Kokkos::View<double*, MemSpace> state;
  Kokkos::View<int*, MemSpace> list;
  Kokkos::View<int, MemSpace> count;
  int scale_index, S;
  double dt, L, complete;

  TouchedKick(unsigned n) : ArraySum<TouchedKick, true>(n) {}

  KOKKOS_FORCEINLINE_FUNCTION void contribute(const int t, double* sums) const {
    if (t >= count()) return;
    const int i = list(t), sp = species(i);
    const double f = state(scale_index) * complete + 0.5 * dt, m = mass(sp);
    const double ox = vx(i), oy = vy(i), oz = vz(i);
    const double ux = ox + ax(i) * f, uy = oy + ay(i) * f, uz = oz + az(i) * f;
    vx(i) = ux;
    vy(i) = uy;
    vz(i) = uz;
    double p[3] = {x(i) + ax(i) * f * dt, y(i) + ay(i) * f * dt, z(i) + az(i) * f * dt};
    for (int k = 0; k < 3; ++k) {
      p[k] += p[k] < 0 ? L : 0.0;
      p[k] -= p[k] >= L ? L : 0.0;
      p[k] = p[k] < L ? p[k] : 0.0;
    }
    x(i) = p[0];
    y(i) = p[1];
    z(i) = p[2];
    const double u2 = ux * ux + uy * uy + uz * uz;
    sums[0] = (u2 > sums[0] || u2 != u2) ? u2 : sums[0];
    sums[1 + sp] += m * (u2 - (ox * ox + oy * oy + oz * oz));
    sums[1 + S + 3 * sp + 0] += m * (ux - ox);
    sums[1 + S + 3 * sp + 1] += m * (uy - oy);
    sums[1 + S + 3 * sp + 2] += m * (uz - oz);
  }
};

template <class ExecSpace, class PosView, class SpeciesView, class MassView, class MemSpace, class SumView>
void touched_kick(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z, const PosView& vx,
                  const PosView& vy, const PosView& vz, const PosView& ax, const PosView& ay, const PosView& az,
                  const SpeciesView& species, const MassView& mass, const Kokkos::View<double*, MemSpace>& state,
                  int scale_index, const Kokkos::View<int*, MemSpace>& list, const Kokkos::View<int, MemSpace>& count,
                  int launch, double dt, double L, double complete, int S, const SumView& out) {
  TouchedKick<PosView, SpeciesView, MassView, MemSpace> f(step_sum_count(S));
  f.x = x;
  f.y = y;
  f.z = z;
  f.vx = vx;
  f.vy = vy;
  f.vz = vz;
  f.ax = ax;
  f.ay = ay;
  f.az = az;
  f.species = species;
  f.mass = mass;
  f.state = state;
  f.list = list;
  f.count = count;
  f.scale_index = scale_index;
  f.S = S;
  f.dt = dt;
  f.L = L;
  f.complete = complete;
  Kokkos::parallel_reduce("granmix::soft::touched_kick", Kokkos::RangePolicy<ExecSpace>(exec, 0, launch), f, out);
}

}  // namespace granmix::kernels
