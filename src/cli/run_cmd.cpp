#include "run_cmd.hpp"

#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>

#include "common.hpp"
#include "granmix/analysis/detector.hpp"
#include "granmix/analysis/modes.hpp"
#include "granmix/analysis/spectra.hpp"
#include "granmix/core/error.hpp"
#include "granmix/core/format.hpp"
#include "granmix/core/interrupt.hpp"
#include "granmix/engine/event.hpp"
#include "granmix/engine/run.hpp"
#include "granmix/engine/soft.hpp"
#include "granmix/io/h5.hpp"
#include "granmix/io/json.hpp"
#include "granmix/io/scene.hpp"
#include "kernels/runtime.hpp"

namespace granmix::cli {

namespace {
using core::InputError;

/// A table entry: "-" for a missing (NaN) figure, "inf" for an infinite one.
std::string fmt(double v, int digits = 6) {
  if (!std::isfinite(v)) return std::isnan(v) ? "-" : "inf";
  return core::format_number(v, digits);
}

/// A value as an error message names it: every digit, and nan, inf or -inf as such (fmt() writes
/// "-" for a missing table entry, which read as "mass[24] = - differs from the mass -").
std::string val(double v) {
  if (std::isnan(v)) return "nan";  // the stream writes "-nan" for a NaN with its sign bit set
  return core::format_number(v, 17);  // inf and -inf print as such
}

/// Kokkos is started only for the soft engine, with the --kokkos-* flags of the command line.
struct MaybeKokkos {
  std::unique_ptr<kernels::Runtime> rt;
  MaybeKokkos(bool need, std::vector<std::string> args) {
    if (!need) return;
    std::vector<char*> argv;
    static char name[] = "granmix";
    argv.push_back(name);
    for (auto& a : args) argv.push_back(a.data());
    int argc = static_cast<int>(argv.size());
    argv.push_back(nullptr);
    rt = std::make_unique<kernels::Runtime>(argc, argv.data());
  }
};

core::Scene load(const RunArgs& a) {
  std::vector<std::string> sets = a.sets;
  if (a.engine) sets.push_back("engine.kind=" + io::toml_quote(*a.engine));  // "" too: the scene check names it
  if (!a.out.empty()) sets.push_back("output.file=" + io::toml_quote(a.out));
  // an integer's digits go to the scene key, whose check names its allowed range
  // (100000000000: "outside the allowed range [1, 100000]"); anything else is refused here
  auto integer = [&sets](const std::optional<std::string>& v, const char* flag, const char* key) {
    if (!v) return;
    const std::string& t = *v;
    const std::size_t sign = !t.empty() && (t[0] == '+' || t[0] == '-') ? 1 : 0;
    if (t.size() <= sign || t.find_first_not_of("0123456789", sign) != std::string::npos)
      throw InputError(std::string(flag) + " must be an integer, got '" + t + "'");
    errno = 0;
    (void)std::strtoll(t.c_str(), nullptr, 10);
    if (errno == ERANGE) throw InputError(std::string(flag) + " " + t + " is not representable in 64 bits");
    sets.push_back(std::string(key) + "=" + t);
  };
  integer(a.replicates, "--replicates", "run.replicates");
  integer(a.threads, "--threads", "run.threads");
  return io::load_scene(a.scene, sets);
}

theory::Prediction predict(const core::Mixture& m) {
  try {
    return theory::predict(to_theory(m));
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
}

/// Progress on stderr for runs longer than a few seconds: cpp done over all replicates, ETA.
class Progress {
 public:
  Progress(int replicates, double cpp, bool quiet) : total_(replicates * cpp), done_(replicates, 0.0), quiet_(quiet) {}
  void operator()(int r, double cpp, double) {
    if (quiet_) return;
    std::lock_guard<std::mutex> lock(mu_);
    done_[static_cast<std::size_t>(r)] = cpp;
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (t < 3.0 || t - last_ < 1.0) return;
    last_ = t;
    double d = 0;
    for (double x : done_) d += x;
    const double eta = d > 0 ? t * (total_ - d) / d : 0.0;
    std::fprintf(stderr, "\rgranmix: %.0f / %.0f cpp (all replicates), %.0f s elapsed, ETA %.0f s   ", d, total_, t, eta);
    shown_ = true;
  }
  ~Progress() {
    if (shown_) std::fprintf(stderr, "\n");
  }

 private:
  double total_;
  std::vector<double> done_;
  bool quiet_;
  bool shown_ = false;
  double last_ = 0;
  std::mutex mu_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// A command's figures in the order `--json` prints them; granmix/summary holds the same ones as
/// attributes (numbers as doubles, NaN where the JSON has null, booleans 1/0; strings as string
/// attributes), so the file says what the command said.
class Figures {
 public:
  void number(const std::string& k, double v) { e_.push_back({k, v, {}, Kind::number}); }
  void integer(const std::string& k, double v) { e_.push_back({k, v, {}, Kind::integer}); }
  /// 1 true, 0 false, NaN null
  void boolean(const std::string& k, double v) { e_.push_back({k, v, {}, Kind::boolean}); }
  void text(const std::string& k, const std::string& v) { e_.push_back({k, 0.0, v, Kind::text}); }
  /// The mean and, for more than one replicate, its standard error as `<k>_err`.
  void mean(const std::string& k, const engine::MeanError& m, int R) {
    number(k, m.mean);
    if (R > 1) number(k + "_err", m.stderr_);
  }
  /// A count: an integer for one replicate, the mean with its error for more.
  void count(const std::string& k, const engine::MeanError& m, int R) {
    if (R > 1)
      mean(k, m, R);
    else
      integer(k, m.mean);
  }
  void to_json(io::JsonObject& j) const {
    for (const auto& f : e_) {
      if (f.kind == Kind::text)
        j.str(f.key, f.text);
      else if (!std::isfinite(f.value))
        j.null(f.key);
      else if (f.kind == Kind::integer)
        j.integer(f.key, static_cast<std::int64_t>(f.value));
      else if (f.kind == Kind::boolean)
        j.boolean(f.key, f.value != 0.0);
      else
        j.num(f.key, f.value);
    }
  }
  void to_attributes(io::H5Writer& w, const std::string& group) const {
    std::vector<std::pair<std::string, double>> nums;
    std::vector<std::pair<std::string, std::string>> texts;
    for (const auto& f : e_) {
      if (f.kind == Kind::text)
        texts.push_back({f.key, f.text});
      else
        nums.push_back({f.key, f.value});
    }
    w.attributes(group, nums);
    w.string_attributes(group, texts);
  }

 private:
  enum class Kind { number, integer, boolean, text };
  struct Entry {
    std::string key;
    double value;
    std::string text;
    Kind kind;
  };
  std::vector<Entry> e_;
};

/// The Enskog prediction's figures as granmix/theory attributes.
void write_theory(io::H5Writer& w, const theory::Prediction& th) {
  w.attributes("granmix/theory", {{"T1_over_T2", th.T1_over_T2},
                                  {"zeta0_star", th.zeta0_star},
                                  {"eta_star", th.eta_star},
                                  {"kappa_star", th.kappa_star},
                                  {"p_over_nT", th.p_over_nT},
                                  {"kc_perp", th.kc_perp},
                                  {"L_vortex_over_sigma12", th.L_vortex_over_sigma12},
                                  {"cooling_rate_per_cpp", th.cooling_rate_per_cpp}});
}

void write_series(io::H5Writer& w, const std::string& prefix, const engine::RunResult& r, int s, long long N) {
  const auto& ser = r.series;
  std::vector<double> t, cpp, tau, T, lnT, Ti, coll, vir, gap, tc, ev;
  std::vector<long long> st;  // H5MD steps: the collisions since cooling started (io::h5md_step)
  for (const auto& o : ser) {
    st.push_back(io::h5md_step(o.cpp, N));
    t.push_back(o.time);
    cpp.push_back(o.cpp);
    tau.push_back(o.tau);
    T.push_back(o.T);
    lnT.push_back(o.lnT_unscaled);
    for (int a = 0; a < s; ++a) Ti.push_back(a < static_cast<int>(o.T_i.size()) ? o.T_i[a] : 0.0);
    for (int a = 0; a < s * s; ++a)
      coll.push_back(a < static_cast<int>(o.collisions.size()) ? static_cast<double>(o.collisions[a]) : 0.0);
    vir.push_back(o.virial);
    gap.push_back(o.min_gap);
    tc.push_back(static_cast<double>(o.tc_elastic));
    ev.push_back(static_cast<double>(o.events));
  }
  w.observable(prefix + "cpp", st, t, cpp);
  w.observable(prefix + "tau", st, t, tau);
  w.observable(prefix + "temperature", st, t, T);
  w.observable(prefix + "ln_temperature_unscaled", st, t, lnT);
  w.observable(prefix + "partial_temperature", st, t, Ti, s);
  w.observable(prefix + "collisions", st, t, coll, s * s);
  w.observable(prefix + "virial", st, t, vir);
  w.observable(prefix + "min_gap", st, t, gap);
  w.observable(prefix + "tc_elastic", st, t, tc);
  w.observable(prefix + "events", st, t, ev);
  if (!r.modes.records.empty()) {
    const auto& recs = r.modes.records;
    const int sh = static_cast<int>(r.modes.shells.size());
    std::vector<double> mt, mcpp, mtau, mT, mnorm, ep, epa, ed, shells(r.modes.shells.begin(), r.modes.shells.end());
    std::vector<long long> mst;
    for (const auto& m : recs) {
      mst.push_back(io::h5md_step(m.cpp, N));
      mt.push_back(m.time);
      mcpp.push_back(m.cpp);
      mtau.push_back(m.tau);
      mT.push_back(m.T);
      mnorm.push_back(m.norm);
      for (int k = 0; k < sh; ++k) {
        ep.push_back(m.E_perp[k]);
        epa.push_back(m.E_par[k]);
        ed.push_back(m.E_density[k]);
      }
    }
    w.observable(prefix + "modes/cpp", mst, mt, mcpp);
    w.observable(prefix + "modes/tau", mst, mt, mtau);
    w.observable(prefix + "modes/temperature", mst, mt, mT);
    w.observable(prefix + "modes/norm", mst, mt, mnorm);
    w.observable(prefix + "modes/E_perp", mst, mt, ep, sh);
    w.observable(prefix + "modes/E_par", mst, mt, epa, sh);
    w.observable(prefix + "modes/E_density", mst, mt, ed, sh);
    w.constant(prefix + "modes/shells", shells);  // time-independent: H5MD's plain dataset
    // the scaled transverse amplitudes the relaxation fit correlates (ModeRecord::w_perp), real and
    // imaginary parts interleaved: [T][2 x (2 polarisations x V vectors)], and the vectors (n_x,
    // n_y, n_z per row, shell by shell, in units of 2 pi / L)
    const std::size_t nw = recs.front().w_perp.size();
    bool same = nw > 0;
    for (const auto& m : recs) same = same && m.w_perp.size() == nw;
    if (same) {
      std::vector<double> wp;
      wp.reserve(2 * nw * recs.size());
      for (const auto& m : recs)
        for (const auto& c : m.w_perp) {
          wp.push_back(c.real());
          wp.push_back(c.imag());
        }
      w.observable(prefix + "modes/w_perp", mst, mt, wp, static_cast<int>(2 * nw));
      std::vector<double> vec;
      for (const auto& v : r.modes.vectors) {
        vec.push_back(v.nx);
        vec.push_back(v.ny);
        vec.push_back(v.nz);
      }
      w.constant(prefix + "modes/vectors", vec, 3);
    }
  }
}

/// granmix/replicates: one row per replicate (index k: observables/ for k = 0, else
/// observables/replicate_k/), its seed and figures, so that an ensemble's verdicts (the fraction
/// of unstable replicates at each box size, as in the paper's Figs. 2-3) need no re-analysis.
/// NaN where a figure does not exist: the verdict of a run the detector did not judge (too short,
/// analysis.vortex off), the onset of a stable run, the figures of a run too short for them.
void write_replicate_table(io::H5Writer& w, const engine::ReplicateResult& res) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<unsigned long long> seed;
  std::vector<double> unstable, onset, clusters, T12, T1T, T2T, cool, rate, pres, cpp, stopped;
  for (const auto& r : res.runs) {
    seed.push_back(static_cast<unsigned long long>(r.seed));
    const bool judged = r.detector && r.detector->verdict != analysis::Verdict::undetermined;
    unstable.push_back(judged ? (r.detector->verdict == analysis::Verdict::unstable ? 1.0 : 0.0) : nan);
    onset.push_back(judged && r.detector->vortex_onset_cpp ? *r.detector->vortex_onset_cpp : nan);
    clusters.push_back(judged && r.detector->cluster_onset_cpp ? *r.detector->cluster_onset_cpp : nan);
    T12.push_back(r.summary.T1_over_T2);
    T1T.push_back(r.summary.T1_over_T);
    T2T.push_back(r.summary.T2_over_T);
    cool.push_back(r.summary.cooling_rate_per_cpp);
    rate.push_back(r.summary.collision_rate_over_enskog);
    pres.push_back(r.summary.p_over_nT);
    cpp.push_back(r.series.empty() ? 0.0 : r.series.back().cpp);
    stopped.push_back(r.error.empty() ? 0.0 : 1.0);
  }
  w.columns("granmix/replicates", {{"vortex_unstable", unstable},
                                   {"vortex_onset_cpp", onset},
                                   {"cluster_onset_cpp", clusters},
                                   {"T1_over_T2", T12},
                                   {"T1_over_T", T1T},  // the ensemble's T1/T2 is sum T1_over_T / sum T2_over_T
                                   {"T2_over_T", T2T},
                                   {"cooling_rate_per_cpp", cool},
                                   {"collision_rate_over_enskog", rate},
                                   {"p_over_nT", pres},
                                   {"cpp", cpp},
                                   {"stopped", stopped}},
            {{"seed", seed}});
}

/// The file of `run` and `modes`: the resolved scene, the theory, the figures as granmix/summary
/// (its "error" always present: "" when the run did not stop early), and, with `res`, every
/// replicate's series, the replicates table and the first replicate's snapshots.
void write_run_file(io::H5Writer& w, const core::Scene& sc, const theory::Prediction& th, const Figures& fig,
                    const std::string& error, const engine::ReplicateResult* res, long long N) {
  w.scene(io::scene_to_toml(sc));
  write_theory(w, th);
  fig.to_attributes(w, "granmix/summary");
  if (error.empty()) w.string_attributes("granmix/summary", {{"error", ""}});
  if (!res) return;
  const int s = sc.mixture.species();
  write_series(w, "", res->runs.front(), s, N);
  for (std::size_t k = 1; k < res->runs.size(); ++k)
    write_series(w, "replicate_" + std::to_string(k) + "/", res->runs[k], s, N);
  write_replicate_table(w, *res);
  w.snapshots(res->runs.front().snapshots);
}

/// The message of the first replicate (in seed order) that stopped early, "" when none did.
std::string first_stop(const engine::ReplicateResult& res) {
  for (const auto& r : res.runs)
    if (!r.error.empty()) return "replicate seed " + std::to_string(r.seed) + ": " + r.error;
  return "";
}

}  // namespace

/// A run or modes stopped by a signal before any result (before any replicate had started, or
/// for `modes` before any had finished): the file and the JSON still say what was asked and why
/// nothing ran (before 2026-12-22 the file held only h5md/ and --json printed nothing; `modes`
/// wrote neither). Returns the exit status.
int stopped_with_nothing(const RunArgs& a, const core::Scene& sc, const core::BoxCount& box,
                         const theory::Prediction& th, io::H5Writer* h5, const std::string& why) {
  Figures fig;
  fig.text("engine", sc.engine.kind);
  fig.integer("N", static_cast<double>(box.N));
  fig.number("L_over_sigma12", box.L_over_sigma_ref);
  fig.integer("replicates", 0);
  fig.number("theory_L_vortex_over_sigma12", th.L_vortex_over_sigma12);
  if (!sc.output.file.empty()) fig.text("output", sc.output.file);
  fig.text("error", why);
  if (h5) {
    write_run_file(*h5, sc, th, fig, why, nullptr, static_cast<long long>(box.N));
    h5->commit();
  }
  if (a.json) {
    io::JsonObject j;
    fig.to_json(j);
    std::cout << j.str() << "\n";
  }
  std::cerr << "granmix: run stopped: " << why << (h5 ? " (output written up to there)" : "") << "\n";
  return core::stopped_exit_status();
}

int run_cmd(const RunArgs& a, std::vector<std::string> kokkos_args) {
  core::catch_interrupts();  // Ctrl-C / SIGTERM: stop, write what was simulated, exit 128 + signal
  core::Scene sc = load(a);
  const core::BoxCount box = resolve_box(sc);
  const theory::Prediction th = predict(sc.mixture);
  const MaybeKokkos kokkos(sc.engine.kind == "soft", std::move(kokkos_args));
  Progress progress(sc.run.replicates, sc.run.cpp, a.quiet || a.json);
  engine::RunOptions opt;
  opt.progress = [&progress](int r, double c, double t) { progress(r, c, t); };
  opt.keep_snapshots = !sc.output.file.empty();
  opt.rethrow = false;  // keep what was simulated, write it, then report the stop
  std::unique_ptr<io::H5Writer> h5;
  if (!sc.output.file.empty()) h5 = std::make_unique<io::H5Writer>(sc.output.file);  // fail before running
  const auto t0 = std::chrono::steady_clock::now();
  engine::ReplicateResult res;
  try {
    res = engine::run_replicates(sc, box, opt);
  } catch (const core::RunError& e) {
    if (!core::interrupted()) throw;
    return stopped_with_nothing(a, sc, box, th, h5.get(), e.what());
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // the replicates that ran: all of them, or those that had started when a signal stopped the run
  const int R = static_cast<int>(res.runs.size());
  const std::string error = first_stop(res);
  const auto& S = res.summary;
  const auto& r0 = res.runs.front();
  const auto& witness = res.runs[static_cast<std::size_t>(S.witness)];  // the ensemble's verdict's replicate
  const int s = sc.mixture.species();
  const bool soft = sc.engine.kind == "soft";
  const engine::SoftStats st = r0.soft;

  // The run's figures (Figures: the JSON and granmix/summary). A verdict exists only where the
  // detector judged a replicate: with R > 1 vortex_unstable is the paper's rule (any judged
  // replicate unstable), vortex_onset_cpp and cluster_onset_cpp the earliest onsets among them,
  // and vortex_reason that of the first replicate whose verdict is the ensemble's (it was the
  // first replicate's, which read "stable: ..." beside vortex_unstable = true: a helper's probe).
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Figures fig;
  fig.text("engine", sc.engine.kind);
  fig.integer("N", static_cast<double>(box.N));
  fig.number("L_over_sigma12", box.L_over_sigma_ref);
  fig.number("L_over_L_vortex", box.L_over_sigma_ref / th.L_vortex_over_sigma12);
  fig.number("phi_realised", box.phi_realised);
  fig.integer("replicates", R);
  fig.mean("cpp", S.cpp, R);
  fig.mean("tau", S.tau, R);
  fig.mean("collisions", S.collisions, R);
  fig.number("wall_seconds", wall);
  fig.mean("collisions_per_second", S.collisions_per_second, R);
  fig.mean("events_per_collision", S.events_per_collision, R);
  fig.mean("T1_over_T2", S.T1_over_T2, R);
  fig.mean("cooling_rate_per_cpp", S.cooling_rate_per_cpp, R);
  fig.mean("collision_rate_over_enskog", S.collision_rate_over_enskog, R);
  fig.mean("p_over_nT", S.p_over_nT, R);
  fig.number("theory_T1_over_T2", th.T1_over_T2);
  fig.number("theory_cooling_rate_per_cpp", th.cooling_rate_per_cpp);
  fig.number("theory_p_over_nT", th.p_over_nT);
  fig.number("theory_L_vortex_over_sigma12", th.L_vortex_over_sigma12);
  fig.count("tc_elastic", S.tc_elastic, R);
  if (sc.analysis.vortex) {
    double unstable = nan, onset = nan;
    if (R == 1) {
      if (r0.detector && r0.detector->verdict != analysis::Verdict::undetermined)
        unstable = r0.detector->verdict == analysis::Verdict::unstable ? 1.0 : 0.0;
      onset = r0.summary.vortex_onset_cpp;
    } else {
      // none judged (every replicate too short for the detector): no verdict, as for one replicate
      if (S.judged > 0) unstable = S.unstable > 0 ? 1.0 : 0.0;
      onset = S.earliest_onset_cpp;
    }
    fig.boolean("vortex_unstable", unstable);
    fig.number("vortex_onset_cpp", onset);
    fig.integer("unstable_replicates", S.unstable);
    fig.integer("judged_replicates", S.judged);
    if (witness.detector) fig.text("vortex_reason", witness.detector->reason);
    fig.integer("vortex_reason_replicate", S.witness);
    fig.number("cluster_onset_cpp", S.earliest_cluster_onset_cpp);
  }
  if (soft) {
    fig.count("steps", S.steps, R);
    fig.mean("particle_steps_per_second", S.particle_steps_per_second, R);
    fig.number("max_overlap_over_sigma", S.max_overlap_over_sigma);  // the largest over the replicates
    fig.mean("dt", S.dt, R);
    fig.integer("threads", st.threads);
    fig.text("kokkos_backend", st.backend);
  } else {
    fig.text("simd", engine::resolve_event_simd(sc.engine.simd));  // the pair-time loop that ran
  }
  if (!sc.output.file.empty()) fig.text("output", sc.output.file);
  if (!error.empty()) fig.text("error", error);

  if (h5) {
    write_run_file(*h5, sc, th, fig, error, &res, static_cast<long long>(box.N));
    if (!sc.analysis.vortex)  // the ensemble's counts, whatever the scene
      h5->attributes("granmix/summary", {{"unstable_replicates", static_cast<double>(S.unstable)},
                                         {"judged_replicates", static_cast<double>(S.judged)}});
    h5->commit();
  }

  if (a.json) {
    io::JsonObject j;
    fig.to_json(j);
    std::cout << j.str() << "\n";
  } else {
    std::cout << "granmix run: " << sc.engine.kind << " engine, N = " << box.N << ", L/sigma12 = " << fmt(box.L_over_sigma_ref)
              << " (" << fmt(box.L_over_sigma_ref / th.L_vortex_over_sigma12, 4) << " L_vortex), phi = "
              << fmt(box.phi_realised) << ", " << R << " replicate(s), " << fmt(S.cpp.mean) << " cpp"
              << (R > 1 ? " (mean)" : "") << ", wall " << fmt(wall, 3)
              << " s\n\n";
    std::cout << "  " << std::left << std::setw(30) << "quantity" << std::setw(26) << "simulation" << "Enskog theory\n";
    auto row = [&](const std::string& name, const engine::MeanError& m, double theory) {
      std::string v = fmt(m.mean);
      if (!std::isfinite(m.mean)) v = "n/a (ends by skip_cpp)";
      else if (R > 1) v += " +- " + fmt(m.stderr_, 2);
      std::cout << "  " << std::left << std::setw(30) << name << std::setw(26) << v << fmt(theory) << "\n";
    };
    if (s >= 2) row("T1/T2 (after skip)", S.T1_over_T2, th.T1_over_T2);
    row("-dlnT/dC (cooling per cpp)", S.cooling_rate_per_cpp, th.cooling_rate_per_cpp);
    row("collision rate / Enskog", S.collision_rate_over_enskog, 1.0);
    row("p / (n T) (after skip)", S.p_over_nT, th.p_over_nT);
    std::cout << "  " << std::left << std::setw(30) << "collisions per second" << fmt(S.collisions_per_second.mean, 3) << "\n";
    if (sc.analysis.vortex) {
      std::cout << "\n  vortex detector: " << S.unstable << " of " << R << " replicate(s) unstable";
      if (S.judged < R)
        std::cout << " (" << S.judged << " of " << R << " judged; a replicate too short for the detector has no verdict)";
      if (std::isfinite(S.earliest_onset_cpp)) std::cout << ", earliest onset at " << fmt(S.earliest_onset_cpp) << " cpp";
      std::cout << " (theory: " << (box.L_over_sigma_ref > th.L_vortex_over_sigma12 ? "unstable" : "stable")
                << " at L/L_vortex = " << fmt(box.L_over_sigma_ref / th.L_vortex_over_sigma12, 4) << ")\n";
      if (witness.detector)
        std::cout << "  " << (R == 1 ? std::string("verdict")
                                     : "replicate " + std::to_string(S.witness) + " (seed " + std::to_string(witness.seed) + ")")
                  << ": "
                  << witness.detector->reason << "\n";
    }
    if (soft)
      std::cout << "\n  soft engine: "
                << (R > 1 ? fmt(S.steps.mean) : std::to_string(std::llround(S.steps.mean))) << " steps" << (R > 1 ? " (mean)" : "") << ", dt = "
                << fmt(S.dt.mean) << ", largest overlap " << fmt(S.max_overlap_over_sigma) << " sigma12"
                << (R > 1 ? " (all replicates)" : "") << ", " << st.threads << " thread(s) on " << st.backend << "\n";
    if (!sc.output.file.empty()) std::cout << "\n  output: " << sc.output.file << "\n";
  }
  if (!error.empty()) {
    std::cerr << "granmix: run stopped: " << error << (h5 ? " (output written up to there)" : "") << "\n";
    return core::stopped_exit_status();
  }
  return 0;
}

int spectrum_cmd(const std::string& file, bool json, int grid) {
  // Every array of the file is checked against the others before it is indexed: the file may be
  // another program's H5MD, or edited (a hand-made file with species -1, no snapshot or a short
  // velocity array crashed this command, and species 1e9 asked for 8 GB of masses).
  auto bad = [&file](const std::string& what) { return InputError(file + ": " + what); };
  std::vector<std::size_t> shape, vshape;
  std::vector<double> pos;
  try {
    pos = io::h5_read_doubles(file, "/particles/all/position/value", &shape);
  } catch (const InputError&) {
    // a granmix run that stopped before its first snapshot (e.g. interrupted while it
    // equilibrated) says why in its summary
    std::string why;
    try {
      why = io::h5_read_string_attribute(file, "/granmix/summary", "error");
    } catch (const InputError&) {
    }
    if (why.empty()) throw;
    throw bad("no snapshot (/particles/all/position/value): the run stopped before it recorded one (" + why + ")");
  }
  if (shape.size() != 3 || shape[2] != 3) throw bad("/particles/all/position/value is not [S][N][3]");
  const std::size_t S = shape[0], N = shape[1];
  if (S == 0 || N == 0) throw bad("/particles/all/position/value holds no snapshot (shape [" + std::to_string(S) + "][" + std::to_string(N) + "][3])");
  const auto vel = io::h5_read_doubles(file, "/particles/all/velocity/value", &vshape);
  if (vshape != shape) throw bad("/particles/all/velocity/value must have the shape of the positions, [" + std::to_string(S) + "][" + std::to_string(N) + "][3]");
  const auto mass = io::h5_read_doubles(file, "/particles/all/mass");
  const auto species_d = io::h5_read_doubles(file, "/particles/all/species");
  if (mass.size() != N || species_d.size() != N)
    throw bad("/particles/all/mass and /particles/all/species must hold N = " + std::to_string(N) + " values (they hold " +
              std::to_string(mass.size()) + " and " + std::to_string(species_d.size()) + ")");
  const auto edges = io::h5_read_doubles(file, "/particles/all/box/edges");
  if (edges.empty() || !(edges[0] > 0) || !std::isfinite(edges[0]))
    throw bad("/particles/all/box/edges must hold the box side, a finite number > 0");
  for (double e : edges)
    if (e != edges[0]) throw bad("/particles/all/box/edges: the box must be a cube (equal edges)");
  const auto cpps = io::h5_read_doubles(file, "/particles/all/position/cpp");
  if (cpps.size() != S) throw bad("/particles/all/position/cpp must hold one value per snapshot (" + std::to_string(S) + ")");
  core::Snapshot snap;
  snap.L = edges[0];
  snap.cpp = cpps.back();
  const std::size_t off = (S - 1) * N * 3;
  int ns = 0;
  for (std::size_t i = 0; i < N; ++i) {
    snap.x.push_back(pos[off + 3 * i]);
    snap.y.push_back(pos[off + 3 * i + 1]);
    snap.z.push_back(pos[off + 3 * i + 2]);
    snap.vx.push_back(vel[off + 3 * i]);
    snap.vy.push_back(vel[off + 3 * i + 1]);
    snap.vz.push_back(vel[off + 3 * i + 2]);
    const double spd = species_d[i];
    if (!(spd >= 0 && spd < 256) || spd != std::floor(spd))
      throw bad("/particles/all/species[" + std::to_string(i) + "] = " + (std::isnan(spd) ? std::string("nan") : fmt(spd, 6)) +
                ", need an integer in [0, 255]");
    const int sp = static_cast<int>(spd);
    snap.species.push_back(sp);
    ns = std::max(ns, sp + 1);
  }
  snap.mass.assign(static_cast<std::size_t>(ns), 0.0);
  std::vector<char> seen(static_cast<std::size_t>(ns), 0);
  for (std::size_t i = 0; i < N; ++i) {
    const auto a = static_cast<std::size_t>(snap.species[i]);
    if (!(mass[i] > 0.0) || !std::isfinite(mass[i]))
      throw bad("/particles/all/mass[" + std::to_string(i) + "] = " + val(mass[i]) + ", need a finite mass > 0");
    if (seen[a] && !(mass[i] == snap.mass[a]))
      throw bad("/particles/all/mass[" + std::to_string(i) + "] = " + val(mass[i]) + " differs from the mass " +
                val(snap.mass[a]) + " of another particle of species " + std::to_string(a) + " (one mass per species)");
    snap.mass[a] = mass[i];
    seen[a] = 1;
  }
  for (int a = 0; a < ns; ++a)
    if (!seen[static_cast<std::size_t>(a)])
      throw bad("species " + std::to_string(a) + " has no particle (species must be numbered 0, 1, ... without gaps)");
  const auto view = analysis::ParticlesView::of(snap);
  const analysis::ShellSpectrum ex = analysis::exact_shell_spectrum(view, 8);
  std::optional<analysis::ShellSpectrum> gs;
  if (grid > 0) {
    // refused here rather than left to the kernel's out-of-memory kill (M = 1024 with two
    // species is 60 GB; this check is what keeps a --grid the machine cannot hold a message)
    const double need = analysis::GridSpectrum::bytes(grid, ns), avail = engine::available_memory_bytes();
    if (avail > 0.0 && need > 0.9 * avail) {
      int fit = grid;
      while (fit > analysis::GridSpectrum::kMinGrid && analysis::GridSpectrum::bytes(fit, ns) > 0.9 * avail) fit -= 2;
      throw InputError("--grid " + std::to_string(grid) + " needs about " + fmt(need / 1073741824.0, 3) + " GiB for " +
                       std::to_string(ns) + " species, more than 90 % of the " + fmt(avail / 1073741824.0, 3) +
                       " GiB this machine has available (MemAvailable): use --grid " + std::to_string(fit) + " or less");
    }
    gs = analysis::GridSpectrum(grid).compute(view);
  }

  // The detector's verdict from the recorded lowest-shell modes and the stored scene.
  std::optional<analysis::DetectorResult> verdict;
  std::string malformed;
  try {
    const core::Scene sc = io::parse_scene(io::h5_read_string(file, "/granmix/scene"), file + ":/granmix/scene");
    std::vector<std::size_t> ms;
    const auto E = io::h5_read_doubles(file, "/observables/modes/E_perp/value", &ms);
    const auto Ed = io::h5_read_doubles(file, "/observables/modes/E_density/value");
    const auto Ep = io::h5_read_doubles(file, "/observables/modes/E_par/value");
    const auto mc = io::h5_read_doubles(file, "/observables/modes/cpp/value");
    // a plain dataset since 2026-12-22 (H5MD's time-independent form); before, a step/time/value group
    std::vector<double> shells;
    try {
      shells = io::h5_read_doubles(file, "/observables/modes/shells");
    } catch (const InputError&) {
      shells = io::h5_read_doubles(file, "/observables/modes/shells/value");
    }
    analysis::ModeSeries series;
    series.L = snap.L;
    series.N = static_cast<std::int64_t>(N);
    bool shells_ok = true;
    for (double v : shells) {
      shells_ok = shells_ok && v >= 1 && v <= 1e6 && v == std::floor(v);
      series.shells.push_back(shells_ok ? static_cast<int>(v) : 0);
    }
    const std::size_t sh = series.shells.size();
    if (!shells_ok) {
      malformed = "/observables/modes/shells must hold integers n^2 in [1, 1e6]";
      throw InputError(malformed);
    }
    if (E.size() != mc.size() * sh || Ed.size() != E.size() || Ep.size() != E.size()) {
      malformed = "/observables/modes: the E_perp, E_par and E_density series must be [" + std::to_string(mc.size()) +
                  " records][" + std::to_string(sh) + " shells]";
      throw InputError(malformed);
    }
    // values the detector can judge: finite non-negative spectra on a finite increasing cpp axis
    // (NaN or negative spectra gave a "stable" verdict with reasons like "growth -nan")
    for (std::size_t t = 0; t < mc.size(); ++t)
      if (!std::isfinite(mc[t]) || (t > 0 && !(mc[t] > mc[t - 1]))) {
        malformed = "/observables/modes/cpp/value must be finite and increasing (record " + std::to_string(t) +
                    " holds " + val(mc[t]) + ")";
        throw InputError(malformed);
      }
    for (const auto* arr : {&E, &Ep, &Ed})
      for (std::size_t q = 0; q < arr->size(); ++q)
        if (!((*arr)[q] >= 0.0) || !std::isfinite((*arr)[q])) {
          const char* name = arr == &E ? "E_perp" : (arr == &Ep ? "E_par" : "E_density");
          malformed = std::string("/observables/modes/") + name + "/value[" + std::to_string(q / sh) + "][" +
                      std::to_string(q % sh) + "] = " + val((*arr)[q]) + ": a spectrum must be finite and >= 0";
          throw InputError(malformed);
        }
    for (std::size_t t = 0; t < mc.size(); ++t) {
      analysis::ModeRecord rec;
      rec.cpp = mc[t];
      rec.E_perp.assign(E.begin() + t * sh, E.begin() + (t + 1) * sh);
      rec.E_par.assign(Ep.begin() + t * sh, Ep.begin() + (t + 1) * sh);
      rec.E_density.assign(Ed.begin() + t * sh, Ed.begin() + (t + 1) * sh);
      series.records.push_back(rec);
    }
    try {
      verdict = analysis::detect_vortex(series, analysis::DetectorSettings::from_scene(sc));
    } catch (const InputError& e) {  // the file has modes the detector cannot judge: its error
      malformed = std::string("/observables/modes: ") + e.what();
      throw;
    }
  } catch (const InputError&) {
    // no recorded modes (analysis.vortex = false): spectra only; but recorded modes that do not
    // fit together are an error of the file, not an absence
    if (!malformed.empty()) throw bad(malformed);
  }

  if (json) {
    io::JsonObject j;
    j.str("file", file);
    j.num("cpp", snap.cpp);
    j.integer("N", static_cast<std::int64_t>(N));
    std::vector<double> n2(ex.n2.begin(), ex.n2.end());
    j.array("shell_n2", n2);
    j.array("k", ex.k);
    j.array("E_perp", ex.E_perp);
    j.array("E_par", ex.E_par);
    j.array("E_density", ex.E_density);
    if (gs) {
      std::vector<double> g2(gs->n2.begin(), gs->n2.end());
      j.integer("grid", grid);
      j.array("grid_shell_n2", g2);
      j.array("grid_k", gs->k);
      j.array("grid_E_perp", gs->E_perp);
      j.array("grid_E_par", gs->E_par);
      j.array("grid_E_density", gs->E_density);
    }
    if (verdict) {
      if (verdict->verdict == analysis::Verdict::undetermined)
        j.null("vortex_unstable");
      else
        j.boolean("vortex_unstable", verdict->verdict == analysis::Verdict::unstable);
      if (verdict->vortex_onset_cpp)
        j.num("vortex_onset_cpp", *verdict->vortex_onset_cpp);
      else
        j.null("vortex_onset_cpp");
      j.str("vortex_reason", verdict->reason);
    }
    std::cout << j.str() << "\n";
    return 0;
  }
  std::cout << "granmix spectrum: " << file << ", N = " << N << ", last snapshot at " << fmt(snap.cpp) << " cpp\n";
  std::cout << "shell spectra (exact sums; an uncorrelated gas gives 1; k = 2 pi |n| / L in 1 / the scene's length unit):\n";
  std::cout << "  " << std::left << std::setw(8) << "|n|^2" << std::setw(14) << "k" << std::setw(14) << "E_perp"
            << std::setw(14) << "E_par" << "E_density\n";
  for (std::size_t k = 0; k < ex.n2.size(); ++k)
    std::cout << "  " << std::left << std::setw(8) << ex.n2[k] << std::setw(14) << fmt(ex.k[k]) << std::setw(14)
              << fmt(ex.E_perp[k]) << std::setw(14) << fmt(ex.E_par[k]) << fmt(ex.E_density[k]) << "\n";
  if (gs) {
    std::cout << "whole spectrum (CIC " << grid << "^3, FFTW, window deconvolved):\n";
    for (std::size_t k = 0; k < gs->n2.size(); ++k)
      std::cout << "  " << std::left << std::setw(8) << gs->n2[k] << std::setw(14) << fmt(gs->k[k]) << std::setw(14)
                << fmt(gs->E_perp[k]) << std::setw(14) << fmt(gs->E_par[k]) << fmt(gs->E_density[k]) << "\n";
  }
  if (verdict) std::cout << "vortex detector: " << verdict->reason << "\n";
  return 0;
}

/// After the output of `granmix modes`: 0, or for a run a signal stopped, the message on stderr
/// and 128 + the signal.
int interrupted_exit(const std::string& stop, int fitted) {
  if (stop.empty()) return 0;
  std::cerr << "granmix: run stopped: " << stop << " (fitted the " << fitted << " replicate(s) that had finished)\n";
  return core::stopped_exit_status();
}

int modes_cmd(const RunArgs& a, std::vector<std::string> kokkos_args) {
  // Ctrl-C / SIGTERM: the replicates that finished are fitted and printed, then exit 128 + signal
  core::catch_interrupts();
  core::Scene sc = load(a);
  const core::BoxCount box = resolve_box(sc);
  const theory::Prediction th = predict(sc.mixture);
  if (th.elastic) throw InputError("granmix modes needs a cooling mixture (some alpha < 1)");
  if (box.L_over_sigma_ref >= th.L_vortex_over_sigma12)
    throw InputError("granmix modes needs a stable box: L/sigma12 = " + fmt(box.L_over_sigma_ref) +
                     " is at or above the theory's L_vortex/sigma12 = " + fmt(th.L_vortex_over_sigma12) +
                     " (set box.L_over_L_vortex to 0.5-0.8)");
  const MaybeKokkos kokkos(sc.engine.kind == "soft", std::move(kokkos_args));
  Progress progress(sc.run.replicates, sc.run.cpp, a.quiet || a.json);
  engine::RunOptions opt;
  opt.progress = [&progress](int r, double c, double t) { progress(r, c, t); };
  opt.rethrow = false;
  opt.keep_snapshots = !sc.output.file.empty();
  // the mode records are what this command fits, whether or not the scene runs the detector (it
  // set analysis.vortex = true before 2026-12-22, so its file's scene said what was not asked)
  opt.record_modes = true;
  std::unique_ptr<io::H5Writer> h5;
  if (!sc.output.file.empty()) h5 = std::make_unique<io::H5Writer>(sc.output.file);  // fail before running
  engine::ReplicateResult res = engine::run_replicates(sc, box, opt);
  const std::string stop = first_stop(res);
  if (!stop.empty()) {
    if (!core::interrupted()) throw core::RunError(stop);  // a physical or numerical stop: no fit
    std::vector<engine::RunResult> done;
    for (auto& r : res.runs)
      if (r.error.empty()) done.push_back(std::move(r));
    if (done.empty()) return stopped_with_nothing(a, sc, box, th, h5.get(), stop + " (no replicate had finished)");
    res.runs = std::move(done);
    res.summary = engine::summarise_replicates(res.runs);
  }
  const int R = static_cast<int>(res.runs.size());  // the replicates fitted
  std::vector<analysis::ModeSeries> runs;
  for (const auto& r : res.runs) runs.push_back(r.modes);
  analysis::RelaxationSettings rs;
  rs.skip_cpp = sc.run.skip_cpp;
  const auto units = analysis::ReducedUnits::from_theory(to_theory(sc.mixture), th);
  const analysis::RelaxationFit fit = analysis::fit_relaxation(runs, units, rs);
  // The fit with the intercept fixed to the direct cooling rate in the fit's units (Summary::zeta0_star, mean and
  // standard error over the runs): the free intercept extrapolates from the lowest shell, whose decay in a box
  // below L_vortex carries a nonlinear mode-coupling part (docs/status-log.md, the relaxation fit), while the slope eta* does not.
  const auto& S = res.summary;
  const double zeta_direct = S.zeta0_star.mean, zeta_direct_err = S.zeta0_star.stderr_;
  analysis::RelaxationFit fixed;
  fixed.note = "no direct cooling rate";
  if (zeta_direct > 0) {
    analysis::RelaxationSettings rf = rs;
    rf.zeta0_fixed = zeta_direct;
    fixed = analysis::fit_relaxation(runs, units, rf);
  }
  // figures a fit did not give are NaN (JSON null, "n/a" in the table), never its zeros
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto free_fit = [&](double v) { return fit.valid ? v : nan; };
  auto fixed_fit = [&](double v) { return fixed.valid ? v : nan; };
  // a shell's rate is measured when enough lags stay above the noise (else fit_relaxation notes why)
  auto measured = [&](const analysis::ShellRate& sr) { return sr.fit_lags >= rs.min_fit_lags; };
  auto shell_rate = [&](const analysis::ShellRate& sr, double v) { return measured(sr) ? v : nan; };
  Figures fig;
  fig.text("engine", sc.engine.kind);
  fig.integer("N", static_cast<double>(box.N));
  fig.number("L_over_sigma12", box.L_over_sigma_ref);
  fig.integer("replicates", R);
  if (!stop.empty()) fig.text("error", stop);
  fig.boolean("valid", fit.valid ? 1.0 : 0.0);
  fig.text("note", fit.note);
  fig.number("zeta0_star", free_fit(fit.zeta0_star));
  fig.number("zeta0_star_err", free_fit(fit.zeta0_error));
  fig.number("eta_star", free_fit(fit.eta_star));
  fig.number("eta_star_err", free_fit(fit.eta_error));
  fig.number("kc_perp", free_fit(fit.kc));
  fig.number("kc_perp_err", free_fit(fit.kc_error));
  fig.number("L_vortex_over_sigma12", free_fit(fit.L_vortex_over_sigma12));
  fig.number("L_vortex_over_sigma12_err", free_fit(fit.L_vortex_error));
  fig.number("zeta0_star_direct", zeta_direct);
  fig.number("zeta0_star_direct_err", zeta_direct_err);
  fig.boolean("fixed_zeta0_valid", fixed.valid ? 1.0 : 0.0);
  fig.number("eta_star_fixed_zeta0", fixed_fit(fixed.eta_star));
  fig.number("eta_star_fixed_zeta0_err", fixed_fit(fixed.eta_error));
  fig.number("L_vortex_over_sigma12_fixed_zeta0", fixed_fit(fixed.L_vortex_over_sigma12));
  fig.number("L_vortex_over_sigma12_fixed_zeta0_err", fixed_fit(fixed.L_vortex_error));
  fig.number("theory_zeta0_star", th.zeta0_star);
  fig.number("theory_eta_star", th.eta_star);
  fig.number("theory_kc_perp", th.kc_perp);
  fig.number("theory_L_vortex_over_sigma12", th.L_vortex_over_sigma12);
  fig.number("cooling_rate_per_cpp", S.cooling_rate_per_cpp.mean);
  fig.number("theory_cooling_rate_per_cpp", th.cooling_rate_per_cpp);
  std::vector<double> n2, rate, err;
  for (const auto& sr : fit.shells) {
    n2.push_back(sr.n2);
    rate.push_back(shell_rate(sr, sr.rate));
    err.push_back(shell_rate(sr, sr.rate_error));
  }
  if (h5) {
    // the layout of `granmix run` (the replicates fitted: those that finished), the fit's figures
    // in granmix/summary, and granmix/relaxation: one row per shell, and each shell's normalised
    // transverse autocorrelation against the lag (the curve its rate was fitted to)
    write_run_file(*h5, sc, th, fig, stop, &res, static_cast<long long>(box.N));
    std::vector<double> kr, kl, used, lags, first, last, theory_rate;
    for (const auto& sr : fit.shells) {
      kr.push_back(sr.k_reduced);
      kl.push_back(sr.k_mfp);
      used.push_back(sr.used ? 1.0 : 0.0);
      lags.push_back(sr.fit_lags);
      first.push_back(shell_rate(sr, sr.fit_first_lag_tau));
      last.push_back(shell_rate(sr, sr.fit_last_lag_tau));
      theory_rate.push_back(th.s_perp(sr.k_reduced));
    }
    h5->columns("granmix/relaxation", {{"shell_n2", n2},
                                       {"k_reduced", kr},
                                       {"k_mfp", kl},
                                       {"s_perp", rate},
                                       {"s_perp_err", err},
                                       {"theory_s_perp", theory_rate},
                                       {"used", used},
                                       {"fit_lags", lags},
                                       {"fit_first_lag_tau", first},
                                       {"fit_last_lag_tau", last}});
    for (const auto& sr : fit.shells)
      if (!sr.lag_tau.empty())
        h5->columns("granmix/relaxation/shell_" + std::to_string(sr.n2),
                    {{"lag_tau", sr.lag_tau}, {"c", sr.c}, {"c_error", sr.c_error}});
    h5->commit();
  }
  if (a.json) {
    io::JsonObject j;
    fig.to_json(j);
    j.array("shell_n2", n2);
    j.array("s_perp", rate);
    j.array("s_perp_err", err);
    std::cout << j.str() << "\n";
    return interrupted_exit(stop, R);
  }
  std::cout << "granmix modes: transverse-mode relaxation, " << sc.engine.kind << " engine, N = " << box.N
            << ", L/sigma12 = " << fmt(box.L_over_sigma_ref) << ", " << R << " replicate(s) of "
            << fmt(sc.run.cpp) << " cpp\n";
  std::cout << "  " << std::left << std::setw(10) << "|n|^2" << std::setw(12) << "k_reduced" << std::setw(33)
            << "s_perp measured" << "theory zeta0* - eta* k^2/2\n";
  for (const auto& sr : fit.shells) {
    // the widest cell, "-0.9755 +- 0.18 (not fitted)", ran into the theory column at width 24
    const std::string cell = measured(sr) ? fmt(sr.rate, 4) + " +- " + fmt(sr.rate_error, 2) + (sr.used ? "" : " (not fitted)")
                                          : std::string("n/a");
    std::cout << "  " << std::left << std::setw(10) << sr.n2 << std::setw(12) << fmt(sr.k_reduced, 4) << std::setw(32)
              << cell << " " << fmt(th.s_perp(sr.k_reduced), 4) << "\n";
  }
  auto row = [](const std::string& n, double v, double e, double t) {
    std::cout << "  " << std::left << std::setw(22) << n << std::setw(24)
              << (std::isfinite(v) ? fmt(v, 5) + " +- " + fmt(e, 2) : std::string("n/a")) << fmt(t, 5) << "\n";
  };
  std::cout << "\n  " << std::left << std::setw(22) << "quantity" << std::setw(24) << "measured" << "Enskog theory\n";
  row("zeta0*", free_fit(fit.zeta0_star), fit.zeta0_error, th.zeta0_star);
  row("eta*", free_fit(fit.eta_star), fit.eta_error, th.eta_star);
  row("k_perp^c", free_fit(fit.kc), fit.kc_error, th.kc_perp);
  row("L_vortex/sigma12", free_fit(fit.L_vortex_over_sigma12), fit.L_vortex_error, th.L_vortex_over_sigma12);
  row("-dlnT/dC (direct)", S.cooling_rate_per_cpp.mean, S.cooling_rate_per_cpp.stderr_, th.cooling_rate_per_cpp);
  if (!fit.valid) std::cout << "  fit not valid: " << fit.note << "\n";
  std::cout << "\n  with zeta0* fixed to the direct cooling rate:\n";
  row("zeta0* (direct)", zeta_direct, zeta_direct_err, th.zeta0_star);
  if (fixed.valid) {
    row("eta*", fixed.eta_star, fixed.eta_error, th.eta_star);
    row("L_vortex/sigma12", fixed.L_vortex_over_sigma12, fixed.L_vortex_error, th.L_vortex_over_sigma12);
  } else {
    std::cout << "  fit not valid: " << fixed.note << "\n";
  }
  if (h5) std::cout << "\n  output: " << sc.output.file << "\n";
  return interrupted_exit(stop, R);
}

}  // namespace granmix::cli
