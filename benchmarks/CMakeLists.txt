find_package(benchmark REQUIRED)

# A benchmark executable; also registered as a quick ctest (label "bench") so it never rots.
# Usage: granmix_add_benchmark(name source lib...) ; the quick ctest runs it with
# --benchmark_min_time=0.01 unless the source is a driver (then GRANMIX_BENCH_ARGS applies).
# `source` is absolute or relative to benchmarks/.
function(granmix_bench_source out source)
  if(IS_ABSOLUTE ${source})
    set(${out} ${source} PARENT_SCOPE)
  else()
    set(${out} ${PROJECT_SOURCE_DIR}/benchmarks/${source} PARENT_SCOPE)
  endif()
endfunction()
function(granmix_add_benchmark name source)
  granmix_bench_source(src ${source})
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark granmix_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_BINARY_DIR}/generated)  # granmix_test_paths.hpp
endfunction()

# A whole-run benchmark driver (plain main, its own arguments). The quick ctest runs it with
# the arguments given after QUICK.
# Usage: granmix_add_driver(name source LIBS lib... QUICK arg...)
function(granmix_add_driver name source)
  cmake_parse_arguments(D "" "" "LIBS;QUICK" ${ARGN})
  granmix_bench_source(src ${source})
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${D_LIBS} granmix_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_BINARY_DIR}/generated)  # granmix_test_paths.hpp
  add_test(NAME bench.${name}.quick COMMAND ${name} ${D_QUICK})
  set_tests_properties(bench.${name}.quick PROPERTIES LABELS bench TIMEOUT 300)
endfunction()

foreach(part theory event soft analysis)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
  endif()
endforeach()

# Quick ctest of each Google Benchmark: every registered benchmark once, minimal time.
get_property(_bms DIRECTORY PROPERTY BUILDSYSTEM_TARGETS)
foreach(t ${_bms})
  if(t MATCHES "^bench_")
    get_target_property(_libs ${t} LINK_LIBRARIES)
    if("benchmark::benchmark" IN_LIST _libs)
      add_test(NAME bench.${t}.quick COMMAND ${t} --benchmark_min_time=0.001)
      set_tests_properties(bench.${t}.quick PROPERTIES LABELS bench TIMEOUT 300)
    endif()
  endif()
endforeach()

# LAMMPS comparison helper (benchmarks/lammps_compare.sh): granmix's initial state as a LAMMPS data file.
add_executable(write_lammps_data ${PROJECT_SOURCE_DIR}/benchmarks/write_lammps_data.cpp)
target_link_libraries(write_lammps_data PRIVATE granmix_core granmix_warnings)
