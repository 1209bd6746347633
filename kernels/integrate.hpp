#pragma once
/// \file integrate.hpp
/// Velocity-Verlet integration of the soft-sphere engine, split around the force pass:
///   kick_drift: v <- s v + a dt/2 (s: the rescaling factor from the last step), x <- x + v dt,
///               wrap into [0, L); returns the largest squared displacement since the last
///               neighbour-list build (the only scalar the host reads every step);
///   kick:       v <- v + a dt/2 and per-species sums of m |v|^2 and of m v (on the device).
#include <Kokkos_Core.hpp>

#include "kernels/array_reduce.hpp"
#include "kernels/neighbor.hpp"

namespace granmix::kernels {

template <class ExecSpace, class PosView, class MemSpace>
double kick_drift(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z, const PosView& vx,
                  const PosView& vy, const PosView& vz, const PosView& ax, const PosView& ay, const PosView& az,
                  const PosView& xr, const PosView& yr, const PosView& zr,
                  const Kokkos::View<double*, MemSpace>& state, int scale_index, double dt, double L) {
  const double half = 0.5 * dt, invL = 1.0 / L;
  double worst = 0.0;
  Kokkos::parallel_reduce(
      "granmix::soft::kick_drift", Kokkos::RangePolicy<ExecSpace>(exec, 0, static_cast<int>(x.extent(0))),
      KOKKOS_LAMBDA(const int i, double& w) {
        const double s = state(scale_index);
        const double ux = s * vx(i) + ax(i) * half, uy = s * vy(i) + ay(i) * half, uz = s * vz(i) + az(i) * half;
        vx(i) = ux;
        vy(i) = uy;
        vz(i) = uz;
        // A particle moves far less than L per step (the skin check guarantees it), so one
        // conditional shift wraps it; a tiny negative coordinate can round to exactly L.
        double px = x(i) + ux * dt, py = y(i) + uy * dt, pz = z(i) + uz * dt;
        px = px < 0 ? px + L : (px >= L ? px - L : px);
        py = py < 0 ? py + L : (py >= L ? py - L : py);
        pz = pz < 0 ? pz + L : (pz >= L ? pz - L : pz);
        x(i) = px < L ? px : 0.0;
        y(i) = py < L ? py : 0.0;
        z(i) = pz < L ? pz : 0.0;
        const double dx = min_image(px - xr(i), L, invL), dy = min_image(py - yr(i), L, invL),
                     dz = min_image(pz - zr(i), L, invL);
        const double d2 = dx * dx + dy * dy + dz * dz;
        w = d2 > w ? d2 : w;
      },
      Kokkos::Max<double>(worst));
  return worst;
}

/// Sums of the kick: [s] = sum over species s of m |v|^2, then [S + 3 s + c] = sum m v_c.
inline unsigned kick_sum_count(int S) { return static_cast<unsigned>(4 * S); }

template <class PosView, class SpeciesView, class MassView>
struct Kick : ArraySum<Kick<PosView, SpeciesView, MassView>> {
  PosView vx, vy, vz, ax, ay, az;
  SpeciesView species;
  MassView mass;
  double half;
  int S;
  explicit Kick(unsigned n) : ArraySum<Kick>(n) {}
  KOKKOS_INLINE_FUNCTION void contribute(const int i, double* sums) const {
    const double ux = vx(i) + ax(i) * half, uy = vy(i) + ay(i) * half, uz = vz(i) + az(i) * half;
    vx(i) = ux;
    vy(i) = uy;
    vz(i) = uz;
    const int s = species(i);
    const double m = mass(s);
    sums[s] += m * (ux * ux + uy * uy + uz * uz);
    sums[S + 3 * s + 0] += m * ux;
    sums[S + 3 * s + 1] += m * uy;
    sums[S + 3 * s + 2] += m * uz;
  }
};

template <class ExecSpace, class PosView, class SpeciesView, class MassView, class SumView>
void kick(const ExecSpace& exec, const PosView& vx, const PosView& vy, const PosView& vz, const PosView& ax,
          const PosView& ay, const PosView& az, const SpeciesView& species, const MassView& mass, double dt, int S,
          const SumView& sums) {
  Kick<PosView, SpeciesView, MassView> k(kick_sum_count(S));
  k.vx = vx;
  k.vy = vy;
  k.vz = vz;
  k.ax = ax;
  k.ay = ay;
  k.az = az;
  k.species = species;
  k.mass = mass;
  k.half = 0.5 * dt;
  k.S = S;
  Kokkos::parallel_reduce("granmix::soft::kick", Kokkos::RangePolicy<ExecSpace>(exec, 0, static_cast<int>(vx.extent(0))),
                          k, sums);
}

}  // namespace granmix::kernels
