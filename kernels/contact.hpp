#pragma once
/// \file contact.hpp
/// Contact forces of the soft-sphere engine over a full neighbour list (each pair visited from
/// both sides, so no two threads write the same particle: no atomics, no races), with on-device
/// sums: new contacts per species pair, elastic energy, the contact virial, and the largest
/// overlap.
#include <Kokkos_Core.hpp>

#include "granmix/physics/spring_dashpot.hpp"
#include "kernels/array_reduce.hpp"
#include "kernels/neighbor.hpp"

namespace granmix::kernels {

/// Per-species-pair contact parameters (S x S Views).
template <class MemSpace>
struct PairTables {
  Kokkos::View<double**, MemSpace> sigma, k, gamma, cutoff;
};

/// Sums written by contact_forces (indices into the result array):
///   [0, S*S)   new contacts this step per species pair (a, b), a <= b, counted once per pair
///   S*S        elastic energy sum_pairs k delta^2/2
///   S*S + 1    virial sum_pairs F_ij . r_ij (F on i, r = r_i - r_j)
inline unsigned contact_sum_count(int S) { return static_cast<unsigned>(S * S + 2); }

template <class PosView, class SpeciesView, class MassView, class MemSpace>
struct ContactForces : ArraySum<ContactForces<PosView, SpeciesView, MassView, MemSpace>> {
  PosView x, y, z, vx, vy, vz, ax, ay, az, bx, by, bz;
  SpeciesView species;
  MassView mass;
  PairTables<MemSpace> pairs;
  Kokkos::View<int*, MemSpace> offsets, neighbors;
  Kokkos::View<double, MemSpace> max_overlap;  ///< running max of delta/sigma_ij (atomic max)
  double L, invL, dt, half;
  int S;

  ContactForces(unsigned n) : ArraySum<ContactForces>(n) {}

  KOKKOS_INLINE_FUNCTION void contribute(const int i, double* sums) const {
    const int si = species(i);
    double fx = 0, fy = 0, fz = 0, worst = 0;
    for (int e = offsets(i); e < offsets(i + 1); ++e) {
      const int j = neighbors(e);
      const int sj = species(j);
      const double sig = pairs.sigma(si, sj);
      const double rx = min_image(x(i) - x(j), L, invL), ry = min_image(y(i) - y(j), L, invL),
                   rz = min_image(z(i) - z(j), L, invL);
      const double r2 = rx * rx + ry * ry + rz * rz;
      const double dvx = vx(i) - vx(j), dvy = vy(i) - vy(j), dvz = vz(i) - vz(j);
      if (r2 >= sig * sig) {  // apart: only a pair about to touch (or just released) matters
        const double h = 0.5 * dt * sqrt(dvx * dvx + dvy * dvy + dvz * dvz) * 1.01;
        if (r2 >= (sig + h) * (sig + h)) continue;
      }
      const double r = sqrt(r2), inv_r = 1.0 / r;
      const double nx = rx * inv_r, ny = ry * inv_r, nz = rz * inv_r;
      // The dashpot sees the full-step velocity, predicted as v(t+dt/2) + a(t) dt/2 from the
      // previous accelerations (b*): without it the damping lags by dt/2, a first-order error.
      const double wx = dvx + (bx(i) - bx(j)) * half, wy = dvy + (by(i) - by(j)) * half,
                   wz = dvz + (bz(i) - bz(j)) * half;
      const double vn = wx * nx + wy * ny + wz * nz;
      const double delta = sig - r;
      // The contact force jumps at touch and at release (the dashpot term -gamma v_n does not
      // vanish at delta = 0). A sample stands for the impulse over [t - dt/2, t + dt/2]; the
      // part of that interval the contact covers, estimated from delta/|v_n|, weights it. A pair
      // within |v_n| dt/2 of touching (or of having released) gets its dashpot share too, with
      // no spring term. This makes the restitution error second order in dt instead of first.
      const double w = physics::SpringDashpot::step_fraction(delta, vn, dt);
      if (w <= 0.0) continue;
      const physics::SpringDashpot::param_type p{sig, pairs.k(si, sj), pairs.gamma(si, sj)};
      double energy = 0.0;
      const double f = w * (delta > 0 ? physics::SpringDashpot::force(p, delta, vn, energy) : -p.gamma * vn);
      fx += f * nx;
      fy += f * ny;
      fz += f * nz;
      if (delta <= 0) continue;
      const double ov = delta / sig;
      worst = ov > worst ? ov : worst;
      if (i < j) {
        sums[S * S] += energy;
        sums[S * S + 1] += f * r;
        // A new contact: separated at the previous step. The drift was x += v dt with the
        // current (half-step) velocities, so the previous separation is r - dv dt exactly.
        const double px = rx - dvx * dt, py = ry - dvy * dt, pz = rz - dvz * dt;
        if (px * px + py * py + pz * pz >= sig * sig) {
          const int a = si < sj ? si : sj, b = si < sj ? sj : si;
          sums[a * S + b] += 1.0;
        }
      }
    }
    const double inv_m = 1.0 / mass(si);
    ax(i) = fx * inv_m;
    ay(i) = fy * inv_m;
    az(i) = fz * inv_m;
    if (worst > 0) Kokkos::atomic_fetch_max(&max_overlap(), worst);
  }
};

/// Compute accelerations into ax/ay/az (bx/by/bz hold the previous ones, used to predict the
/// full-step velocity of the dashpot; a different buffer from ax/ay/az) and the contact sums into `sums` (a device View of
/// contact_sum_count(S) doubles; no host copy).
template <class ExecSpace, class PosView, class SpeciesView, class MassView, class MemSpace, class SumView>
void contact_forces(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z, const PosView& vx,
                    const PosView& vy, const PosView& vz, const PosView& ax, const PosView& ay, const PosView& az,
                    const PosView& bx, const PosView& by, const PosView& bz, const SpeciesView& species, const MassView& mass, const PairTables<MemSpace>& pairs,
                    const NeighborList<MemSpace>& list, const Kokkos::View<double, MemSpace>& max_overlap, double L,
                    double dt, int S, const SumView& sums) {
  ContactForces<PosView, SpeciesView, MassView, MemSpace> f(contact_sum_count(S));
  f.x = x;
  f.y = y;
  f.z = z;
  f.vx = vx;
  f.vy = vy;
  f.vz = vz;
  f.ax = ax;
  f.ay = ay;
  f.az = az;
  f.bx = bx;
  f.by = by;
  f.bz = bz;
  f.half = 0.5 * dt;
  f.species = species;
  f.mass = mass;
  f.pairs = pairs;
  f.offsets = list.offsets;
  f.neighbors = list.neighbors;
  f.max_overlap = max_overlap;
  f.L = L;
  f.invL = 1.0 / L;
  f.dt = dt;
  f.S = S;
  Kokkos::parallel_reduce("granmix::soft::contact_forces",
                          Kokkos::RangePolicy<ExecSpace>(exec, 0, static_cast<int>(x.extent(0))), f, sums);
}

}  // namespace granmix::kernels
