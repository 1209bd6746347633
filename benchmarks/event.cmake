# Event-engine speed driver (included from benchmarks/CMakeLists.txt). Registered as a quick
# ctest on a tiny system so it never rots; run it by hand for the real figures, e.g.
#   bench_event 32000 1 100    bench_event 256000 3 100
granmix_add_driver(bench_event bench_event.cpp LIBS granmix_event QUICK 2000 3 5)
# The peak memory above a warmed-up baseline (GRANMIX_BENCH_WARM=1: a 500-particle engine first).
add_test(NAME bench.bench_event_warm.quick
         COMMAND ${CMAKE_COMMAND} -E env GRANMIX_BENCH_WARM=1 $<TARGET_FILE:bench_event> 2000 1 3)
set_tests_properties(bench.bench_event_warm.quick PROPERTIES LABELS bench TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "peak_rss_bytes_per_particle=[0-9.]+ \\(above a baseline of [0-9]+ bytes, after a 500-particle warm-up engine\\)")
# The in-process comparison of the two pair-time loops (bench_event ... ab; it says so and
# succeeds where the CPU has no AVX-512), and scripts/bench_alternate.sh, the alternating
# rounds behind the README's ratios (unpinned here: GRANMIX_BENCH_CORE empty), each tiny.
add_test(NAME bench.bench_event_ab.quick COMMAND bench_event 2000 1 2 0 ab)
set_tests_properties(bench.bench_event_ab.quick PROPERTIES LABELS bench TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "time_ratio_sse2_over_avx512|only the SSE2 loop")
add_test(NAME bench.alternate.quick
         COMMAND ${CMAKE_COMMAND} -E env GRANMIX_BENCH_CORE=
                 bash ${PROJECT_SOURCE_DIR}/scripts/bench_alternate.sh 2 "500 1 2" $<TARGET_FILE:bench_event>
                 "$<TARGET_FILE:bench_event>|500 1 2 0 sse2")
set_tests_properties(bench.alternate.quick PROPERTIES LABELS bench TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "ratio to the first: median [0-9.]+")
# scripts/event_ab.sh: this build's event engine against a git revision's, in one process (here
# HEAD's, on a tiny system, unpinned). Needs the git checkout (a source tree without .git skips it).
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  add_test(NAME bench.event_ab.quick
           COMMAND ${CMAKE_COMMAND} -E env GRANMIX_BENCH_CORE= GRANMIX_BUILD=${PROJECT_BINARY_DIR}
                   bash ${PROJECT_SOURCE_DIR}/scripts/event_ab.sh HEAD 2000 1 2)
  set_tests_properties(bench.event_ab.quick PROPERTIES LABELS bench TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "speed_build_over_rev total=[0-9.]+")
endif()
# Bad arguments are refused with status 2 and a message naming the argument and its range (atof
# read "nan" as a cpp and printed events_per_collision=-nan with status 0; "2000x" ran as 2000).
add_test(NAME bench.bench_event_bad_args
         COMMAND bash -c "for a in '2000 1 nan' '2000x 1 5' '2000 1 5 abc' '2000 1 5 0 sse2 extra' '2000 1 0.1 0 ab'; do \
                            out=$(\"$0\" $a 2>&1); rc=$?; echo \"[$a] rc=$rc $out\"; [ $rc -eq 2 ] || exit 1; \
                            echo \"$out\" | grep -q 'must be\\|unexpected argument' || exit 1; done"
                 $<TARGET_FILE:bench_event>)
set_tests_properties(bench.bench_event_bad_args PROPERTIES LABELS bench TIMEOUT 120)
