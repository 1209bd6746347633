cmake_minimum_required(VERSION 3.16)
project(granmix VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(GRANMIX_BUILD_TESTS "Build the tests" ON)
option(GRANMIX_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(GRANMIX_CUDA_COMPILE_CHECK
       "With a CUDA Kokkos: build only the Kokkos code (kernels, soft engine, CUDA kernel tests, bench_soft), run nothing" OFF)

# Dependencies: Debian packages (scripts/bootstrap.sh installs them) and Kokkos
# (built by the bootstrap from Debian's trilinos source, or the user's own via -DKokkos_ROOT=...).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Kokkos REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 CONFIG QUIET)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
message(STATUS "granmix: Kokkos ${Kokkos_VERSION}, devices: ${Kokkos_DEVICES}")
# With a CUDA Kokkos and CMAKE_CXX_COMPILER a host compiler (the default), Kokkos' CMake package
# redirects the compile and link commands of every target that links Kokkos::kokkos to its
# nvcc_wrapper (kokkos_launch_compiler); everything else is compiled by the host compiler.
if(GRANMIX_CUDA_COMPILE_CHECK AND NOT "CUDA" IN_LIST Kokkos_DEVICES)
  message(FATAL_ERROR "GRANMIX_CUDA_COMPILE_CHECK needs a Kokkos with CUDA (-DKokkos_ROOT=...); this one has: ${Kokkos_DEVICES}")
endif()

# Project-wide warnings for granmix's own code only.
add_library(granmix_warnings INTERFACE)
target_compile_options(granmix_warnings INTERFACE
  $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-Wall -Wextra>)

# The headers, and the generated ones: granmix/version.hpp (the version string, compiled into the
# CLI and the HDF5 files) and granmix_test_paths.hpp (source and build folders, for tests and
# benchmarks). Generated headers, not quoted -D definitions: with a CUDA Kokkos, Kokkos' compiler
# launcher `eval`s the command lines of the targets it leaves to the host compiler, and a quoted
# -D value loses its quotes there (h5.cpp then fails: "too many decimal points in number").
configure_file(include/granmix/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/granmix/version.hpp @ONLY)
configure_file(tests/test_paths.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/granmix_test_paths.hpp @ONLY)
add_library(granmix_headers INTERFACE)
target_include_directories(granmix_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                     ${CMAKE_CURRENT_BINARY_DIR}/include)

add_subdirectory(src)
add_subdirectory(kernels)

if(GRANMIX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRANMIX_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# CUDA compile check (scripts/cuda_check.sh; no GPU needed): the default build is then the code
# that runs on the device, compiled for it, and nothing else. Every other target stays defined
# and builds on request (`cmake --build build-cuda --target granmix`: the CLI on CUDA). They are
# left out of the check to save CI time, not because they fail: theory, analysis, event and io do
# not link Kokkos (host compiler), and the run driver and the CLI only call the soft engine
# through its Kokkos-free factory (nvcc compiles them, as every target that links Kokkos).
if(GRANMIX_CUDA_COMPILE_CHECK)
  get_property(_check GLOBAL PROPERTY GRANMIX_CUDA_KERNEL_TESTS)
  list(APPEND _check granmix_kernels granmix_soft)
  if(TARGET bench_soft)
    list(APPEND _check bench_soft)
  endif()
  function(granmix_targets_below out dir)
    get_property(t DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
    get_property(subs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
    foreach(sub ${subs})
      granmix_targets_below(more ${sub})
      list(APPEND t ${more})
    endforeach()
    set(${out} ${t} PARENT_SCOPE)
  endfunction()
  granmix_targets_below(_all ${CMAKE_CURRENT_SOURCE_DIR})
  foreach(t ${_all})
    if(NOT t IN_LIST _check)
      set_property(TARGET ${t} PROPERTY EXCLUDE_FROM_ALL TRUE)
    endif()
  endforeach()
  add_custom_target(granmix_cuda_check ALL)
  add_dependencies(granmix_cuda_check ${_check})
  list(JOIN _check " " _check_text)
  message(STATUS "granmix: CUDA compile check builds ${_check_text}")
endif()
