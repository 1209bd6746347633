// The pattern every kernel test follows: data built on the host with a fixed seed, copied to
// TestExecSpace, the kernel run there, and the result compared with a plain host loop.
#include <gtest/gtest.h>

#include <cstdlib>
#if defined(GRANMIX_TEST_BACKEND_OPENMP)
#include <omp.h>
#endif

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
#if defined(GRANMIX_TEST_BACKEND_SERIAL)
  EXPECT_EQ(conc, 1);
#elif defined(GRANMIX_TEST_BACKEND_OPENMP)
  // ctest sets OMP_NUM_THREADS=2 (tests/CMakeLists.txt): the team must have exactly that many
  // threads, so that the race-free paths (atomics, owner blocks) are exercised by two threads.
  const char* v = std::getenv("OMP_NUM_THREADS");
  if (v && *v) {
    EXPECT_EQ(conc, std::atoi(v));
  } else {
    EXPECT_EQ(conc, omp_get_max_threads());
  }
#elif defined(GRANMIX_TEST_BACKEND_CUDA)
  // A GPU's concurrency is its resident thread count (an H100: 132 SMs x 2048): at least one
  // SM's 1024 threads on any CUDA device granmix supports (sm_80 and newer).
  EXPECT_GE(conc, 1024);
#endif
}
