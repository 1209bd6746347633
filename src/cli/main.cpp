// granmix command-line program: the only place that reads argv.
//   granmix scene check FILE [--set k=v ...]     validate and print the resolved scene
//   granmix scene keys                           list every scene key with its range
//   granmix theory [SCENE] [--x1 ...] [--json] [--sweep KEY=A:B:STEP]
// Exit status: 0 success, 1 internal error, 2 bad input (scene, arguments), 3 a run that stopped.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common.hpp"
#include "run_cmd.hpp"
#include "granmix/analysis/spectra.hpp"
#include "granmix/core/error.hpp"
#include "granmix/core/format.hpp"
#include "granmix/core/interrupt.hpp"
#include "granmix/engine/run.hpp"
#include "granmix/io/json.hpp"
#include "granmix/io/scene.hpp"
#include "granmix/theory/enskog.hpp"
#include "granmix/version.hpp"

namespace {

using granmix::core::InputError;
namespace core = granmix::core;
namespace io = granmix::io;
namespace theory = granmix::theory;
namespace cli = granmix::cli;

std::string fmt(double v, int digits = 8) { return core::format_number(v, digits); }

// ------------------------------------------------------------------------- scene check
int scene_check(const std::string& file, const std::vector<std::string>& sets) {
  core::Scene sc = io::load_scene(file, sets);
  granmix::engine::check_detector(sc);  // what the run refuses before it starts
  const bool by_vortex = sc.box.L_over_L_vortex.has_value();
  const core::BoxCount b = cli::resolve_box(sc);
  std::cout << io::scene_to_toml(sc);
  const auto& m = sc.mixture;
  std::cout << "\n# derived quantities\n";
  std::cout << "# species               " << m.species() << "\n";
  std::cout << "# N                     " << b.N << "\n";
  for (int i = 0; i < m.species(); ++i) std::cout << "# N_" << i + 1 << "                   " << b.N_i[i] << "\n";
  std::cout << "# L                     " << fmt(b.L) << "  (length unit: that of mixture.diameters; sigma2 = 1 in the binary shorthand)\n";
  std::cout << "# L/sigma12             " << fmt(b.L_over_sigma_ref) << (by_vortex ? "  (from box.L_over_L_vortex)" : "")
            << "\n";
  std::cout << "# n sigma12^3           " << fmt(m.n_sigma_ref3()) << "\n";
  std::cout << "# phi (requested)       " << fmt(m.phi) << "\n";
  std::cout << "# phi (realised)        " << fmt(b.phi_realised) << "  (integer particle numbers)\n";
  try {
    const auto p = theory::predict(cli::to_theory(m));
    std::cout << "# L_vortex/sigma12      " << (p.elastic ? std::string("inf (elastic)") : fmt(p.L_vortex_over_sigma12))
              << "  (Enskog theory)\n";
    if (!p.elastic) std::cout << "# L/L_vortex            " << fmt(b.L_over_sigma_ref / p.L_vortex_over_sigma12) << "\n";
  } catch (const std::invalid_argument& e) {
    std::cout << "# L_vortex              unavailable: " << e.what() << "\n";
  }
  return 0;
}

int scene_keys() {
  std::string section;
  for (const auto& k : io::scene_keys()) {
    if (k.section != section) {
      section = k.section;
      std::cout << "[" << section << "]\n";
    }
    std::cout << "  " << std::left << std::setw(20) << k.key << std::setw(17) << k.type << k.meaning << "\n";
  }
  return 0;
}

// ------------------------------------------------------------------------- theory
struct TheoryArgs {
  std::string scene;
  std::vector<std::string> sets;
  std::optional<double> x1, mass_ratio, size_ratio, phi, alpha, alpha11, alpha22, alpha12;
  bool json = false;
  std::string sweep;
};

core::Mixture theory_mixture(const TheoryArgs& a) {
  const bool flags = a.x1 || a.mass_ratio || a.size_ratio || a.phi || a.alpha || a.alpha11 || a.alpha22 || a.alpha12;
  if (!a.scene.empty()) {
    if (flags) throw InputError("theory: give either a scene file or --x1/--mass-ratio/... flags, not both (use --set with a scene)");
    // The scene's box is irrelevant to the theory: give a placeholder so box-less scenes work too.
    std::vector<std::string> sets = a.sets;
    core::Scene sc;
    try {
      sc = io::load_scene(a.scene, sets);
    } catch (const InputError& e) {
      if (std::string(e.what()).find("box: give exactly one") == std::string::npos) throw;
      sets.push_back("box.N=1000");
      sc = io::load_scene(a.scene, sets);
    }
    return sc.mixture;
  }
  std::vector<std::string> sets = a.sets;
  auto put = [&](const char* key, const std::optional<double>& v) {
    if (v) sets.push_back(std::string("mixture.") + key + "=" + fmt(*v, 17));
  };
  if (!a.x1 && !a.mass_ratio && !a.size_ratio) {
    if (!a.phi) throw InputError("theory: give a scene file, or at least --x1, --phi and --alpha (see granmix theory --help)");
  }
  put("x1", a.x1);
  put("mass_ratio", a.mass_ratio);
  put("size_ratio", a.size_ratio);
  put("phi", a.phi);
  put("alpha", a.alpha);
  put("alpha11", a.alpha11);
  put("alpha22", a.alpha22);
  put("alpha12", a.alpha12);
  sets.push_back("box.N=1000");
  return io::scene_from_overrides(sets).mixture;
}

theory::Prediction predict_or_input_error(const core::Mixture& m) {
  try {
    return theory::predict(cli::to_theory(m));
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
}

/// --sweep: the prediction at each point, as CSV (one row per point; the columns of `theory
/// --json`: chi_ab for a <= b, T_a/T per species, then T1/T2 and the transport figures) or, with
/// --json, as a JSON array of `theory --json` objects, each with the swept key first.
int run_sweep(const core::Mixture& base, const std::string& spec, bool json) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos) throw InputError("--sweep " + spec + ": expected KEY=START:STOP:STEP");
  const std::string key = spec.substr(0, eq);
  double v[3];
  {
    std::string rest = spec.substr(eq + 1);
    std::replace(rest.begin(), rest.end(), ':', ' ');
    std::istringstream in(rest);
    if (!(in >> v[0] >> v[1] >> v[2]) || !(in >> std::ws).eof())
      throw InputError("--sweep " + spec + ": expected KEY=START:STOP:STEP with three numbers");
  }
  const double start = v[0], stop = v[1], step = v[2];
  if (!(step > 0) || !(stop >= start))
    throw InputError("--sweep " + spec + ": STEP must be > 0 and STOP >= START");
  const std::vector<std::string> keys = {"x1", "mass-ratio", "size-ratio", "phi", "alpha"};
  if (std::find(keys.begin(), keys.end(), key) == keys.end())
    throw InputError("--sweep key \"" + key + "\" is not allowed; allowed: x1, mass-ratio, size-ratio, phi, alpha");
  if (key != "phi" && key != "alpha" && base.species() != 2)
    throw InputError("--sweep " + key + " needs a binary mixture (the scene has " + std::to_string(base.species()) + " species)");
  // the count in double first: a tiny STEP (1e-300) made the cast to long overflow (undefined;
  // it printed the header and no row, with exit status 0)
  const double count_d = std::floor((stop - start) / step + 1e-9) + 1.0;
  if (!(count_d <= 1e7)) throw InputError("--sweep " + spec + ": more than 1e7 points");
  const long count = static_cast<long>(count_d);
  // The points START + i STEP, the one within 1e-9 STEP of STOP set to STOP exactly (the sum
  // misses it by round-off: alpha = 0.1:1:0.3 ended at 0.9999999999999999, printed as 1 with
  // zeta0* = 1.2e-16 and a finite L_vortex of 8e8 instead of the elastic 0 and infinity).
  auto point = [&](long i) {
    const double x = start + static_cast<double>(i) * step;
    return std::abs(x - stop) <= 1e-9 * step ? stop : x;
  };
  auto mixture_at = [&](double x) {
    core::Mixture m = base;
    if (key == "phi") {
      m.phi = x;
    } else if (key == "alpha") {
      for (auto& a : m.alpha) a = x;
    } else if (key == "x1") {
      m.fraction = {x, 1.0 - x};
    } else if (key == "mass-ratio") {
      m.mass = {x * m.mass[1], m.mass[1]};
    } else if (key == "size-ratio") {
      m.diameter = {x * m.diameter[1], m.diameter[1]};
    }
    m.validate();
    return m;
  };
  // Every allowed range is an interval, so the ends decide: an out-of-range sweep is refused
  // before any output, not after a header and part of the rows.
  for (long i : {0L, count - 1}) {
    try {
      mixture_at(point(i));
    } catch (const InputError& e) {
      throw InputError("--sweep " + spec + ": the point " + key + " = " + fmt(point(i), 12) + " is not allowed: " + e.what());
    }
  }
  const int S = base.species();
  if (json) {
    std::cout << "[";
    for (long i = 0; i < count; ++i) {
      const double x = point(i);
      const auto p = predict_or_input_error(mixture_at(x));
      io::JsonObject j;
      j.num(key, x);
      std::string obj = cli::theory_json(p);  // "{...}": the swept key goes in front
      const std::string head = j.str();
      std::cout << (i ? ",\n " : "") << head.substr(0, head.size() - 1) << ", " << obj.substr(1);
    }
    std::cout << "]\n";
    return 0;
  }
  std::cout << key;
  for (int a = 0; a < S; ++a)
    for (int b = a; b < S; ++b) std::cout << ",chi" << a + 1 << b + 1;
  for (int a = 0; a < S; ++a) std::cout << ",T" << a + 1 << "_over_T";
  std::cout << ",T1_over_T2,zeta0_star,eta_star,eta_kinetic_star,eta_collisional_star,"
               "kappa_star,p_over_nT,kc_perp,L_vortex_over_sigma12,cooling_rate_per_cpp\n";
  std::cout << std::setprecision(12);
  for (long i = 0; i < count; ++i) {
    const double x = point(i);
    const core::Mixture m = mixture_at(x);
    const auto p = predict_or_input_error(m);
    auto f = [](double y) { return std::isfinite(y) ? fmt(y, 12) : std::string("inf"); };
    std::cout << fmt(x, 12);
    for (int a = 0; a < S; ++a)
      for (int b = a; b < S; ++b) std::cout << "," << f(p.chi(a, b));
    for (int a = 0; a < S; ++a) std::cout << "," << f(p.gamma(a));
    std::cout << "," << f(p.T1_over_T2) << "," << f(p.zeta0_star) << "," << f(p.eta_star) << ","
              << f(p.eta_kinetic_star) << "," << f(p.eta_collisional_star) << "," << f(p.kappa_star) << ","
              << f(p.p_over_nT) << "," << f(p.kc_perp) << "," << f(p.L_vortex_over_sigma12) << ","
              << f(p.cooling_rate_per_cpp) << "\n";
  }
  return 0;
}

