/// \file run.cpp
/// The shared run driver: sampling, summary figures, replicates on std::threads.
#include "granmix/engine/run.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <exception>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include "granmix/core/error.hpp"
#include "granmix/core/format.hpp"
#include "granmix/core/interrupt.hpp"
#include "granmix/engine/event.hpp"
#include "granmix/engine/soft.hpp"
#include "granmix/theory/enskog.hpp"

namespace granmix::engine {

namespace {
constexpr double kPi = 3.14159265358979323846;

MeanError mean_error(const std::vector<double>& v) {
  MeanError m;
  if (v.empty()) return m;
  double s = 0.0;
  for (double x : v) s += x;
  m.mean = s / static_cast<double>(v.size());
  if (v.size() < 2) {
    m.stderr_ = std::numeric_limits<double>::quiet_NaN();
    return m;
  }
  double q = 0.0;
  for (double x : v) q += (x - m.mean) * (x - m.mean);
  m.stderr_ = std::sqrt(q / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
  return m;
}

/// Peak bytes per particle of one event engine: measured 143.6-148.4 above the process baseline
/// at N = 32 000 (bench_event, 18 runs) and 132 at 256 000; 160 leaves a margin.
constexpr double kEventBytesPerParticle = 160.0;
/// Bytes per particle of one kept snapshot (core::Snapshot: six doubles and the species).
constexpr double kSnapshotBytesPerParticle = 52.0;

std::string gib(double bytes) { return core::format_number(bytes / (1024.0 * 1024.0 * 1024.0), 3) + " GiB"; }
}  // namespace

double available_memory_bytes() {
  std::ifstream f("/proc/meminfo");
  std::string line;
  while (std::getline(f, line))  // "MemAvailable:   24207480 kB" (some lines have no unit)
    if (line.rfind("MemAvailable:", 0) == 0) return std::atof(line.c_str() + 13) * 1024.0;
  return 0.0;
}

namespace {
/// Records a schedule of interval `every` makes over `cpp`: at 0, every interval, and at the end.
double records_over(double cpp, double every) { return std::floor(cpp / every) + 2.0; }
/// The smallest interval within kMaxRecordsPerRun over `cpp`, written with the digits it needs
/// (at six digits run.cpp = 1e6 read "raise run.sample_every_cpp = 1 to at least 1"), rounded up.
std::string least_interval(double cpp) {
  const double need = cpp / (kMaxRecordsPerRun - 2.0);
  for (int digits = 3; digits <= 17; ++digits) {
    const std::string text = core::format_number(need * (1.0 + std::pow(10.0, -digits)), digits);
    const double v = std::stod(text);
    if (records_over(cpp, v) <= kMaxRecordsPerRun && v <= need * 1.001) return text;
  }
  return core::format_number(need);
}
}  // namespace

void check_records(const core::Scene& scene, bool keep_snapshots) {
  const double cpp = scene.run.cpp;
  auto check = [&](const char* key, double every) {
    if (!(every > 0.0)) return;
    const double n = records_over(cpp, every);
    if (n <= kMaxRecordsPerRun) return;
    std::ostringstream m;
    m << key << " = " << core::format_number(every) << " makes up to " << (n < 1e18 ? std::to_string(static_cast<long long>(n)) : core::format_number(n))
      << " records over run.cpp = " << core::format_number(cpp) << ", more than the " << static_cast<long long>(kMaxRecordsPerRun)
      << " allowed per run: raise " << key << " to at least " << least_interval(cpp)
      << " or shorten run.cpp";
    throw core::InputError(m.str());
  };
  check("run.sample_every_cpp", scene.run.sample_every_cpp);
  if (scene.analysis.vortex) check("analysis.modes_every_cpp", scene.analysis.modes_every_cpp);
  if (keep_snapshots) check("output.snapshots_every_cpp", scene.output.snapshots_every_cpp);
}

void check_detector(const core::Scene& scene) {
  if (!scene.analysis.vortex) return;
  // (before 2026-12-22 scene check passed analysis.shells = 1, and analysis.low_n2 = 4 with the
  // default 4 shells, and the run stopped after the whole simulation: "detector: the series needs
  // shells on both sides of low_n2"; a helper's probe)
  const std::vector<int> n2 = analysis::lowest_shells(16);  // the most analysis.shells allows
  const int shells = scene.analysis.shells;
  if (shells < 1 || shells > static_cast<int>(n2.size())) return;  // (the scene's own range check names it)
  const int last = n2[static_cast<std::size_t>(shells - 1)];
  if (last > scene.analysis.low_n2) return;
  int need = 0;  // the fewest shells with one above low_n2
  while (need < static_cast<int>(n2.size()) && n2[static_cast<std::size_t>(need)] <= scene.analysis.low_n2) ++need;
  need = need < static_cast<int>(n2.size()) ? need + 1 : 0;
  throw core::InputError("analysis.shells = " + std::to_string(shells) + " records |n|^2 up to " +
                         std::to_string(last) + ", none above analysis.low_n2 = " +
                         std::to_string(scene.analysis.low_n2) +
                         ": the vortex detector compares the shells up to low_n2 with those above; raise analysis.shells to " +
                         (need > 0 ? "at least " + std::to_string(need) : std::string("more")) +
                         ", lower analysis.low_n2, or set analysis.vortex = false");
}

void check_memory(const core::Scene& scene, const core::BoxCount& box, int parallel, int replicates,
                  bool keep_snapshots, double available) {
  if (!(available > 0.0)) return;
  const double N = static_cast<double>(box.N);
  const bool soft = scene.engine.kind == "soft";
  const double per = soft ? soft_host_bytes_per_particle(static_cast<long>(box.N)) : kEventBytesPerParticle;
  const double engines = static_cast<double>(parallel) * N * per;
  double count = 0.0;  // snapshots kept for the output file (replicate 0 only)
  if (keep_snapshots) {
    const double every = scene.output.snapshots_every_cpp;
    count = every > 0.0 ? std::floor(scene.run.cpp / every) + 1.0 : 1.0;
  }
  const double snaps = count * N * kSnapshotBytesPerParticle;
  // The time series and mode records of every replicate, kept until the run ends: an Observables
  // with its two vectors (s and s^2 words) and a ModeRecord with its four (3 per shell, 2 complex
  // per wave vector), each vector's heap block with ~32 bytes of allocator overhead.
  const double s = scene.mixture.species();
  const double sample_bytes = sizeof(Observables) + 8.0 * s + 8.0 * s * s + 2 * 32.0;
  const double samples =
      scene.run.sample_every_cpp > 0.0 ? records_over(scene.run.cpp, scene.run.sample_every_cpp) : 0.0;
  double record_bytes = 0.0, records = 0.0;
  if (scene.analysis.vortex && scene.analysis.modes_every_cpp > 0.0) {
    const analysis::ModeRecorder rec(scene.analysis.shells, box.L, box.N);
    record_bytes = sizeof(analysis::ModeRecord) + 3.0 * 8.0 * scene.analysis.shells +
                   2.0 * sizeof(analysis::Complex) * static_cast<double>(rec.vectors().size()) + 4 * 32.0;
    records = records_over(scene.run.cpp, scene.analysis.modes_every_cpp);
  }
  const double series = static_cast<double>(replicates) * (samples * sample_bytes + records * record_bytes);
  if (engines + snaps + series <= available) return;
  std::ostringstream m;
  m << "the run needs about " << gib(engines + snaps + series) << " of memory, more than the " << gib(available)
    << " this machine has available (MemAvailable): box.N = " << box.N << " particles x ~" << per
    << " bytes per particle (engine.kind = \"" << scene.engine.kind << "\") x " << parallel
    << " replicate(s) at once";
  if (count > 0) m << " + " << static_cast<long long>(count) << " snapshot(s) of " << kSnapshotBytesPerParticle << " bytes per particle";
  m << " + the time series of " << replicates << " replicate(s) (" << gib(series) << ")";
  if (series > 0.5 * available)
    m << "; raise run.sample_every_cpp" << (records > 0 ? " or analysis.modes_every_cpp" : "")
      << ", or lower run.replicates";
  else if (count > 0 && engines + series <= available)
    m << "; raise output.snapshots_every_cpp (or leave output.file empty)";
  else if (parallel > 1 && engines / parallel + snaps + series <= available)
    m << "; lower run.threads (replicates at once) or box.N";
  else
    m << "; lower box.N";
  throw core::InputError(m.str());
}

std::unique_ptr<Engine> make_engine(const core::Scene& scene, const core::BoxCount& box, std::uint64_t seed) {
  if (scene.engine.kind == "event") return std::make_unique<EventEngine>(scene, box, seed);
  if (scene.engine.kind == "soft") return make_soft_engine(scene, box, seed);
  throw core::InputError("engine.kind = \"" + scene.engine.kind + "\" is not one of \"event\", \"soft\"");
}

Summary summarise(const core::Scene& scene, const core::BoxCount& box, const std::vector<Observables>& series) {
  Summary out;
  const core::Mixture& m = scene.mixture;
  const int s = m.species();
  const double skip = scene.run.skip_cpp;
  // Enskog cpp rate / nu_H at given partial temperatures (scale free: both go as sqrt(T)),
  // at the realised density of the box.
  theory::MixtureParams p;
  p.mass = m.mass;
  p.diameter = m.diameter;
  p.fraction.resize(static_cast<std::size_t>(s));
  for (int a = 0; a < s; ++a) p.fraction[a] = static_cast<double>(box.N_i[a]) / static_cast<double>(box.N);
  p.alpha = Eigen::MatrixXd::Ones(s, s);
  p.phi = box.phi_realised;
  const double n = static_cast<double>(box.N) / (box.L * box.L * box.L);
  const double sref = m.sigma_ref();
  auto enskog_over_nuH = [&](const std::vector<double>& Ti, double T) {
    Eigen::VectorXd t(s);
    for (int a = 0; a < s; ++a) t[a] = Ti[a];
    const Eigen::MatrixXd nu = theory::collision_rates(p, t);
    double r = 0.0;
    for (int a = 0; a < s; ++a)
      for (int b = 0; b < s; ++b) r += p.fraction[a] * nu(a, b);
    const double nuH = 16.0 * std::sqrt(kPi) / 5.0 * n * sref * sref * std::sqrt(T / m.mbar());
    return r / nuH;
  };
  double sum_t1 = 0.0, sum_t2 = 0.0, cnt = 0.0, sx = 0, sy = 0, sxx = 0, sxy = 0, dC = 0.0, expected = 0.0;
  double su = 0, suu = 0, suy = 0;  // the same fit against tau
  const Observables* first = nullptr;  // the first sample after skip (the pressure's window)
  for (std::size_t k = 0; k < series.size(); ++k) {
    const Observables& o = series[k];
    if (o.cpp + 1e-12 < skip) continue;
    if (!first) first = &o;
    if (s >= 2 && o.T_i.size() >= 2 && o.T > 0.0) {
      sum_t1 += o.T_i[0] / o.T;
      sum_t2 += o.T_i[1] / o.T;
    }
    cnt += 1.0;
    sx += o.cpp; sy += o.lnT_unscaled; sxx += o.cpp * o.cpp; sxy += o.cpp * o.lnT_unscaled;
    su += o.tau; suu += o.tau * o.tau; suy += o.tau * o.lnT_unscaled;
    if (k > 0 && series[k - 1].cpp + 1e-12 >= skip) {
      // per interval: expected Enskog cpp = (rate/nu_H) * 2 dtau, at the interval's mean T_i/T
      const Observables& a = series[k - 1];
      std::vector<double> Ti(static_cast<std::size_t>(s));
      for (int q = 0; q < s; ++q) Ti[q] = 0.5 * (a.T_i[q] / a.T + o.T_i[q] / o.T);
      expected += enskog_over_nuH(Ti, 1.0) * 2.0 * (o.tau - a.tau);
      dC += o.cpp - a.cpp;
    }
  }
  // NaN (JSON null, "n/a" in the table) where the samples after skip_cpp do not give the figure:
  // none for T1/T2, fewer than two for the fits and the collision rate (a run that ends at or
  // just after skip_cpp); never a made-up 0 or 1.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.T1_over_T = s < 2 ? 1.0 : (cnt > 0 ? sum_t1 / cnt : nan);
  out.T2_over_T = s < 2 ? 1.0 : (cnt > 0 ? sum_t2 / cnt : nan);
  out.T1_over_T2 = s < 2 ? 1.0 : (cnt > 0 && sum_t2 > 0 ? sum_t1 / sum_t2 : nan);
  const double den = cnt * sxx - sx * sx;
  out.cooling_rate_per_cpp = (cnt >= 2 && den > 0) ? -(cnt * sxy - sx * sy) / den : nan;
  const double den_tau = cnt * suu - su * su;
  out.zeta0_star = (cnt >= 2 && den_tau > 0) ? -0.5 * (cnt * suy - su * sy) / den_tau : nan;
  out.collision_rate_over_enskog = expected > 0 ? dC / expected : nan;
  // p / (n T) = 1 + p_c / (n T): the kinetic part n T and the collisional part, the reduced
  // virial's change over tau's in the window (its tau-weighted mean over the window)
  const double dtau = first ? series.back().tau - first->tau : 0.0;
  out.p_over_nT = (cnt >= 2 && dtau > 0) ? 1.0 + (series.back().virial - first->virial) / dtau : nan;
  if (!series.empty()) {
    std::uint64_t c = 0;
    for (std::size_t q = 0; q < series.back().collisions.size(); ++q) c += series.back().collisions[q];
    // collisions are stored s*s symmetric: count each unordered pair once
    std::uint64_t diag = 0;
    for (int a = 0; a < s; ++a) diag += series.back().collisions[static_cast<std::size_t>(a * s + a)];
    out.collisions = static_cast<double>((c + diag) / 2);
    out.events_per_collision = out.collisions > 0 ? static_cast<double>(series.back().events) / out.collisions : 0.0;
  }
  return out;
}

RunResult run_one(const core::Scene& scene, const core::BoxCount& box, std::uint64_t seed, int replicate,
                  const RunOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(scene.run.sample_every_cpp > 0.0))
    throw core::InputError("run.sample_every_cpp = " + core::format_number(scene.run.sample_every_cpp) + " must be > 0");
  if (!(scene.run.cpp >= 0.0)) throw core::InputError("run.cpp = " + core::format_number(scene.run.cpp) + " must be >= 0");
  RunResult r;
  r.seed = seed;
  // The event engine equilibrates (run.equilibrate_cpp) in its constructor: a RunError there (an
  // interrupt, a stall) ends the run with no record, like one in the loop below.
  std::unique_ptr<Engine> e;
  try {
    e = make_engine(scene, box, seed);
  } catch (const core::RunError& err) {
    if (options.rethrow) throw;
    r.error = err.what();
    r.summary = summarise(scene, box, r.series);
    r.summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }
  const auto t1 = std::chrono::steady_clock::now();

