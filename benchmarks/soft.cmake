# Soft-sphere engine throughput driver; the quick ctest runs it tiny so it never rots.
granmix_add_driver(bench_soft bench_soft.cpp LIBS granmix_soft QUICK --N 2000 --steps 50 --warmup 10 --repeat 1 --kokkos-threads=1)
