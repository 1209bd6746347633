#pragma once
/// \file contact.hpp
/// Contact forces of the soft-sphere engine over a full neighbour list (each pair visited from
/// both sides, so no two threads write the same particle: no atomics, no races), with on-device
/// sums: new contacts per species pair, elastic energy, the contact virial, and the largest
/// overlap.
#include <Kokkos_Core.hpp>
#include <limits>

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
///   kinetic_sum_offset(S) + s            sum over species s of m |u|^2
///   kinetic_sum_offset(S) + S + 3 s + c  sum over species s of m u_c
/// with u = v + a kin_half the velocity completed with the new accelerations (kin_half = dt/2
/// when v holds half-step velocities, 0 when it holds full-step ones): the kinetic sums of the
/// second half-kick, computed here so that the half-kick itself can be fused into the next
/// step's drift (integrate.hpp) without storing u.
inline unsigned kinetic_sum_offset(int S) { return static_cast<unsigned>(S * S + 2); }
inline unsigned contact_sum_count(int S) { return static_cast<unsigned>(S * S + 2 + 4 * S); }

template <class PosView, class SpeciesView, class MassView, class MemSpace>
struct ContactForces : ArraySum<ContactForces<PosView, SpeciesView, MassView, MemSpace>> {
  PosView x, y, z, vx, vy, vz, ax, ay, az, bx, by, bz;
  SpeciesView species;
  MassView mass;
  PairTables<MemSpace> pairs;
  Kokkos::View<int*, MemSpace> offsets, neighbors;
  Kokkos::View<double, MemSpace> max_overlap;  ///< running max of delta/sigma_ij (atomic max)
  double L, invL, dt, half, kin_half;
  double near2;    ///< (1.01 dt/2)^2: the square of h / |dv| in the touch test
  double h_bound;  ///< upper bound on h = 1.01 |dv| dt/2 over all pairs (+inf: none known)
  int S;
  int n;      ///< particles
  int chunk;  ///< particles per work item (host backends: many, so the sums stay in registers)

  ContactForces(unsigned count) : ArraySum<ContactForces>(count) {}

  /// Work item c: particles [c chunk, (c + 1) chunk). The particles are stored in bin order,
  /// species by species, so a chunk holds one species (rarely two): the kinetic sums run in
  /// registers and go to `sums` when the species changes and at the end, as do the energy and
  /// virial sums; the largest overlap takes one atomic per chunk.
  KOKKOS_FORCEINLINE_FUNCTION void contribute(const int c, double* sums) const {
    const int i0 = c * chunk, i1 = i0 + chunk < n ? i0 + chunk : n;
    double energy_sum = 0, virial_sum = 0, worst = 0;
    int cur = i0 < i1 ? species(i0) : 0;
    double ke = 0, mx = 0, my = 0, mz = 0;
    double* ks = sums + S * S + 2;
    for (int i = i0; i < i1; ++i) {
      const int si = species(i);
      if (si != cur) {
        ks[cur] += ke;
        ks[S + 3 * cur + 0] += mx;
        ks[S + 3 * cur + 1] += my;
        ks[S + 3 * cur + 2] += mz;
        ke = mx = my = mz = 0;
        cur = si;
      }
      particle(i, sums, energy_sum, virial_sum, worst, ke, mx, my, mz);
    }
    ks[cur] += ke;
    ks[S + 3 * cur + 0] += mx;
    ks[S + 3 * cur + 1] += my;
    ks[S + 3 * cur + 2] += mz;
    sums[S * S] += energy_sum;
    sums[S * S + 1] += virial_sum;
    if (worst > 0) Kokkos::atomic_fetch_max(&max_overlap(), worst);
  }

