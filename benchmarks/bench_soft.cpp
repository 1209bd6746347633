// Soft-sphere engine throughput driver (not a timed test).
// Scene of issue #5: x1 = 0.5, m1/m2 = 2, sigma1/sigma2 = R, alpha = 0.9, phi = 0.2,
// engine.overlap = 0.01, engine.steps_per_contact = 50, run.rescale = false.
// Usage: bench_soft [--N 32768] [--size-ratio 1] [--steps 2000] [--warmup 200] [--repeat 3] [--skin 0.3]
//                   [--shells 4] [--mode-calls 20] [--space auto|default|serial|compare]
//                   [--versus-skin S]
//                   [Kokkos flags, e.g. --kokkos-threads=1]
// --space compare: one engine on Serial (one thread) and one on the default space (its threads),
// from the same initial state, stepped in alternation (`steps` on each, `repeat` rounds), so both
// see the same spells of this shared machine; prints each round's default/Serial ratio, their
// median and each engine's median rate (issue #5's "2 threads at least 1.7x one thread").
// --versus-skin S: the same alternation with two engines on the chosen space, the first with
// the scene's skin (--skin or the default), the second with engine.skin = S.
// Both engines are held at once in either mode (no peak RSS figure is printed for them).
// Prints particle-steps per second (median of the repeats), per thread, the hard-sphere-
// equivalent collisions per second, list rebuilds, and the peak RSS per particle (VmHWM / N, and
// the part above the RSS the process had before the engine was made, which at small N is mostly
// the libraries and the Kokkos runtime). "cpu_per_thread" divides by the CPU time the process
// used instead of the wall time: a figure less distorted when other jobs share the cores.
// Also the time of one mode record of the `shells` lowest shells (analysis.shells) from the on-device
// sums (SoftEngine::mode_record, fenced, host copy of the sums included; median of --mode-calls) and, for
// comparison, through a host snapshot (ModeRecorder::record(snapshot())).
#include <time.h>

#include <Kokkos_Core.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <fstream>
#include <string>
#include <vector>

#include "granmix/core/mixture.hpp"
#include "granmix/engine/soft_impl.hpp"
#include "kernels/runtime.hpp"
#include "driver_args.hpp"

namespace {
long peak_rss_bytes() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6) * 1024L;
  return -1;
}
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
}  // namespace

