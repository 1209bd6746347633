#include "kernels/runtime.hpp"

#include <Kokkos_Core.hpp>

namespace granmix::kernels {

Runtime::Runtime(int& argc, char** argv) {
  default_thread_binding();
  Kokkos::initialize(argc, argv);
}
Runtime::~Runtime() { Kokkos::finalize(); }

std::string default_backend() { return Kokkos::DefaultExecutionSpace::name(); }
int default_concurrency() { return static_cast<int>(Kokkos::DefaultExecutionSpace().concurrency()); }

}  // namespace granmix::kernels
