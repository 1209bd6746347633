#pragma once
/// \file modes.hpp
/// On-device Fourier sums of the momentum and number density at a few integer wave vectors
/// (the lowest shells of analysis::ModeRecorder), with the per-species kinetic sums of the same
/// velocities, in one pass over the particles and one array reduction (no atomics):
///   p(k) = sum_j m_j u_j exp(-i k.r_j),   n(k) = sum_j exp(-i k.r_j),   k = 2 pi nvec / L,
/// with u = v + a c the velocity completed by `c` times the acceleration (the soft engine stores
/// half-step velocities between steps: c = dt/2 gives the full-step ones; c = 0 uses v itself).
/// Per particle: three sin/cos pairs (one per axis), the integer powers of each axis phase by
/// multiplication, then about 30 flops per vector (the scheme of analysis::exact_modes).
#include <Kokkos_Core.hpp>
#include <cmath>
#include <string>

#include "granmix/core/error.hpp"
#include "kernels/array_reduce.hpp"

namespace granmix::kernels {

/// Largest |n_a| of a wave vector the kernel accepts (per-thread phase tables of this size).
/// analysis.shells <= 16 needs at most 4.
constexpr int kMaxModePower = 8;

/// Layout of the sums (indices into the result array), for nv vectors and S species:
///   8 v + {0, 1, 2, 3, 4, 5}   Re, Im of p_x, p_y, p_z at vector v
///   8 v + {6, 7}               Re, Im of n at vector v
///   mode_thermal_offset(nv) + 5 s + {0, 1, 2, 3, 4}   for species s: particle count, sum m |u|^2,
///                                                     sum m u_x, sum m u_y, sum m u_z
inline unsigned mode_thermal_offset(int nv) { return 8u * static_cast<unsigned>(nv); }
inline unsigned mode_sum_count(int nv, int S) { return 8u * static_cast<unsigned>(nv) + 5u * static_cast<unsigned>(S); }

/// Integer wave vectors on the device: n(v, a) for vector v and axis a.
template <class MemSpace>
struct ModeVectors {
  Kokkos::View<int* [3], MemSpace> n;
  int max_power = 0;  ///< largest |n_a| over all vectors
  int count() const { return static_cast<int>(n.extent(0)); }
};

/// Copy `count` vectors (nxyz[3 v + a]) to the device. Throws core::InputError for a zero vector
/// or a component beyond kMaxModePower.
template <class MemSpace>
ModeVectors<MemSpace> make_mode_vectors(const int* nxyz, int count) {
  ModeVectors<MemSpace> out;
  out.n = Kokkos::View<int* [3], MemSpace>("granmix::modes::vectors", count);
  auto h = Kokkos::create_mirror_view(out.n);
  for (int v = 0; v < count; ++v) {
    int n2 = 0;
    for (int a = 0; a < 3; ++a) {
      const int c = nxyz[3 * v + a];
      h(v, a) = c;
      n2 += c * c;
      const int q = c < 0 ? -c : c;
      if (q > kMaxModePower)
        throw core::InputError("mode sums: wave-vector component " + std::to_string(c) + " beyond the limit " +
                               std::to_string(kMaxModePower));
      out.max_power = q > out.max_power ? q : out.max_power;
    }
    if (n2 == 0) throw core::InputError("mode sums: zero wave vector");
  }
  Kokkos::deep_copy(out.n, h);
  return out;
}

template <class PosView, class SpeciesView, class MassView, class VecView>
struct ModeSums : ArraySum<ModeSums<PosView, SpeciesView, MassView, VecView>> {
  PosView x, y, z, vx, vy, vz, ax, ay, az;
  SpeciesView species;
  MassView mass;
  VecView vectors;
  double invL = 1, c = 0;
  int nv = 0, P = 0, n = 0;
  int chunk = 1;  ///< particles per work item (host backends: many)

  explicit ModeSums(unsigned count) : ArraySum<ModeSums>(count) {}

