find_package(GTest REQUIRED)
include(GoogleTest)
# Test discovery runs each executable once after it is built: the CUDA compile check
# (GRANMIX_CUDA_COMPILE_CHECK, no GPU) builds the executables and registers and runs none of them.
# (No wrapper function: forwarding ARGN would split the ENVIRONMENT lists at their semicolons.)

# A unit or physics test: one GoogleTest executable linked to the given granmix libraries.
# Usage: granmix_add_unit_test(name source lib...)
# `source` is relative to the calling folder, or to tests/, tests/unit or tests/physics.
function(granmix_find_test_source out source)
  if(IS_ABSOLUTE ${source})
    set(${out} ${source} PARENT_SCOPE)
    return()
  endif()
  foreach(dir ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/tests/unit
              ${PROJECT_SOURCE_DIR}/tests/physics ${PROJECT_SOURCE_DIR}/tests/kernels)
    if(EXISTS ${dir}/${source})
      set(${out} ${dir}/${source} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  message(FATAL_ERROR "test source ${source} not found")
endfunction()
function(granmix_add_unit_test name source)
  granmix_find_test_source(src ${source})
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main granmix_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_BINARY_DIR}/generated)  # granmix_test_paths.hpp
  if(NOT GRANMIX_CUDA_COMPILE_CHECK)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
  endif()
endfunction()

# main() of every Kokkos test executable (tests/kernels/kokkos_main.cpp), compiled once for all of
# them (with a CUDA Kokkos, by nvcc: half a minute a copy).
add_library(granmix_kokkos_main OBJECT ${PROJECT_SOURCE_DIR}/tests/kernels/kokkos_main.cpp)
target_link_libraries(granmix_kokkos_main PUBLIC Kokkos::kokkos GTest::gtest PRIVATE granmix_warnings)
target_include_directories(granmix_kokkos_main PRIVATE ${PROJECT_SOURCE_DIR})  # kernels/runtime.hpp

# A kernel test: one executable per enabled Kokkos backend (the Cabana pattern). The source
# uses `TestExecSpace`, defined from GRANMIX_TEST_BACKEND; OpenMP runs with 2 threads.
# Usage: granmix_add_kernel_test(name source lib...)
set(GRANMIX_TEST_BACKENDS "")
foreach(dev SERIAL OPENMP CUDA)
  if(dev IN_LIST Kokkos_DEVICES)
    list(APPEND GRANMIX_TEST_BACKENDS ${dev})
  endif()
endforeach()
function(granmix_add_kernel_test name source)
  foreach(backend ${GRANMIX_TEST_BACKENDS})
    string(TOLOWER ${backend} lower)
    set(exe ${name}_${lower})
    granmix_find_test_source(src ${source})
    add_executable(${exe} ${src})
    target_link_libraries(${exe} PRIVATE ${ARGN} granmix_kokkos_main Kokkos::kokkos GTest::gtest granmix_warnings)
    target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR}/tests/kernels)
    target_compile_definitions(${exe} PRIVATE GRANMIX_TEST_BACKEND_${backend}=1)
    # OpenMP tests use both cores and run alone (RUN_SERIAL): a spinning thread team beside another
    # test on two cores is slowed by an order of magnitude (measured: the soft-vs-event test took
    # 385 s instead of 52 s). Each PROPERTIES value must be a single list element: gtest_discover_tests
    # splits "A=1;B=2" into two words and then reads every later pair shifted (TIMEOUT, PROCESSORS and
    # RUN_SERIAL were silently lost that way), so only OMP_NUM_THREADS is set here and
    # tests/kernels/kokkos_main.cpp defaults OMP_PROC_BIND.
    set(serial FALSE)
    if(backend STREQUAL "OPENMP")
      set(serial TRUE)
    endif()
    if(backend STREQUAL "CUDA")
      set_property(GLOBAL APPEND PROPERTY GRANMIX_CUDA_KERNEL_TESTS ${exe})
    endif()
    if(NOT GRANMIX_CUDA_COMPILE_CHECK)
      gtest_discover_tests(${exe} TEST_PREFIX "${lower}." DISCOVERY_TIMEOUT 60
                           PROPERTIES ENVIRONMENT OMP_NUM_THREADS=2 TIMEOUT 900
                                      RUN_SERIAL ${serial})
    endif()
  endforeach()
endfunction()

# A test that needs Kokkos initialised but runs on the default execution space only (e.g.
# engine-level tests through the run driver). Usage: granmix_add_kokkos_test(name source lib...)
function(granmix_add_kokkos_test name source)
  granmix_find_test_source(src ${source})
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${ARGN} granmix_kokkos_main Kokkos::kokkos GTest::gtest granmix_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_BINARY_DIR}/generated)  # granmix_test_paths.hpp
  if(NOT GRANMIX_CUDA_COMPILE_CHECK)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                         PROPERTIES ENVIRONMENT OMP_NUM_THREADS=2 TIMEOUT 900 RUN_SERIAL TRUE)
  endif()
endfunction()

add_subdirectory(unit)
add_subdirectory(kernels)
add_subdirectory(cli)
foreach(part theory event soft analysis)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
  endif()
endforeach()
