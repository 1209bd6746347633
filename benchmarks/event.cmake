# Event-engine speed driver (included from benchmarks/CMakeLists.txt). Registered as a quick
# ctest on a tiny system so it never rots; run it by hand for the real figures, e.g.
#   bench_event 32000 1 100    bench_event 256000 3 100
granmix_add_driver(bench_event bench_event.cpp LIBS granmix_event QUICK 2000 3 5)
