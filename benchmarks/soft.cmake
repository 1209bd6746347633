# Soft-sphere engine throughput driver; the quick ctest runs it tiny so it never rots.
granmix_add_driver(bench_soft bench_soft.cpp LIBS granmix_soft QUICK --N 2000 --steps 50 --warmup 10 --repeat 1 --kokkos-threads=1)
# Run time against error of the soft engine (the README's table): a tiny sweep as a quick ctest.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME bench.soft_accuracy.quick
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/benchmarks/soft_accuracy.py --cpp 25 --replicates 2
                   --event-replicates 2 --overlaps 0.05 --steps 20 --threads 1)
  set_tests_properties(bench.soft_accuracy.quick PROPERTIES LABELS bench TIMEOUT 300
                       ENVIRONMENT GRANMIX_BUILD=${PROJECT_BINARY_DIR})
endif()
# Per-kernel wall times of any Kokkos run (a Kokkos Tools library; the README's per-kernel
# figures): KOKKOS_PROFILE_LIBRARY=build/lib/libgranmix_kernel_timer.so build/bin/bench_soft ...
add_library(granmix_kernel_timer SHARED ${CMAKE_CURRENT_LIST_DIR}/kernel_timer.cpp)
set_target_properties(granmix_kernel_timer PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
target_link_libraries(granmix_kernel_timer PRIVATE granmix_warnings)
add_test(NAME bench.kernel_timer.quick
         COMMAND ${CMAKE_COMMAND} -E env KOKKOS_PROFILE_LIBRARY=$<TARGET_FILE:granmix_kernel_timer>
                 $<TARGET_FILE:bench_soft> --N 2000 --steps 50 --warmup 10 --repeat 1 --kokkos-threads=1)
set_tests_properties(bench.kernel_timer.quick PROPERTIES LABELS bench TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "us/call  granmix::soft::pair_forces")
# The in-process threads-against-Serial comparison (--space compare), tiny, on 2 threads.
add_test(NAME bench.bench_soft_compare.quick
         COMMAND $<TARGET_FILE:bench_soft> --N 4000 --steps 20 --warmup 5 --repeat 2 --space compare --kokkos-threads=2)
set_tests_properties(bench.bench_soft_compare.quick PROPERTIES LABELS bench TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "\"bench\": \"soft_threads\".*\"ratio_median\": [0-9]")
# Bad options are refused with status 2 before Kokkos starts (--repeat 0 crashed with SIGSEGV,
# --steps -5 ran for ever, --N abc ended in std::terminate, --kokkos-threads=0 crashed).
add_test(NAME bench.bench_soft_bad_args
         COMMAND bash -c "for a in '--repeat 0' '--steps -5' '--N abc' '--shells 17' '--space bogus' '--bogus 1' '--kokkos-threads=0'; do \
                            out=$(\"$0\" $a 2>&1); rc=$?; echo \"[$a] rc=$rc $out\"; [ $rc -eq 2 ] || exit 1; \
                            echo \"$out\" | grep -q 'must be\\|unknown option\\|outside the allowed range' || exit 1; done"
                 $<TARGET_FILE:bench_soft>)
set_tests_properties(bench.bench_soft_bad_args PROPERTIES LABELS bench TIMEOUT 120)
