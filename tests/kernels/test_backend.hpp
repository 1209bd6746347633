#pragma once
/// The execution space a kernel test executable runs on (one executable per enabled backend,
/// chosen by CMake through GRANMIX_TEST_BACKEND_<NAME>).
#include <Kokkos_Core.hpp>

#if defined(GRANMIX_TEST_BACKEND_SERIAL)
using TestExecSpace = Kokkos::Serial;
#elif defined(GRANMIX_TEST_BACKEND_OPENMP)
using TestExecSpace = Kokkos::OpenMP;
#elif defined(GRANMIX_TEST_BACKEND_CUDA)
using TestExecSpace = Kokkos::Cuda;
#else
#error "GRANMIX_TEST_BACKEND_<NAME> must be defined"
#endif
using TestMemSpace = TestExecSpace::memory_space;
using TestDevice = Kokkos::Device<TestExecSpace, TestMemSpace>;
