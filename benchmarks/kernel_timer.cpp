/// \file kernel_timer.cpp
/// A Kokkos Tools library that times every named kernel: the wall time from its begin to its end
/// callback, summed per kernel name, printed on stderr at Kokkos::finalize() (largest first, with
/// the call count and the mean time per call). Load it into any granmix binary:
///   KOKKOS_PROFILE_LIBRARY=build/lib/libgranmix_kernel_timer.so build/bin/bench_soft --N 262144 ...
/// Kernels are launched from one host thread, so no locking. On a device backend the times are
/// those of the host between the callbacks (the kernels of a fenced step, in practice).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace {
using Clock = std::chrono::steady_clock;
struct Total {
  double seconds = 0;
  long calls = 0;
};
std::map<std::string, Total> totals;
std::map<std::uint64_t, std::pair<std::string, Clock::time_point>> running;
std::uint64_t next_id = 0;
Clock::time_point started;

void begin(const char* name, std::uint64_t* id) {
  *id = next_id++;
  running[*id] = {name, Clock::now()};
}
void end(std::uint64_t id) {
  const auto it = running.find(id);
  if (it == running.end()) return;
  Total& t = totals[it->second.first];
  t.seconds += std::chrono::duration<double>(Clock::now() - it->second.second).count();
  ++t.calls;
  running.erase(it);
}
}  // namespace

extern "C" {
void kokkosp_init_library(int, std::uint64_t, std::uint32_t, void*) { started = Clock::now(); }
void kokkosp_begin_parallel_for(const char* name, std::uint32_t, std::uint64_t* id) { begin(name, id); }
void kokkosp_end_parallel_for(std::uint64_t id) { end(id); }
void kokkosp_begin_parallel_reduce(const char* name, std::uint32_t, std::uint64_t* id) { begin(name, id); }
void kokkosp_end_parallel_reduce(std::uint64_t id) { end(id); }
void kokkosp_begin_parallel_scan(const char* name, std::uint32_t, std::uint64_t* id) { begin(name, id); }
void kokkosp_end_parallel_scan(std::uint64_t id) { end(id); }
void kokkosp_finalize_library() {
  double in_kernels = 0;
  std::vector<std::pair<double, std::string>> order;
  for (const auto& [name, t] : totals) {
    order.emplace_back(t.seconds, name);
    in_kernels += t.seconds;
  }
  std::sort(order.rbegin(), order.rend());
  std::fprintf(stderr, "kernel_timer: %.3f s in all, %.3f s in kernels\n",
               std::chrono::duration<double>(Clock::now() - started).count(), in_kernels);
  for (const auto& [seconds, name] : order)
    std::fprintf(stderr, "  %9.4f s %9ld calls %10.2f us/call  %s\n", seconds, totals[name].calls,
                 1e6 * seconds / static_cast<double>(totals[name].calls), name.c_str());
}
}
