#pragma once
/// \file alternate_chunks.hpp
/// Two event engines timed in one process: advanced in alternating chunks of `chunk` cpp up to
/// `cpp`, which one goes first swapped every chunk, so that both see the same spells of a
/// machine whose speed drifts within minutes (bench_event's simd=ab, event_ab_main.cpp).
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <vector>

namespace granmix::bench {

struct ChunkTimes {
  double ta = 0.0, tb = 0.0;  ///< total seconds of engine a and engine b
  std::vector<double> ratio;  ///< per chunk: a's seconds / b's, sorted
  /// The f-quantile of the per-chunk ratios (0 where there are none).
  double quantile(double f) const {
    return ratio.empty() ? 0.0 : ratio[static_cast<std::size_t>(f * static_cast<double>(ratio.size() - 1))];
  }
};

template <class A, class B>
ChunkTimes alternate_chunks(A& a, B& b, double cpp, double chunk) {
  using Clock = std::chrono::steady_clock;
  ChunkTimes out;
  int k = 0;
  for (double c = chunk; c <= cpp + 1e-9; c += chunk, ++k) {
    double s[2] = {0.0, 0.0};
    for (int q = 0; q < 2; ++q) {
      const bool run_a = (q == 0) == (k % 2 == 0);
      const auto t0 = Clock::now();
      if (run_a) a.advance_to_cpp(c);
      else b.advance_to_cpp(c);
      s[run_a ? 0 : 1] = std::chrono::duration<double>(Clock::now() - t0).count();
    }
    out.ta += s[0];
    out.tb += s[1];
    if (s[1] > 0.0) out.ratio.push_back(s[0] / s[1]);
  }
  std::sort(out.ratio.begin(), out.ratio.end());
  return out;
}

}  // namespace granmix::bench
