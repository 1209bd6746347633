/// \file bench_event.cpp
/// Whole-run speed driver of the event engine (not a timed test): binary x1 = 0.5, m1/m2 = 2,
/// alpha = 0.9, phi = 0.2, from a random start, one thread, rescaling on.
/// Usage: bench_event [N=32000] [size_ratio=1] [cpp=100] [reference=0] [simd=auto]
/// Prints collisions/s, events per collision, peak RSS per particle (above the process baseline)
/// and the engine's own array bytes per particle.
/// GRANMIX_BENCH_WARM=1: the baseline is taken after a 500-particle engine of the same scene has
/// been built, run for 2 cpp and destroyed, so that what the process touches once whatever the
/// engine's size is in the baseline and the peak above it is the per-particle part. Here that is
/// about 0.58 MB, nearly all file-backed (RssFile of /proc/self/status grew by 0.52 MB from the
/// process start to the warm baseline: program and library code faulted in; RssAnon by 82 KB). Without it the
/// baseline is the process at start (the README's figures before 2026-12-21, fourth session).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <string>
#include <vector>
#include <algorithm>

#include "granmix/core/initial_state.hpp"
#include "granmix/engine/event.hpp"
#include "alternate_chunks.hpp"
#include "driver_args.hpp"

namespace {
/// Resident set size in bytes: peak (VmHWM) or current (VmRSS) from /proc/self/status (0 if unavailable).
long long rss_bytes(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind(key, 0) == 0) return std::atoll(line.c_str() + std::string(key).size()) * 1024LL;
  return 0;
}
/// simd = "ab": sse2 against avx512 in alternating chunks of one process (see the file comment).
int ab(granmix::core::Scene sc, const granmix::core::BoxCount& box, double cpp) {
  if (granmix::engine::resolve_event_simd("auto") != "avx512") {
    std::printf("simd=ab: this CPU runs only the SSE2 loop, nothing to compare\n");
    return 0;
  }
  const auto init = granmix::core::make_initial_state(sc.mixture, box, 1);
  sc.engine.simd = "sse2";
  granmix::engine::EventEngine a(sc.mixture, sc.engine, sc.run, init);
  sc.engine.simd = "avx512";
  granmix::engine::EventEngine b(sc.mixture, sc.engine, sc.run, init);
  const double chunk = cpp >= 100 ? 1.0 : 0.5;
  if (cpp < chunk)
    throw granmix::bench::ArgError("simd=ab runs whole chunks of " + std::to_string(chunk) + " cpp: cpp must be at least that");
  const auto t = granmix::bench::alternate_chunks(a, b, cpp, chunk);
  if (a.collisions() != b.collisions()) {
    std::fprintf(stderr, "bench_event: the two loops ran different dynamics (%llu against %llu collisions)\n",
                 static_cast<unsigned long long>(a.collisions()), static_cast<unsigned long long>(b.collisions()));
    return 1;
  }
  const double coll = static_cast<double>(a.collisions());
  // the cpp the chunks ran (whole chunks: 1.3 asked runs 1.0), which the rates are of
  std::printf("N=%lld size_ratio=%g cpp=%g chunks=%zu collisions=%.0f\n", static_cast<long long>(box.N),
              sc.mixture.diameter[0] / sc.mixture.diameter[1], 2.0 * coll / static_cast<double>(box.N), t.ratio.size(), coll);
  std::printf("sse2_collisions_per_second=%.4g avx512_collisions_per_second=%.4g\n", coll / t.ta, coll / t.tb);
  std::printf("time_ratio_sse2_over_avx512 median=%.3f quartiles=%.3f..%.3f\n", t.quantile(0.5), t.quantile(0.25),
              t.quantile(0.75));
  return 0;
}
}  // namespace

int main(int argc, char** argv) try {
  if (const int code = granmix::bench::usage_exit_code(argc, argv, "bench_event [N=32000] [size_ratio=1] [cpp=100] [reference=0] [simd=auto]"); code >= 0) return code;
  namespace gb = granmix::bench;
  if (argc > 6) throw gb::ArgError(std::string("unexpected argument '") + argv[6] + "' (five at most)");
  const long long N = argc > 1 ? gb::int_arg(argv[1], "N", 2, 2147483647LL) : 32000;
  const double ratio = argc > 2 ? gb::num_arg(argv[2], "size_ratio", 0.0, 1e100, true, "(0, 1e100]") : 1.0;
  const double cpp = argc > 3 ? gb::num_arg(argv[3], "cpp", 0.0, 1e9, true, "(0, 1e9]") : 100.0;
  const bool reference = argc > 4 && gb::int_arg(argv[4], "reference", 0, 1) != 0;
  const std::string simd = argc > 5 ? argv[5] : "auto";  // engine.simd: auto, avx512, sse2; ab
  const char* warm_env = std::getenv("GRANMIX_BENCH_WARM");
  const bool warm = warm_env != nullptr && std::strcmp(warm_env, "1") == 0;
  long long base = rss_bytes("VmRSS:");
  granmix::core::Scene sc;
  sc.mixture = granmix::core::Mixture::binary(0.5, 2.0, ratio, 0.2, 0.9, 0.9, 0.9);
  sc.engine.reference = reference;
  sc.engine.simd = simd;
  const auto box = granmix::core::box_for_count(sc.mixture, N);
  if (simd == "ab") return ab(sc, box, cpp);
  if (warm) {
    {
      granmix::engine::EventEngine w(sc, granmix::core::box_for_count(sc.mixture, 500), 2);
      w.advance_to_cpp(2.0);
    }
    base = rss_bytes("VmRSS:");
  }
  const auto t0 = std::chrono::steady_clock::now();
  granmix::engine::EventEngine e(sc, box, 1);
  const auto t1 = std::chrono::steady_clock::now();
  e.advance_to_cpp(cpp);
  const auto t2 = std::chrono::steady_clock::now();
  const double setup = std::chrono::duration<double>(t1 - t0).count();
  const double secs = std::chrono::duration<double>(t2 - t1).count();
  const double coll = static_cast<double>(e.collisions());
  const long long peak = rss_bytes("VmHWM:");
  std::printf("N=%lld size_ratio=%g cpp=%g cells/side=%d simd=%s\n", N, ratio, cpp, e.cells_per_side(),
              granmix::engine::resolve_event_simd(simd).c_str());
  std::printf("setup_s=%.3f run_s=%.3f collisions=%.0f\n", setup, secs, coll);
  std::printf("collisions_per_second=%.4g\n", coll / secs);
  std::printf("events_per_collision=%.4f\n", static_cast<double>(e.events()) / coll);
  std::printf("peak_rss_bytes_per_particle=%.1f (above a baseline of %lld bytes%s)\n",
              static_cast<double>(peak - base) / static_cast<double>(N), base,
              warm ? ", after a 500-particle warm-up engine" : "");
  std::printf("engine_bytes_per_particle=%.1f\n", static_cast<double>(e.memory_bytes()) / static_cast<double>(N));
  // the engine's overlap bound is 1e-9 sigma_ij, checked in each pair's diameter: an absolute
  // bound failed large size ratios on their positions' round-off (size ratio 1e8: -1.5e-8)
  const double g = e.min_gap_over_sigma();
  std::printf("min_gap=%.3g min_gap_over_sigma=%.3g\n", e.min_gap(), g);
  return g < -1e-9 ? 1 : 0;
} catch (const std::exception& ex) {
  std::fprintf(stderr, "bench_event: %s\n", ex.what());
  return 2;
}
