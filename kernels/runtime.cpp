#include "kernels/runtime.hpp"

#include <Kokkos_Core.hpp>
#include <cstdlib>

namespace granmix::kernels {

Runtime::Runtime(int& argc, char** argv) {
  // Kokkos 3.4's OpenMP backend prints an OMP_PROC_BIND advice on stdout when the variable is unset,
  // which would corrupt `granmix run --json`. The OpenMP runtime has read its environment before
  // main, and with the variable unset it does not bind threads, so "false" states what is in
  // effect; a user's own OMP_PROC_BIND / OMP_PLACES are left alone.
  if (!std::getenv("OMP_PROC_BIND") && !std::getenv("OMP_PLACES")) setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::initialize(argc, argv);
}
Runtime::~Runtime() { Kokkos::finalize(); }

std::string default_backend() { return Kokkos::DefaultExecutionSpace::name(); }
int default_concurrency() { return static_cast<int>(Kokkos::DefaultExecutionSpace().concurrency()); }

}  // namespace granmix::kernels