  KOKKOS_FORCEINLINE_FUNCTION void particle(const int i, double* sums, double& energy_sum, double& virial_sum,
                                            double& worst, double& ke, double& mx, double& my, double& mz) const {
    // Raw pointers (the Views are contiguous and distinct): the stores into `sums` and a* then
    // cannot force the View handles to be reloaded in the loop.
    const double* KOKKOS_RESTRICT px = x.data();
    const double* KOKKOS_RESTRICT py = y.data();
    const double* KOKKOS_RESTRICT pz = z.data();
    const double* KOKKOS_RESTRICT pvx = vx.data();
    const double* KOKKOS_RESTRICT pvy = vy.data();
    const double* KOKKOS_RESTRICT pvz = vz.data();
    const int* KOKKOS_RESTRICT psp = species.data();
    const int* KOKKOS_RESTRICT pnb = neighbors.data();
    const int si = psp[i];
    const double xi = px[i], yi = py[i], zi = pz[i], vxi = pvx[i], vyi = pvy[i], vzi = pvz[i];
    double fx = 0, fy = 0, fz = 0;
    const int e0 = offsets(i), e1 = offsets(i + 1);
    for (int e = e0; e < e1; ++e) {
      const int j = pnb[e];
      const int sj = psp[j];
      const double sig = pairs.sigma(si, sj);
      const double rx = min_image(xi - px[j], L, invL), ry = min_image(yi - py[j], L, invL),
                   rz = min_image(zi - pz[j], L, invL);
      const double r2 = rx * rx + ry * ry + rz * rz;
      // Most list entries are far from touching: h <= h_bound for every pair, so this test,
      // on positions alone, skips them with the outcome of the full one below.
      const double far = sig + h_bound;
      if (r2 >= far * far) continue;
      const double dvx = vxi - pvx[j], dvy = vyi - pvy[j], dvz = vzi - pvz[j];
      const double sig2 = sig * sig;
      if (r2 >= sig2) {  // apart: only a pair about to touch (or just released) matters
        // The test is r >= sig + h with h = 1.01 |dv| dt/2. Most neighbours are far from that
        // edge: a square-root-free test, with margins of 1e-9 relative that cover every rounding,
        // skips them with exactly the same outcome; only pairs near the edge take the sqrt.
        const double dv2 = dvx * dvx + dvy * dvy + dvz * dvz, h2 = near2 * dv2;
        const double u = r2 * (1.0 - 1e-9) - sig2 - h2 * (1.0 + 1e-9);  // < r^2 - sig^2 - h^2
        if (u > 0.0 && u * u > 4.0 * (1.0 + 1e-9) * sig2 * h2) continue;   // r > sig + h surely
        const double h = 0.5 * dt * sqrt(dv2) * 1.01;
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
        energy_sum += energy;
        virial_sum += f * r;
        // A new contact: separated at the previous step. The drift was x += v dt with the
        // current (half-step) velocities, so the previous separation is r - dv dt exactly.
        const double qx = rx - dvx * dt, qy = ry - dvy * dt, qz = rz - dvz * dt;
        if (qx * qx + qy * qy + qz * qz >= sig * sig) {
          const int a = si < sj ? si : sj, b = si < sj ? sj : si;
          sums[a * S + b] += 1.0;
        }
      }
    }
    const double m = mass(si), inv_m = 1.0 / m;
    const double aix = fx * inv_m, aiy = fy * inv_m, aiz = fz * inv_m;
    ax(i) = aix;
    ay(i) = aiy;
    az(i) = aiz;
    // Kinetic sums of the completed velocity (the second half-kick, not stored).
    const double ux = vxi + aix * kin_half, uy = vyi + aiy * kin_half, uz = vzi + aiz * kin_half;
    ke += m * (ux * ux + uy * uy + uz * uz);
    mx += m * ux;
    my += m * uy;
    mz += m * uz;
  }
};

/// Compute accelerations into ax/ay/az (bx/by/bz hold the previous ones, used to predict the
/// full-step velocity of the dashpot; a different buffer from ax/ay/az) and the contact and
/// kinetic sums into `sums` (a device View of contact_sum_count(S) doubles; no host copy).
/// `kin_half`: see contact_sum_count (0 by default: the sums are those of v itself).
/// `vmax`: an upper bound on |v| over all particles (kick_drift returns it squared), which lets
/// most pairs be skipped on their positions alone; by default none is assumed.
template <class ExecSpace, class PosView, class SpeciesView, class MassView, class MemSpace, class SumView>
void contact_forces(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z, const PosView& vx,
                    const PosView& vy, const PosView& vz, const PosView& ax, const PosView& ay, const PosView& az,
                    const PosView& bx, const PosView& by, const PosView& bz, const SpeciesView& species, const MassView& mass, const PairTables<MemSpace>& pairs,
                    const NeighborList<MemSpace>& list, const Kokkos::View<double, MemSpace>& max_overlap, double L,
                    double dt, int S, const SumView& sums, double kin_half = 0.0,
                    double vmax = std::numeric_limits<double>::infinity()) {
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
  f.kin_half = kin_half;
  f.near2 = (0.505 * dt) * (0.505 * dt);
  // |dv| <= 2 vmax; the factor 1 + 1e-9 covers every rounding of h and of the tests.
  f.h_bound = 1.01 * dt * vmax * (1.0 + 1e-9);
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
  f.n = static_cast<int>(x.extent(0));
  f.chunk = host_chunk<ExecSpace>();
  Kokkos::parallel_reduce("granmix::soft::contact_forces",
                          Kokkos::RangePolicy<ExecSpace>(exec, 0, (f.n + f.chunk - 1) / f.chunk), f, sums);
}

/// Smallest r_ij - sigma_ij (length) over the pairs of the neighbour list (+1e300 if it is
/// empty): negative while two particles overlap.
template <class ExecSpace, class PosView, class SpeciesView, class SigmaView, class MemSpace>
double min_contact_gap(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z,
                       const SpeciesView& species, const SigmaView& sigma, const NeighborList<MemSpace>& list,
                       double L) {
  const auto off = list.offsets;
  const auto nb = list.neighbors;
  const double invL = 1.0 / L;
  double g = 1e300;
  Kokkos::parallel_reduce(
      "granmix::soft::min_gap", Kokkos::RangePolicy<ExecSpace>(exec, 0, static_cast<int>(x.extent(0))),
      KOKKOS_LAMBDA(const int i, double& m) {
        for (int e = off(i); e < off(i + 1); ++e) {
          const int j = nb(e);
          const double rx = min_image(x(i) - x(j), L, invL), ry = min_image(y(i) - y(j), L, invL),
                       rz = min_image(z(i) - z(j), L, invL);
          const double gap = sqrt(rx * rx + ry * ry + rz * rz) - sigma(species(i), species(j));
          m = gap < m ? gap : m;
        }
      },
      Kokkos::Min<double>(g));
  return g;
}

}  // namespace granmix::kernels
