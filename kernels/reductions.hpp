#pragma once
/// \file reductions.hpp
/// On-device reductions over particle arrays (structure of arrays).
#include <Kokkos_Core.hpp>

namespace granmix::kernels {

/// Per-species kinetic sums: for each species s, sum over its particles of m_s |v|^2 and the count.
/// Views are (N) for vx, vy, vz, species and (S) for mass. Result written to `out`: (S, 2) with
/// out(s, 0) = sum m |v|^2 and out(s, 1) = number of particles. Units: mass * velocity^2.
template <class ExecSpace, class VelView, class SpeciesView, class MassView, class OutView>
void kinetic_sums(const ExecSpace& exec, const VelView& vx, const VelView& vy, const VelView& vz,
                  const SpeciesView& species, const MassView& mass, const OutView& out) {
  const int n_species = static_cast<int>(mass.extent(0));
  Kokkos::deep_copy(exec, out, 0.0);
  for (int s = 0; s < n_species; ++s) {
    double e = 0.0, c = 0.0;
    Kokkos::parallel_reduce(
        "granmix::kernels::kinetic_sums", Kokkos::RangePolicy<ExecSpace>(exec, 0, vx.extent(0)),
        KOKKOS_LAMBDA(const int i, double& ei, double& ci) {
          if (species(i) == s) {
            ei += mass(s) * (vx(i) * vx(i) + vy(i) * vy(i) + vz(i) * vz(i));
            ci += 1.0;
          }
        },
        e, c);
    auto sub = Kokkos::subview(out, s, Kokkos::ALL());
    auto host = Kokkos::create_mirror_view(sub);
    host(0) = e;
    host(1) = c;
    Kokkos::deep_copy(exec, sub, host);
  }
  exec.fence();
}

}  // namespace granmix::kernels