int theory_cmd(const TheoryArgs& a) {
  const core::Mixture m = theory_mixture(a);
  if (!a.sweep.empty()) return run_sweep(m, a.sweep, a.json);
  const auto p = predict_or_input_error(m);
  if (a.json)
    std::cout << cli::theory_json(p) << "\n";
  else
    std::cout << cli::theory_table(m, p);
  return 0;
}

}  // namespace

/// A --kokkos-* flag is passed to Kokkos only if Kokkos 3.4 or 4.x knows it, with its value after
/// '=': Kokkos ignores flags it does not know, so `--kokkos-thread=1` ran on every thread, and
/// `--kokkos-threads 2` left "2" to the command line ("The following argument was not expected").
void check_kokkos_flag(const std::string& arg) {
  // flags with a value (Kokkos 3.4 and 4.x), and the switches
  static const std::vector<std::string> valued = {"--kokkos-threads",       "--kokkos-num-threads", "--kokkos-numa",
                                                  "--kokkos-device-id",     "--kokkos-num-devices", "--kokkos-ndevices",
                                                  "--kokkos-map-device-id-by", "--kokkos-tools-library",
                                                  "--kokkos-tools-libs",    "--kokkos-tools-args"};
  static const std::vector<std::string> switches = {"--kokkos-help", "--kokkos-disable-warnings",
                                                    "--kokkos-tune-internals", "--kokkos-tools-help",
                                                    "--kokkos-print-configuration"};
  const std::string name = arg.substr(0, arg.find('='));
  const bool has_value = arg.find('=') != std::string::npos;
  if (std::find(valued.begin(), valued.end(), name) != valued.end()) {
    if (!has_value) throw InputError(name + " needs its value after '=' (e.g. " + name + "=2)");
    return;
  }
  if (std::find(switches.begin(), switches.end(), name) != switches.end()) return;
  std::string best;
  std::size_t d = 4;
  for (const auto* list : {&valued, &switches})
    for (const auto& k : *list)
      if (io::edit_distance(name, k) < d) d = io::edit_distance(name, k), best = k;
  throw InputError("unknown Kokkos flag " + arg + (best.empty() ? std::string() : " (did you mean " + best + "?)") +
                   "; Kokkos' flags: --kokkos-threads=N (--kokkos-num-threads=N in Kokkos 4), --kokkos-device-id=K, " +
                   "--kokkos-help, ... (--kokkos-help lists them)");
}