  // Three schedules on one cpp axis: samples, mode records, snapshots. Each is counted by an
  // integer so floating-point steps never drift; the engine advances to the nearest due one.
  const double total = scene.run.cpp;
  struct Schedule {
    double every;
    long done = 0;
    bool on;
    double next(double end) const { return on ? std::min(end, static_cast<double>(done + 1) * every) : end + 1; }
  };
  const bool vortex = scene.analysis.vortex;          // the detector judges the mode records
  const bool record = vortex || options.record_modes;  // the mode records are made
  const bool snaps = options.keep_snapshots && replicate == 0;
  Schedule sample{scene.run.sample_every_cpp, 0, true};
  Schedule modes{scene.analysis.modes_every_cpp, 0, record};
  Schedule snap{scene.output.snapshots_every_cpp > 0 ? scene.output.snapshots_every_cpp : total, 0, snaps};
  std::optional<analysis::ModeRecorder> recorder;
  if (record) {
    recorder.emplace(scene.analysis.shells, box.L, box.N);
    r.modes = recorder->make_series();
  }
  // A record is made only of a state the run has not recorded yet: an engine stops at the first
  // collision (event) or step (soft) at or past its target, so where 2/N cpp per collision, or a
  // soft step's several contacts, exceed a schedule's interval, the next target is already passed
  // and the state is the one just recorded. Such duplicates (same cpp) went into the series, and
  // into the mode records, where the detector refused them ("records must be in increasing cpp":
  // `granmix run scenes/default.toml --engine soft --set engine.overlap=0.1 --set
  // engine.steps_per_contact=10` ended so).
  auto record_all = [&](bool s_due, bool m_due, bool p_due) {
    const double now = e->cpp();
    s_due = s_due && (r.series.empty() || now > r.series.back().cpp);
    m_due = m_due && (r.modes.records.empty() || now > r.modes.records.back().cpp);
    p_due = p_due && (r.snapshots.empty() || now > r.snapshots.back().cpp);
    if (s_due) r.series.push_back(e->observe());
    // Soft engines sum the modes on the device: a host snapshot only when one is to be kept.
    if (m_due && !p_due) {
      if (auto rec = soft_mode_record(*e, *recorder)) {
        r.modes.records.push_back(std::move(*rec));
        return;
      }
    }
    if (m_due || p_due) {
      const core::Snapshot sn = e->snapshot();
      if (m_due) r.modes.records.push_back(recorder->record(sn));
      if (p_due) r.snapshots.push_back(sn);
    }
  };
  try {
    // the state cooling starts from: after an elastic equilibration (run.equilibrate_cpp), which
    // the soft engine runs at its first advance, the event engine at its construction
    e->advance_to_cpp(0.0);
    record_all(true, record, snaps);
    const double eps = 1e-12 * std::max(1.0, total);
    double reached = 0.0;
    while (reached < total - eps) {
      const double target = std::min({sample.next(total), modes.next(total), snap.next(total)});
      e->advance_to_cpp(target);
      reached = target;
      const bool end = reached >= total - eps;
      const bool s_due = reached >= sample.next(total) - eps;
      const bool m_due = modes.on && reached >= modes.next(total) - eps;
      const bool p_due = snap.on && reached >= snap.next(total) - eps;
      if (s_due) ++sample.done;
      if (m_due) ++modes.done;
      if (p_due) ++snap.done;
      record_all(s_due || end, m_due, p_due);
      if (s_due && options.progress) options.progress(replicate, reached, total);
      if (end) break;
      if (core::interrupted()) core::throw_interrupted(reached);
    }
  } catch (const core::RunError& err) {
    if (options.rethrow) throw;
    r.error = err.what();
    // An interrupt leaves the engine in a sound state (it stops between events or steps): where
    // it stopped inside an advance, past the last record, its state there is recorded too (a
    // sample, and the last snapshot for the output file), so the output ends where the run did.
    // After any other stop the state is what went wrong, and the records end before it: a stall
    // (the clock standing still while collisions are counted: inelastic collapse, sticking
    // pairs) leaves samples at ever more cpp and no time, which the cooling fit read as a rate of
    // ~1e-16 per cpp (alpha = 0.1 without the TC model: frozen from 5 to 25 cpp). Trailing samples
    // whose clock advanced less than 1e-6 of the run's mean time per cpp are dropped.
    if (!core::interrupted() && r.series.size() >= 3) {
      const auto& first = r.series.front();
      auto frozen = [&](const Observables& a, const Observables& b) {
        const double mean = (b.time - first.time) / std::max(b.cpp - first.cpp, 1e-300);
        return b.cpp > a.cpp && b.time - a.time < 1e-6 * mean * (b.cpp - a.cpp);
      };
      while (r.series.size() >= 3 && frozen(r.series[r.series.size() - 2], r.series.back())) r.series.pop_back();
      const double last = r.series.back().cpp;
      while (!r.modes.records.empty() && r.modes.records.back().cpp > last) r.modes.records.pop_back();
      while (r.snapshots.size() > 1 && r.snapshots.back().cpp > last) r.snapshots.pop_back();
    }
    // The sample and the snapshot are checked apart: an interrupt seen right after a sample (the
    // loop's check) leaves the sample in place but the last snapshot behind it (before 2026-12-22
    // the file of such a run held only the snapshot at 0 cpp, which `granmix spectrum` analysed).
    if (core::interrupted() && !r.series.empty()) {
      try {
        const double now = e->observe().cpp;
        const bool s_new = now > r.series.back().cpp;
        const bool p_new = snaps && (r.snapshots.empty() || now > r.snapshots.back().cpp);
        if (s_new || p_new) record_all(s_new, false, p_new);
      } catch (const std::exception&) {  // keep what was recorded before
      }
    }
  }
  const auto t2 = std::chrono::steady_clock::now();
  if (scene.engine.kind == "soft") r.soft = soft_stats(*e);
  r.summary = summarise(scene, box, r.series);
  r.summary.wall_seconds = std::chrono::duration<double>(t2 - t0).count();
  const double cool = std::chrono::duration<double>(t2 - t1).count();
  r.summary.collisions_per_second = cool > 0 ? r.summary.collisions / cool : 0.0;
  if (vortex) {
    r.detector = analysis::detect_vortex(r.modes, analysis::DetectorSettings::from_scene(scene));
    r.summary.vortex_unstable = r.detector->verdict == analysis::Verdict::unstable ? 1.0 : 0.0;
    if (r.detector->vortex_onset_cpp) r.summary.vortex_onset_cpp = *r.detector->vortex_onset_cpp;
  }
  return r;
}

ReplicateResult run_replicates(const core::Scene& scene, const core::BoxCount& box, int replicates, int threads,
                               const RunOptions& options) {
  if (replicates < 1) throw core::InputError("run.replicates = " + std::to_string(replicates) + " must be >= 1");
  if (threads < 0) throw core::InputError("run.threads = " + std::to_string(threads) + " must be >= 0");
  int nt = threads == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : threads;
  nt = std::max(1, std::min(nt, replicates));
  // Kokkos's host backends are driven from the thread that initialised them: soft replicates run
  // one after the other on the calling thread, each on every Kokkos thread.
  if (scene.engine.kind == "soft") nt = 1;
  check_detector(scene);
  // the records as the run makes them: mode records also where only the caller asks for them
  core::Scene recorded = scene;
  recorded.analysis.vortex = scene.analysis.vortex || options.record_modes;
  check_records(recorded, options.keep_snapshots);
  check_memory(recorded, box, nt, replicates, options.keep_snapshots,
               options.available_memory < 0.0 ? available_memory_bytes() : options.available_memory);
  ReplicateResult out;
  out.runs.resize(static_cast<std::size_t>(replicates));
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr first;
  std::mutex mu;
  auto worker = [&]() {
    for (;;) {
      // after a SIGINT/SIGTERM no replicate starts (the started ones stop at their next record)
      if (failed.load() || core::interrupted()) return;
      const int r = next.fetch_add(1);
      if (r >= replicates) return;
      try {
        out.runs[static_cast<std::size_t>(r)] =
            run_one(scene, box, scene.run.seed + static_cast<std::uint64_t>(r), r, options);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!first) first = std::current_exception();
        failed = true;
        return;
      }
    }
  };
  if (scene.engine.kind == "soft") {
    worker();  // on the calling thread, the one that initialised Kokkos
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < nt; ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  }
  if (first) std::rethrow_exception(first);
  // interrupted: keep the replicates that started (0 .. next - 1: indices are taken in order)
  const int started = std::min(next.load(), replicates);
  if (started < replicates) {
    if (started == 0) core::throw_interrupted(0.0);
    out.runs.resize(static_cast<std::size_t>(started));
  }
  out.summary = summarise_replicates(out.runs);
  return out;
}

