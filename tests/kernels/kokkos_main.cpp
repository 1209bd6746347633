// main() of every Kokkos test executable: Kokkos is initialised once around the whole suite.
// Listing the tests (CMake's test discovery) does not start Kokkos, so nothing it prints at start-up
// is mistaken for a test name.
#include <gtest/gtest.h>

#include <Kokkos_Core.hpp>
#include <cstring>

#include "kernels/runtime.hpp"

int main(int argc, char** argv) {
  bool listing = false;
  for (int i = 1; i < argc; ++i) listing = listing || std::strcmp(argv[i], "--gtest_list_tests") == 0;
  ::testing::InitGoogleTest(&argc, argv);
  if (listing) return RUN_ALL_TESTS();
  granmix::kernels::default_thread_binding();
  Kokkos::initialize(argc, argv);
  int result = 0;
  {
    result = RUN_ALL_TESTS();
  }
  Kokkos::finalize();
  return result;
}
