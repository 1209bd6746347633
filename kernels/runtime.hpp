#pragma once
/// \file runtime.hpp
/// Kokkos start-up and shut-down for the programs (not for the library code, which receives an
/// execution space instance). Compiles on Kokkos 3.4 and 4.x.
#include <string>

namespace granmix::kernels {

/// RAII guard: initialises Kokkos from argc/argv (so --kokkos-threads / --kokkos-num-threads etc.
/// pass through) and finalises it at scope exit. Only one may exist in a program.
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
