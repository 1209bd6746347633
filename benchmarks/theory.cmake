# Enskog theory benchmarks (included by benchmarks/CMakeLists.txt).
granmix_add_benchmark(bench_enskog bench_enskog.cpp granmix_theory)