int main(int argc, char** argv) {
  namespace gb = granmix::bench;
  // The options are checked before Kokkos starts, each against its range (atol/atof read "abc"
  // as 0, a negative --steps cast to unsigned ran for ever, --repeat 0 indexed an empty list,
  // and the engine's InputErrors ended in std::terminate); the thread count through
  // kernels::Runtime, which refuses the counts Kokkos cannot hold (--kokkos-threads=0 crashed).
  long N = 32768, steps = 2000, warmup = 200, repeat = 3, shells = 4, mode_calls = 20;
  double size_ratio = 1.0, skin = -1.0;  // skin < 0: the engine's default
  double skin2 = -1.0;                   // --versus-skin (> 0: compare two skins)
  std::string space = "auto";  // auto: as make_soft_engine; default: Kokkos's default space; serial
  const char* usage =
      "usage: bench_soft [--N 32768] [--size-ratio 1] [--steps 2000] [--warmup 200] [--repeat 3] [--skin 0.3]\n"
      "                  [--shells 4] [--mode-calls 20] [--space auto|default|serial|compare] [--versus-skin S]\n"
      "                  [Kokkos flags, e.g. --kokkos-threads=1]";
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--help" || a == "-h") {
        std::printf("%s\n", usage);
        return 0;
      }
      if (a.rfind("--kokkos-", 0) == 0) continue;  // Kokkos's own (checked by kernels::Runtime)
      if (i + 1 >= argc) throw gb::ArgError(a + " needs a value\n" + usage);
      const char* v = argv[++i];
      if (a == "--N") N = static_cast<long>(gb::int_arg(v, "--N", 2, 2147483647LL));
      else if (a == "--size-ratio") size_ratio = gb::num_arg(v, "--size-ratio", 0.0, 1e100, true, "(0, 1e100]");
      else if (a == "--steps") steps = static_cast<long>(gb::int_arg(v, "--steps", 1, 1000000000000LL));
      else if (a == "--warmup") warmup = static_cast<long>(gb::int_arg(v, "--warmup", 0, 1000000000000LL));
      else if (a == "--repeat") repeat = static_cast<long>(gb::int_arg(v, "--repeat", 1, 1000000));
      else if (a == "--skin") skin = gb::num_arg(v, "--skin", 0.0, 2.0, true, "(0, 2] (engine.skin)");
      else if (a == "--versus-skin") skin2 = gb::num_arg(v, "--versus-skin", 0.0, 2.0, true, "(0, 2] (engine.skin)");
      else if (a == "--shells") shells = static_cast<long>(gb::int_arg(v, "--shells", 1, 16));
      else if (a == "--mode-calls") mode_calls = static_cast<long>(gb::int_arg(v, "--mode-calls", 1, 1000000));
      else if (a == "--space") {
        space = v;
        if (space != "auto" && space != "default" && space != "serial" && space != "compare")
          throw gb::ArgError("--space = '" + space + "' must be auto, default, serial or compare");
      } else {
        throw gb::ArgError("unknown option " + a + "\n" + usage);
      }
    }
    if (space == "compare" && skin2 > 0) throw gb::ArgError("--space compare and --versus-skin are two benchmarks: give one");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_soft: %s\n", e.what());
    return 2;
  }
  granmix::kernels::default_thread_binding();  // keeps stdout one JSON line
  std::unique_ptr<granmix::kernels::Runtime> runtime;
  try {
    runtime = std::make_unique<granmix::kernels::Runtime>(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_soft: %s\n", e.what());
    return 2;
  }
  int rc = 0;
  try {
    granmix::core::Scene sc;
    sc.mixture = granmix::core::Mixture::binary(0.5, 2.0, size_ratio, 0.2, 0.9, 0.9, 0.9);
    sc.engine.kind = "soft";
    sc.engine.overlap = 0.01;
    sc.engine.steps_per_contact = 50;
    sc.run.rescale = false;
    if (skin >= 0) sc.engine.skin = skin;
    const auto box = granmix::core::box_for_count(sc.mixture, N);
    const long rss_before = peak_rss_bytes();
    // The engine on the space make_soft_engine picks (Serial for one host thread), on Kokkos's
    // default space (--space default) or on Serial (--space serial), to measure that choice.
    auto run = [&](auto tag) {
      using Space = decltype(tag);
      granmix::engine::SoftEngine<Space> e(sc, box, 1);
      e.step_n(static_cast<std::uint64_t>(warmup));
      std::vector<double> rates, coll_rates, cpu_rates;
      for (long r = 0; r < repeat; ++r) {
        const double c0 = e.observe().cpp;
        Kokkos::fence();
        const auto t0 = std::chrono::steady_clock::now();
        const double cpu0 = cpu_seconds();
        e.step_n(static_cast<std::uint64_t>(steps));
        Kokkos::fence();
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        cpu_rates.push_back(static_cast<double>(N) * steps / (cpu_seconds() - cpu0));
        const double c1 = e.observe().cpp;
        rates.push_back(static_cast<double>(N) * steps / s);
        coll_rates.push_back((c1 - c0) * 0.5 * N / s);
      }
      // Peak memory of the stepping alone (the snapshot route timed below holds a host copy of the state).
      const long rss_engine = peak_rss_bytes();
      // One mode record: device sums against the host snapshot route.
      const granmix::analysis::ModeRecorder recorder(static_cast<int>(shells), box.L, box.N);
      auto median_seconds = [&](auto&& f) {
        std::vector<double> t;
        for (long c = 0; c < mode_calls; ++c) {
          Kokkos::fence();
          const auto a = std::chrono::steady_clock::now();
          f();
          Kokkos::fence();
          t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
        }
        std::sort(t.begin(), t.end());
        return t[t.size() / 2];
      };
      double sink = 0;
      const double t_dev = median_seconds([&] { sink += e.mode_record(recorder).E_perp[0]; });
      const double t_snap = median_seconds([&] { sink += recorder.record(e.snapshot()).E_perp[0]; });
      std::sort(rates.begin(), rates.end());
      std::sort(coll_rates.begin(), coll_rates.end());
      std::sort(cpu_rates.begin(), cpu_rates.end());
      const auto st = e.stats();
      const double med = rates[rates.size() / 2];
      std::printf(
          "{\"bench\": \"soft\", \"N\": %ld, \"size_ratio\": %g, \"backend\": \"%s\", \"threads\": %d, \"steps\": %ld, "
          "\"repeat\": %ld, \"particle_steps_per_second\": %.4g, \"per_thread\": %.4g, \"min\": %.4g, \"max\": %.4g, "
          "\"cpu_per_thread\": %.4g, \"collisions_per_second\": %.4g, \"list_builds\": %llu, \"list_pairs_per_particle\": %.3g, "
          "\"peak_rss_bytes_per_particle\": %.1f, \"engine_peak_rss_bytes_per_particle\": %.1f, \"mode_shells\": %ld, "
          "\"mode_vectors\": %zu, \"mode_record_device_seconds\": %.4g, \"mode_record_snapshot_seconds\": %.4g, "
          "\"check\": %.3g}\n",
          N, size_ratio, st.backend.c_str(), st.threads, steps, repeat, med, med / st.threads, rates.front(), rates.back(),
          cpu_rates[cpu_rates.size() / 2], coll_rates[coll_rates.size() / 2], static_cast<unsigned long long>(st.list_builds), static_cast<double>(st.list_pairs) / N,
          static_cast<double>(rss_engine) / N, static_cast<double>(rss_engine - rss_before) / N, shells,
          recorder.vectors().size(), t_dev, t_snap, sink / (2.0 * mode_calls));
  
    };
    // Two engines stepped in alternation (see --space compare and --versus-skin): the ratio of
    // the second's rate to the first's in each round, their median and each engine's median.
    auto alternate = [&](auto& first, auto& second, const char* bench, const char* first_key, const char* second_key) {
      first.step_n(static_cast<std::uint64_t>(warmup));
      second.step_n(static_cast<std::uint64_t>(warmup));
      auto rate = [&](auto& e) {
        Kokkos::fence();
        const auto t0 = std::chrono::steady_clock::now();
        e.step_n(static_cast<std::uint64_t>(steps));
        Kokkos::fence();
        return static_cast<double>(N) * steps / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      };
      std::vector<double> r1, r2, ratio;
      std::string rounds;
      for (long r = 0; r < repeat; ++r) {
        // Alternate which engine goes first, so a spell that changes mid-round favours neither.
        double a, b;
        if (r % 2 == 0) {
          a = rate(first);
          b = rate(second);
        } else {
          b = rate(second);
          a = rate(first);
        }
        r1.push_back(a);
        r2.push_back(b);
        ratio.push_back(b / a);
        char buf[64];
        std::snprintf(buf, sizeof buf, "%s%.3f", r ? ", " : "", b / a);
        rounds += buf;
      }
      auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        const std::size_t n = v.size();
        return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
      };
      const auto st1 = first.stats();
      const auto st2 = second.stats();
      std::printf(
          "{\"bench\": \"%s\", \"N\": %ld, \"size_ratio\": %g, \"backend\": \"%s\", \"threads\": %d, "
          "\"steps\": %ld, \"rounds\": %ld, \"%s_particle_steps_per_second\": %.4g, "
          "\"%s_particle_steps_per_second\": %.4g, \"ratio_median\": %.3f, \"ratio_min\": %.3f, "
          "\"ratio_max\": %.3f, \"ratios\": [%s], \"list_builds\": [%llu, %llu], "
          "\"list_pairs_per_particle\": [%.3g, %.3g]}\n",
          bench, N, size_ratio, st2.backend.c_str(), st2.threads, steps, repeat, first_key, median(r1), second_key,
          median(r2), median(ratio), *std::min_element(ratio.begin(), ratio.end()),
          *std::max_element(ratio.begin(), ratio.end()), rounds.c_str(),
          static_cast<unsigned long long>(st1.list_builds), static_cast<unsigned long long>(st2.list_builds),
          static_cast<double>(st1.list_pairs) / N, static_cast<double>(st2.list_pairs) / N);
    };
    auto versus_skin = [&](auto tag) {
      using Space = decltype(tag);
      granmix::core::Scene other = sc;
      other.engine.skin = skin2;
      granmix::engine::SoftEngine<Space> first(sc, box, 1);
      granmix::engine::SoftEngine<Space> second(other, box, 1);
      auto key = [](double v) {
        char b[32];
        std::snprintf(b, sizeof b, "skin_%g", v);
        return std::string(b);
      };
      alternate(first, second, "soft_skin", key(sc.engine.skin).c_str(), key(skin2).c_str());
    };
#if defined(KOKKOS_ENABLE_SERIAL)
    const bool serial = space == "serial" || (space == "auto" && granmix::engine::soft_engine_runs_serial(N));
    if (space == "compare") {
      granmix::engine::SoftEngine<Kokkos::Serial> one(sc, box, 1);
      granmix::engine::SoftEngine<Kokkos::DefaultExecutionSpace> many(sc, box, 1);
      alternate(one, many, "soft_threads", "serial", "threads");
    } else if (skin2 > 0) {
      if (serial)
        versus_skin(Kokkos::Serial());
      else
        versus_skin(Kokkos::DefaultExecutionSpace());
    } else if (serial) {
      run(Kokkos::Serial());
    } else {
      run(Kokkos::DefaultExecutionSpace());
    }
#else
    if (skin2 > 0)
      versus_skin(Kokkos::DefaultExecutionSpace());
    else
      run(Kokkos::DefaultExecutionSpace());
#endif
  } catch (const granmix::core::InputError& e) {
    std::fprintf(stderr, "bench_soft: %s\n", e.what());
    rc = 2;
  } catch (const std::exception& e) {  // a run stopped (core::RunError), memory, ...
    std::fprintf(stderr, "bench_soft: %s\n", e.what());
    rc = 3;
  }
  return rc;  // Kokkos finalised by the Runtime
}
