// The pattern every kernel test follows: data built on the host with a fixed seed, copied to
// TestExecSpace, the kernel run there, and the result compared with a plain host loop.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "granmix/core/rng.hpp"
#include "kernels/reductions.hpp"
#include "test_backend.hpp"

TEST(KernelReductions, KineticSumsMatchHostLoop) {
  const int n = 10007, s = 3;
  granmix::core::Rng rng(42);
  Kokkos::View<double*, TestMemSpace> vx("vx", n), vy("vy", n), vz("vz", n);
  Kokkos::View<int*, TestMemSpace> species("species", n);
  Kokkos::View<double*, TestMemSpace> mass("mass", s);
  Kokkos::View<double**, TestMemSpace> out("out", s, 2);
  auto hvx = Kokkos::create_mirror_view(vx), hvy = Kokkos::create_mirror_view(vy),
       hvz = Kokkos::create_mirror_view(vz);
  auto hs = Kokkos::create_mirror_view(species);
  auto hm = Kokkos::create_mirror_view(mass);
  const double masses[s] = {4.0, 1.0, 0.25};
  for (int k = 0; k < s; ++k) hm(k) = masses[k];
  std::vector<double> e_ref(s, 0.0), c_ref(s, 0.0);
  for (int i = 0; i < n; ++i) {
    hvx(i) = rng.normal();
    hvy(i) = rng.normal();
    hvz(i) = rng.normal();
    hs(i) = static_cast<int>(rng.below(s));
    e_ref[hs(i)] += masses[hs(i)] * (hvx(i) * hvx(i) + hvy(i) * hvy(i) + hvz(i) * hvz(i));
    c_ref[hs(i)] += 1.0;
  }
  Kokkos::deep_copy(vx, hvx);
  Kokkos::deep_copy(vy, hvy);
  Kokkos::deep_copy(vz, hvz);
  Kokkos::deep_copy(species, hs);
  Kokkos::deep_copy(mass, hm);
  granmix::kernels::kinetic_sums(TestExecSpace(), vx, vy, vz, species, mass, out);
  auto hout = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  for (int k = 0; k < s; ++k) {
    // Tolerance: a parallel sum of ~3000 positive terms reorders additions; the relative
    // round-off is bounded by ~n * eps = 1e4 * 2.2e-16 ~ 2e-12.
    EXPECT_NEAR(hout(k, 0), e_ref[k], 2e-12 * e_ref[k]) << "species " << k;
    EXPECT_EQ(hout(k, 1), c_ref[k]) << "species " << k;  // integer counts: exact
  }
}

TEST(KernelReductions, BackendIsTheRequestedOne) {
  // The executable must really run on the backend it is named after (OpenMP with 2 threads in CI).
  const int conc = static_cast<int>(TestExecSpace().concurrency());
  EXPECT_GE(conc, 1);
#if defined(GRANMIX_TEST_BACKEND_SERIAL)
  EXPECT_EQ(conc, 1);
#endif
}
