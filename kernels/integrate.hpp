#pragma once
/// \file integrate.hpp
/// Velocity-Verlet integration of the soft-sphere engine: one particle pass per step.
/// Between steps the velocity View holds the half-step velocity v(t - dt/2) (the second
/// half-kick of the previous step is not stored: contact_forces computes its kinetic sums from
/// v + a dt/2 on the fly), so the pass completes it and starts the next one:
///   u = v + a dt/2 * complete   (the full-step velocity v(t); complete = 0 when v already is it)
///   v <- s u + a dt/2           (s: the rescaling factor of the last step, read on the device)
///   x <- x + v dt, wrapped into [0, L)
/// and returns the largest |v|^2 of the new half-step velocities (NaN if any is NaN): the host
/// bounds every displacement since the last neighbour-list build by the sum of sqrt(max |v|^2) dt
/// (the only scalar it reads every step; no reference positions are stored or read).
#include <Kokkos_Core.hpp>

#include "kernels/array_reduce.hpp"
#include "kernels/neighbor.hpp"

namespace granmix::kernels {

template <class ExecSpace, class PosView, class MemSpace>
double kick_drift(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z, const PosView& vx,
                  const PosView& vy, const PosView& vz, const PosView& ax, const PosView& ay, const PosView& az,
                  const Kokkos::View<double*, MemSpace>& state, int scale_index, double dt, double L,
                  double complete = 0.0) {
  const double half = 0.5 * dt;
  const int n = static_cast<int>(x.extent(0)), chunk = host_chunk<ExecSpace>();
  double worst = 0.0;
  Kokkos::parallel_reduce(
      "granmix::soft::kick_drift", Kokkos::RangePolicy<ExecSpace>(exec, 0, (n + chunk - 1) / chunk),
      KOKKOS_LAMBDA(const int c, double& w) {
        const double s = state(scale_index);
        const int i0 = c * chunk, i1 = i0 + chunk < n ? i0 + chunk : n;
        double wc = w;  // a register, not the reduction slot, inside the chunk
        for (int i = i0; i < i1; ++i) {
          const double axi = ax(i), ayi = ay(i), azi = az(i);
          // Second half-kick of the last step (not stored), then the first one of this step.
          const double fx = vx(i) + axi * complete, fy = vy(i) + ayi * complete, fz = vz(i) + azi * complete;
          const double ux = s * fx + axi * half, uy = s * fy + ayi * half, uz = s * fz + azi * half;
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
          const double u2 = ux * ux + uy * uy + uz * uz;
          wc = (u2 > wc || u2 != u2) ? u2 : wc;  // keeps a NaN
        }
        w = wc;
      },
      Kokkos::Max<double>(worst));
  return worst;
}

}  // namespace granmix::kernels
