/// \file event_ab_main.cpp
/// Speed of the event engine of this build against the one of another git revision, in one
/// process (built and run by scripts/event_ab.sh, which compiles that revision's engine into the
/// namespace granmix::engine_rev). Both engines start from the same state of the benchmark scene of
/// bench_event (binary x1 = 0.5, m1/m2 = 2, alpha = 0.9, phi = 0.2, rescaling on) and advance in
/// alternating chunks of `chunk` cpp, the order swapped every chunk, so that both see the same
/// spells of a machine whose speed drifts by tens of per cent within minutes.
/// Usage: event_ab [N=32000] [size_ratio=1] [cpp=40] [simd=auto] [chunk=0.1]
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "granmix/core/initial_state.hpp"
#include "granmix/engine/event.hpp"
#include "granmix/engine_rev/event.hpp"
#include "alternate_chunks.hpp"
#include "driver_args.hpp"

int main(int argc, char** argv) try {
  if (const int code = granmix::bench::usage_exit_code(argc, argv, "event_ab [N=32000] [size_ratio=1] [cpp=40] [simd=auto] [chunk=0.1]"); code >= 0) return code;
  const long long N = argc > 1 ? std::atoll(argv[1]) : 32000;
  const double ratio = argc > 2 ? std::atof(argv[2]) : 1.0;
  const double cpp = argc > 3 ? std::atof(argv[3]) : 40.0;
  const std::string simd = argc > 4 ? argv[4] : "auto";
  const double chunk = argc > 5 ? std::atof(argv[5]) : 0.1;
  if (!(N >= 2) || !(ratio > 0.0) || !(cpp > 0.0) || !(chunk > 0.0) || chunk > cpp) {
    std::fprintf(stderr, "event_ab: need N >= 2, size_ratio > 0, cpp > 0 and 0 < chunk <= cpp\n");
    return 2;
  }
  granmix::core::Scene sc;
  sc.mixture = granmix::core::Mixture::binary(0.5, 2.0, ratio, 0.2, 0.9, 0.9, 0.9);
  sc.engine.simd = simd;
  const auto box = granmix::core::box_for_count(sc.mixture, N);
  const auto init = granmix::core::make_initial_state(sc.mixture, box, 1);
  granmix::engine_rev::EventEngine a(sc.mixture, sc.engine, sc.run, init);  // the other revision
  granmix::engine::EventEngine b(sc.mixture, sc.engine, sc.run, init);      // this build
  const auto t = granmix::bench::alternate_chunks(a, b, cpp, chunk);  // ratios REV / this build
  const double ca = static_cast<double>(a.collisions()), cb = static_cast<double>(b.collisions());
  std::printf("N=%lld size_ratio=%g cpp=%g simd=%s chunks=%zu collisions=%.0f\n", N, ratio, cpp, simd.c_str(),
              t.ratio.size(), cb);
  std::printf("rev_collisions_per_second=%.4g build_collisions_per_second=%.4g\n", ca / t.ta, cb / t.tb);
  std::printf("rev_events_per_collision=%.4f build_events_per_collision=%.4f\n", static_cast<double>(a.events()) / ca,
              static_cast<double>(b.events()) / cb);
  std::printf("speed_build_over_rev total=%.3f chunk_median=%.3f quartiles=%.3f..%.3f\n", (t.ta / ca) / (t.tb / cb),
              t.quantile(0.5), t.quantile(0.25), t.quantile(0.75));
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "event_ab: %s\n", e.what());
  return 1;
}