ReplicateSummary summarise_replicates(const std::vector<RunResult>& runs) {
  ReplicateSummary out;
  auto collect_run = [&](auto f) {  // mean and standard error over the runs of f(run)
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(f(r));
    return mean_error(v);
  };
  auto collect = [&](double Summary::*f) { return collect_run([f](const RunResult& r) { return r.summary.*f; }); };
  // T1/T2 of the ensemble: the ratio of the replicates' mean T_1/T and T_2/T (as within a run),
  // with the ratio estimator's standard error, sqrt(sum_r (a_r - q b_r)^2 / (R (R - 1))) / mean b
  {
    const MeanError a = collect(&Summary::T1_over_T), b = collect(&Summary::T2_over_T);
    out.T1_over_T2.mean = b.mean > 0 ? a.mean / b.mean : std::numeric_limits<double>::quiet_NaN();
    out.T1_over_T2.stderr_ = std::numeric_limits<double>::quiet_NaN();
    const double R = static_cast<double>(runs.size());
    if (runs.size() >= 2 && b.mean > 0) {
      double q = 0.0;
      for (const auto& r : runs) {
        const double d = r.summary.T1_over_T - out.T1_over_T2.mean * r.summary.T2_over_T;
        q += d * d;
      }
      out.T1_over_T2.stderr_ = std::sqrt(q / (R * (R - 1.0))) / b.mean;
    }
  }
  out.cooling_rate_per_cpp = collect(&Summary::cooling_rate_per_cpp);
  out.zeta0_star = collect(&Summary::zeta0_star);
  out.collision_rate_over_enskog = collect(&Summary::collision_rate_over_enskog);
  out.p_over_nT = collect(&Summary::p_over_nT);
  out.wall_seconds = collect(&Summary::wall_seconds);
  out.collisions = collect(&Summary::collisions);
  out.collisions_per_second = collect(&Summary::collisions_per_second);
  out.events_per_collision = collect(&Summary::events_per_collision);
  out.cpp = collect_run([](const RunResult& r) { return r.series.empty() ? 0.0 : r.series.back().cpp; });
  out.tau = collect_run([](const RunResult& r) { return r.series.empty() ? 0.0 : r.series.back().tau; });
  out.tc_elastic = collect_run(
      [](const RunResult& r) { return r.series.empty() ? 0.0 : static_cast<double>(r.series.back().tc_elastic); });
  out.steps = collect_run([](const RunResult& r) { return static_cast<double>(r.soft.steps); });
  out.particle_steps_per_second = collect_run([](const RunResult& r) { return r.soft.particle_steps_per_second; });
  out.dt = collect_run([](const RunResult& r) { return r.soft.dt; });
  for (const auto& r : runs) out.max_overlap_over_sigma = std::max(out.max_overlap_over_sigma, r.soft.max_overlap_over_sigma);
  int first_judged = -1, first_unstable = -1;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const auto& r = runs[k];
    if (!r.detector || r.detector->verdict == analysis::Verdict::undetermined) continue;
    ++out.judged;
    if (first_judged < 0) first_judged = static_cast<int>(k);
    if (r.detector->verdict == analysis::Verdict::unstable) {
      ++out.unstable;
      if (first_unstable < 0) first_unstable = static_cast<int>(k);
      const double on = r.summary.vortex_onset_cpp;
      if (std::isfinite(on) && !(on >= out.earliest_onset_cpp)) out.earliest_onset_cpp = on;
    }
    if (r.detector->cluster_onset_cpp && !(*r.detector->cluster_onset_cpp >= out.earliest_cluster_onset_cpp))
      out.earliest_cluster_onset_cpp = *r.detector->cluster_onset_cpp;
  }
  out.witness = first_unstable >= 0 ? first_unstable : (first_judged >= 0 ? first_judged : 0);
  return out;
}

ReplicateResult run_replicates(const core::Scene& scene, const core::BoxCount& box, const RunOptions& options) {
  return run_replicates(scene, box, scene.run.replicates, scene.run.threads, options);
}

}  // namespace granmix::engine
