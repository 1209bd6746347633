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

// On host compilers with OpenMP (the OpenMP backend), `omp simd` lets the loop below vectorise
// with its max and sum reductions (reordering a max is exact; the sum only detects NaN/Inf).
#if defined(_OPENMP) && !defined(__CUDACC__)
#define GRANMIX_KICK_DRIFT_SIMD _Pragma("omp simd reduction(max : wc) reduction(+ : bad)")
#else
#define GRANMIX_KICK_DRIFT_SIMD
#endif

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
        // Raw pointers to distinct contiguous arrays: no store can alias a later load, so the
        // loop needs no reloads and can be vectorised.
        double* KOKKOS_RESTRICT qx = x.data();
        double* KOKKOS_RESTRICT qy = y.data();
        double* KOKKOS_RESTRICT qz = z.data();
        double* KOKKOS_RESTRICT wx = vx.data();
        double* KOKKOS_RESTRICT wy = vy.data();
        double* KOKKOS_RESTRICT wz = vz.data();
        const double* KOKKOS_RESTRICT gx = ax.data();
        const double* KOKKOS_RESTRICT gy = ay.data();
        const double* KOKKOS_RESTRICT gz = az.data();
        // Captured scalars in registers (the closure is not reloaded in the loop).
        const double h = half, c1 = complete, step = dt, side = L;
        double wc = w;      // a register, not the reduction slot, inside the chunk
        double bad = w == w ? 0.0 : w;  // NaN once any |v|^2 is NaN or Inf (u2 * 0 is NaN then)
        GRANMIX_KICK_DRIFT_SIMD
        for (int i = i0; i < i1; ++i) {
          const double axi = gx[i], ayi = gy[i], azi = gz[i];
          // Second half-kick of the last step (not stored), then the first one of this step.
          const double fx = wx[i] + axi * c1, fy = wy[i] + ayi * c1, fz = wz[i] + azi * c1;
          const double ux = s * fx + axi * h, uy = s * fy + ayi * h, uz = s * fz + azi * h;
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
          bad += u2 * 0.0;
        }
        w = bad == 0.0 ? wc : bad;  // keeps a NaN
      },
      Kokkos::Max<double>(worst));
  return worst;
}

}  // namespace granmix::kernels
