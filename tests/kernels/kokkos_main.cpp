// main() of every Kokkos test executable: Kokkos is initialised once around the whole suite.
// Listing the tests (CMake's test discovery) does not start Kokkos, so nothing it prints at start-up
// is mistaken for a test name.
#include <gtest/gtest.h>

#include <Kokkos_Core.hpp>
#include <cstdlib>
#include <cstring>

int main(int argc, char** argv) {
  bool listing = false;
  for (int i = 1; i < argc; ++i) listing = listing || std::strcmp(argv[i], "--gtest_list_tests") == 0;
  ::testing::InitGoogleTest(&argc, argv);
  if (listing) return RUN_ALL_TESTS();
  // As kernels/runtime.cpp: unbound threads (the OpenMP runtime's behaviour when unset), stated so
  // that Kokkos does not print its binding advice.
  if (!std::getenv("OMP_PROC_BIND") && !std::getenv("OMP_PLACES")) setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::initialize(argc, argv);
  int result = 0;
  {
    result = RUN_ALL_TESTS();
  }
  Kokkos::finalize();
  return result;
}
