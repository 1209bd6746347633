// Soft-sphere engine throughput driver (not a timed test).
// Scene of issue #5: x1 = 0.5, m1/m2 = 2, sigma1/sigma2 = R, alpha = 0.9, phi = 0.2,
// engine.overlap = 0.01, engine.steps_per_contact = 50, run.rescale = false.
// Usage: bench_soft [--N 32768] [--size-ratio 1] [--steps 2000] [--warmup 200] [--repeat 3]
//                   [Kokkos flags, e.g. --kokkos-threads=1]
// Prints particle-steps per second (median of the repeats), per thread, the hard-sphere-
// equivalent collisions per second, list rebuilds, and the peak RSS per particle.
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "granmix/core/mixture.hpp"
#include "granmix/engine/soft_impl.hpp"

namespace {
long peak_rss_bytes() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6) * 1024L;
  return -1;
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  int rc = 0;
  {
    long N = 32768, steps = 2000, warmup = 200, repeat = 3;
    double size_ratio = 1.0;
    for (int i = 1; i + 1 < argc; ++i) {
      if (!std::strcmp(argv[i], "--N")) N = std::atol(argv[++i]);
      else if (!std::strcmp(argv[i], "--size-ratio")) size_ratio = std::atof(argv[++i]);
      else if (!std::strcmp(argv[i], "--steps")) steps = std::atol(argv[++i]);
      else if (!std::strcmp(argv[i], "--warmup")) warmup = std::atol(argv[++i]);
      else if (!std::strcmp(argv[i], "--repeat")) repeat = std::atol(argv[++i]);
    }
    granmix::core::Scene sc;
    sc.mixture = granmix::core::Mixture::binary(0.5, 2.0, size_ratio, 0.2, 0.9, 0.9, 0.9);
    sc.engine.kind = "soft";
    sc.engine.overlap = 0.01;
    sc.engine.steps_per_contact = 50;
    sc.run.rescale = false;
    const auto box = granmix::core::box_for_count(sc.mixture, N);
    granmix::engine::SoftEngine<Kokkos::DefaultExecutionSpace> e(sc, box, 1);
    e.step_n(static_cast<std::uint64_t>(warmup));
    std::vector<double> rates, coll_rates;
    for (long r = 0; r < repeat; ++r) {
      const double c0 = e.observe().cpp;
      Kokkos::fence();
      const auto t0 = std::chrono::steady_clock::now();
      e.step_n(static_cast<std::uint64_t>(steps));
      Kokkos::fence();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double c1 = e.observe().cpp;
      rates.push_back(static_cast<double>(N) * steps / s);
      coll_rates.push_back((c1 - c0) * 0.5 * N / s);
    }
    std::sort(rates.begin(), rates.end());
    std::sort(coll_rates.begin(), coll_rates.end());
    const auto st = e.stats();
    const double med = rates[rates.size() / 2];
    std::printf(
        "{\"bench\": \"soft\", \"N\": %ld, \"size_ratio\": %g, \"backend\": \"%s\", \"threads\": %d, \"steps\": %ld, "
        "\"repeat\": %ld, \"particle_steps_per_second\": %.4g, \"per_thread\": %.4g, \"min\": %.4g, \"max\": %.4g, "
        "\"collisions_per_second\": %.4g, \"list_builds\": %llu, \"peak_rss_bytes_per_particle\": %.1f}\n",
        N, size_ratio, st.backend.c_str(), st.threads, steps, repeat, med, med / st.threads, rates.front(), rates.back(),
        coll_rates[coll_rates.size() / 2], static_cast<unsigned long long>(st.list_builds),
        static_cast<double>(peak_rss_bytes()) / N);
  }
  Kokkos::finalize();
  return rc;
}
