#pragma once
/// \file runtime.hpp
/// Kokkos start-up and shut-down for the programs (not for the library code, which receives an
/// execution space instance). Compiles on Kokkos 3.4 and 4.x.
#include <cstdlib>
#include <string>

namespace granmix::kernels {

/// Call before Kokkos::initialize in every program that starts Kokkos (Runtime does). Kokkos 3.4's
/// OpenMP backend prints an OMP_PROC_BIND advice on stdout when the variable is unset, which
/// corrupts `--json` output and test listings. The OpenMP runtime has read its environment before
/// main, and with the variable unset it does not bind threads, so "false" states what is in
/// effect; a user's own OMP_PROC_BIND / OMP_PLACES are left alone. Header-only, so programs that
/// do not link granmix_kernels (the Kokkos test main) use it too.
inline void default_thread_binding() {
  if (!std::getenv("OMP_PROC_BIND") && !std::getenv("OMP_PLACES")) setenv("OMP_PROC_BIND", "false", 0);
}

/// The most host threads granmix lets Kokkos start (Kokkos' OpenMP backend holds 512).
constexpr long kMaxHostThreads = 512;

/// RAII guard: initialises Kokkos from argc/argv (so --kokkos-threads / --kokkos-num-threads etc.
/// pass through) and finalises it at scope exit. Only one may exist in a program. A thread count
/// outside [1, kMaxHostThreads] (flag, KOKKOS_NUM_THREADS or OMP_NUM_THREADS) and any flag
/// Kokkos refuses throw core::InputError naming it; argc and argv are left as given.
class Runtime {
 public:
  Runtime(int& argc, char** argv);
  ~Runtime();
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;
};

/// Name of the default execution space ("OpenMP", "Serial", "Cuda", ...).
std::string default_backend();
/// Concurrency (threads, or GPU lanes) of the default execution space.
int default_concurrency();

}  // namespace granmix::kernels