  KOKKOS_INLINE_FUNCTION void contribute(const int w, double* sums) const {
    const int j0 = w * chunk, j1 = j0 + chunk < n ? j0 + chunk : n;
    for (int j = j0; j < j1; ++j) particle(j, sums);
  }

  KOKKOS_INLINE_FUNCTION void particle(const int j, double* sums) const {
    constexpr double kTwoPi = 6.283185307179586476925286766559;
    // exp(-2 pi i q u_a) for q = 0..P on each axis a.
    double re[3][kMaxModePower + 1], im[3][kMaxModePower + 1];
    const double r[3] = {x(j), y(j), z(j)};
    for (int a = 0; a < 3; ++a) {
      double u = r[a] * invL;
      u -= floor(u + 0.5);  // |u| <= 1/2: the argument of sin/cos stays small
      const double th = kTwoPi * u;
      re[a][0] = 1.0;
      im[a][0] = 0.0;
      re[a][1] = cos(th);
      im[a][1] = -sin(th);
      for (int q = 2; q <= P; ++q) {
        re[a][q] = re[a][q - 1] * re[a][1] - im[a][q - 1] * im[a][1];
        im[a][q] = re[a][q - 1] * im[a][1] + im[a][q - 1] * re[a][1];
      }
    }
    const int s = species(j);
    const double m = mass(s);
    const double ux = vx(j) + ax(j) * c, uy = vy(j) + ay(j) * c, uz = vz(j) + az(j) * c;
    const double wx = m * ux, wy = m * uy, wz = m * uz;
    for (int v = 0; v < nv; ++v) {
      double fre[3], fim[3];
      for (int a = 0; a < 3; ++a) {
        const int q = vectors(v, a);
        const int qa = q < 0 ? -q : q;
        fre[a] = re[a][qa];
        fim[a] = q < 0 ? -im[a][qa] : im[a][qa];  // exp(-i q u)^(-1) = conj
      }
      const double tr = fre[0] * fre[1] - fim[0] * fim[1], ti = fre[0] * fim[1] + fim[0] * fre[1];
      const double pr = tr * fre[2] - ti * fim[2], pi = tr * fim[2] + ti * fre[2];
      double* o = sums + 8 * v;
      o[0] += wx * pr;
      o[1] += wx * pi;
      o[2] += wy * pr;
      o[3] += wy * pi;
      o[4] += wz * pr;
      o[5] += wz * pi;
      o[6] += pr;
      o[7] += pi;
    }
    double* t = sums + 8 * nv + 5 * s;
    t[0] += 1.0;
    t[1] += m * (ux * ux + uy * uy + uz * uz);
    t[2] += wx;
    t[3] += wy;
    t[4] += wz;
  }
};

/// Mode and kinetic sums (layout: mode_sum_count) into `sums`, a View of mode_sum_count(nv, S)
/// doubles in the execution space's memory (no host copy here). Positions in any periodic image
/// (box side L > 0); velocities u = v + a c (see the file comment); species ids in [0, S) with
/// masses `mass` (S entries).
template <class ExecSpace, class PosView, class SpeciesView, class MassView, class MemSpace, class SumView>
void mode_sums(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z, const PosView& vx,
               const PosView& vy, const PosView& vz, const PosView& ax, const PosView& ay, const PosView& az, double c,
               const SpeciesView& species, const MassView& mass, double L, const ModeVectors<MemSpace>& vectors,
               const SumView& sums) {
  const int S = static_cast<int>(mass.extent(0));
  ModeSums<PosView, SpeciesView, MassView, Kokkos::View<int* [3], MemSpace>> f(mode_sum_count(vectors.count(), S));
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
  f.vectors = vectors.n;
  f.invL = 1.0 / L;
  f.c = c;
  f.nv = vectors.count();
  f.P = vectors.max_power;
  f.n = static_cast<int>(x.extent(0));
  f.chunk = host_chunk<ExecSpace>();
  Kokkos::parallel_reduce("granmix::modes::mode_sums",
                          Kokkos::RangePolicy<ExecSpace>(exec, 0, (f.n + f.chunk - 1) / f.chunk), f, sums);
}

}  // namespace granmix::kernels