int main(int argc, char** argv) {
  // Kokkos's own flags (--kokkos-threads, --kokkos-num-threads, ...) pass through to Kokkos when
  // the soft engine starts it; CLI11 never sees them.
  std::vector<std::string> kokkos_args;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (i > 0 && std::string(argv[i]).rfind("--kokkos-", 0) == 0) {
      try {
        check_kokkos_flag(argv[i]);
      } catch (const InputError& e) {
        std::cerr << "granmix: error: " << e.what() << "\n";
        return 2;
      }
      kokkos_args.emplace_back(argv[i]);
    } else {
      args.push_back(argv[i]);
    }
  }
  argc = static_cast<int>(args.size());
  argv = args.data();
  CLI::App app{
      "granmix: Enskog theory and simulations of the vortex instability of freely cooling granular mixtures\n"
      "(Mitrano, Garzo & Hrenya, PRE 89, 020201(R) (2014))"};
  app.set_version_flag("--version", std::string("granmix ") + GRANMIX_VERSION);
  app.require_subcommand(1);

  // scene
  auto* scene = app.add_subcommand("scene", "Scene files: validate, list keys");
  scene->require_subcommand(1);
  std::string scene_file;
  std::vector<std::string> sets;
  auto* check = scene->add_subcommand("check", "Validate a scene and print it resolved, with derived quantities");
  check->add_option("FILE", scene_file, "scene file (TOML)")->required();
  check->add_option("--set", sets, "override a key: section.key=value (repeatable)");
  auto* keys = scene->add_subcommand("keys", "List every scene key with its type, default and allowed range");

  // theory
  TheoryArgs ta;
  auto* th = app.add_subcommand("theory", "Enskog prediction: HCS, eta*, zeta0*, k_perp^c, L_vortex (GHD 2007)");
  th->add_option("SCENE", ta.scene, "scene file (its [mixture] is used)");
  th->add_option("--set", ta.sets, "override a scene key: section.key=value (repeatable)");
  auto opt = [&](const char* name, std::optional<double>& target, const char* help) {
    // CLI11 converts an empty value to 0 (--phi '' read as phi = 0): refused as not a number
    th->add_option_function<double>(name, [&target](const double& v) { target = v; }, help)
        ->check(CLI::Validator(
            [](std::string& v) -> std::string { return v.empty() ? std::string("an empty value is not a number") : ""; },
            ""));
  };
  opt("--x1", ta.x1, "mole fraction of species 1, (0, 1)");
  opt("--mass-ratio", ta.mass_ratio, "m1/m2 in [1e-100, 1e100] (default 1)");
  opt("--size-ratio", ta.size_ratio, "sigma1/sigma2 in [1e-100, 1e100] (default 1)");
  opt("--phi", ta.phi, "solid volume fraction, [1e-100, 0.64)");
  opt("--alpha", ta.alpha, "common restitution, (0, 1]");
  opt("--alpha11", ta.alpha11, "restitution 1-1, (0, 1]");
  opt("--alpha22", ta.alpha22, "restitution 2-2, (0, 1]");
  opt("--alpha12", ta.alpha12, "restitution 1-2, (0, 1]");
  th->add_flag("--json", ta.json, "print one JSON object");
  th->add_option("--sweep", ta.sweep, "KEY=START:STOP:STEP, KEY in x1, mass-ratio, size-ratio, phi, alpha: CSV output (with --json a JSON array)");

  // run / modes
  cli::RunArgs ra;
  auto add_run_options = [&ra](CLI::App* c) {
    c->add_option("SCENE", ra.scene, "scene file (TOML)")->required();
    c->add_option("--set", ra.sets, "override a scene key: section.key=value (repeatable)");
    c->add_option_function<std::string>("--engine", [&ra](const std::string& v) { ra.engine = v; },
                                        "event or soft (overrides engine.kind)");
    c->add_option("--out", ra.out, "HDF5 output file (overrides output.file)");
    c->add_option_function<std::string>("--replicates", [&ra](const std::string& v) { ra.replicates = v; },
                                        "independent seeds run.seed, run.seed+1, ... (overrides run.replicates)");
    c->add_option_function<std::string>("--threads", [&ra](const std::string& v) { ra.threads = v; },
                                        "threads for event-engine replicates (overrides run.threads; 0: all)");
    c->add_flag("--json", ra.json, "print one JSON object");
    c->add_flag("--quiet", ra.quiet, "no progress line on stderr");
  };
  auto* run = app.add_subcommand("run", "Simulate a scene (replicates) and compare with the Enskog theory; HDF5 output");
  add_run_options(run);
  auto* modes = app.add_subcommand(
      "modes", "Measure zeta0*, eta*, k_c and L_vortex from transverse-mode relaxation in one stable box");
  add_run_options(modes);
  std::string spec_file;
  bool spec_json = false;
  int spec_grid = 0;
  auto* spectrum = app.add_subcommand("spectrum", "Shell spectra of a run's last snapshot and the vortex verdict");
  spectrum->add_option("FILE", spec_file, "HDF5 file written by granmix run")->required();
  spectrum->add_flag("--json", spec_json, "print one JSON object");
  spectrum
      ->add_option("--grid", spec_grid, "also the whole spectrum on an M^3 CIC grid (FFTW), M even in [4, 1024], e.g. 64")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            char* end = nullptr;
            const long M = std::strtol(v.c_str(), &end, 10);
            using granmix::analysis::GridSpectrum;
            if (end == v.c_str() || *end != '\0' || !GridSpectrum::valid_grid(M))
              return v + " is outside the allowed range: an even M in [" + std::to_string(GridSpectrum::kMinGrid) +
                     ", " + std::to_string(GridSpectrum::kMaxGrid) + "]";
            return {};
          },
          "M"));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }

  try {
    if (check->parsed()) return scene_check(scene_file, sets);
    if (keys->parsed()) return scene_keys();
    if (th->parsed()) return theory_cmd(ta);
    if (run->parsed()) return cli::run_cmd(ra, kokkos_args);
    if (modes->parsed()) return cli::modes_cmd(ra, kokkos_args);
    if (spectrum->parsed()) return cli::spectrum_cmd(spec_file, spec_json, spec_grid);
  } catch (const InputError& e) {
    std::cerr << "granmix: error: " << e.what() << "\n";
    return 2;
  } catch (const granmix::core::RunError& e) {
    std::cerr << "granmix: run stopped: " << e.what() << "\n";
    return granmix::core::stopped_exit_status();
  } catch (const std::domain_error& e) {
    // the theory module's numerical failures (e.g. a singular transport system): not bad input, not a bug
    std::cerr << "granmix: theory unavailable: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "granmix: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
