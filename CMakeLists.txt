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
