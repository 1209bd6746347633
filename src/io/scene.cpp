#include "granmix/io/scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <toml++/toml.h>

#include "granmix/core/error.hpp"
#include "granmix/core/format.hpp"
#include "granmix/io/json.hpp"

namespace granmix::io {

using core::InputError;

namespace {

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(std::numeric_limits<double>::max_digits10) << v;
  std::string out = s.str();
  // TOML floats need a '.', an exponent, inf or nan.
  if (out.find_first_of(".eEn") == std::string::npos) out += ".0";
  return out;
}
std::string short_num(double v) { return core::format_number(v, 10); }

const std::vector<KeyInfo> kKeys = {
    {"mixture", "x1", "float", "binary shorthand: mole fraction of species 1, in (0, 1)"},
    {"mixture", "mass_ratio", "float", "binary shorthand: m1/m2 (m2 = 1), in [1e-100, 1e100]; default 1"},
    {"mixture", "size_ratio", "float", "binary shorthand: sigma1/sigma2 (sigma2 = 1), in [1e-100, 1e100]; default 1"},
    {"mixture", "alpha", "float or matrix",
     "restitution: one common value in (0, 1], or an s x s symmetric matrix (required unless alpha11/22/12 are all given)"},
    {"mixture", "alpha11", "float", "binary shorthand: restitution of 1-1 collisions, (0, 1]; default mixture.alpha"},
    {"mixture", "alpha22", "float", "binary shorthand: restitution of 2-2 collisions, (0, 1]; default mixture.alpha"},
    {"mixture", "alpha12", "float", "binary shorthand: restitution of 1-2 collisions, (0, 1]; default mixture.alpha"},
    {"mixture", "phi", "float", "solid volume fraction, in [1e-100, 0.64); required"},
    {"mixture", "masses", "float array", "general form: species masses, each in [1e-100, 1e100] (instead of the binary shorthand)"},
    {"mixture", "diameters", "float array", "general form: species diameters, each in [1e-100, 1e100]"},
    {"mixture", "fractions", "float array", "general form: mole fractions, each in (0, 1], summing to 1"},
    {"box", "L_over_sigma12", "float", "cube side L/sigma12 (sigma1 for one species), giving N >= 2"},
    {"box", "N", "integer", "or the total particle number, in [2, 2147483647]"},
    {"box", "L_over_L_vortex", "float", "or the side in units of the theory's L_vortex, > 0 (cooling mixtures only)"},
    {"engine", "kind", "string", "\"event\" (exact hard spheres) or \"soft\" (Kokkos spring-dashpot); default \"event\""},
    {"engine", "tc", "float", "event engine: TC model time in Enskog mean free times, [0, 0.1]; 0 turns it off; default 1e-5"},
    {"engine", "reference", "bool", "event engine: slow exact all-pairs reference mode; default false"},
    {"engine", "simd", "string", "event engine: pair-time loop \"auto\" (the widest this CPU runs), \"avx512\" or \"sse2\"; bitwise the same results; default \"auto\""},
    {"engine", "overlap", "float", "soft engine: target overlap delta/sigma12 at sqrt(3T/mu_ij), (0, 0.1], and every pair's delta/sigma_ab at most 0.1 (size ratios); default 0.005"},
    {"engine", "steps_per_contact", "integer", "soft engine: time steps per shortest contact time, [10, 100000]; default 50"},
    {"engine", "skin", "float", "soft engine: Verlet skin in units of sigma12 (the diameter for one species), (0, 2]; default 0.3"},
    {"engine", "overlap_limit", "float", "soft engine: stop when an overlap exceeds this multiple of the target, (1, inf); default 10"},
    {"run", "cpp", "float", "run length in collisions per particle after equilibration, (0, 1e9]; default 100"},
    {"run", "seed", "integer", "RNG seed of the initial state (replicate r uses seed + r), [0, 9223372036854775807] with the last replicate's seed in it too; default 1"},
    {"run", "rescale", "bool", "rescale velocities to constant T (exact time reparametrisation); default true"},
    {"run", "equilibrate_cpp", "float", "elastic equilibration before cooling, [0, 1e9] cpp; default 0"},
    {"run", "sample_every_cpp", "float", "observables interval, (0, 1e9] cpp; default 1"},
    {"run", "skip_cpp", "float", "HCS transient excluded from means and fits, [0, 1e9] cpp; default 20"},
    {"run", "replicates", "integer", "independent seeds, [1, 100000]; default 1"},
    {"run", "threads", "integer", "worker threads for replicates, [0, 4096] (0: all); default 0"},
    {"analysis", "vortex", "bool", "run the vortex detector (and record lowest-shell modes); default true"},
    {"analysis", "modes_every_cpp", "float", "interval of the lowest-shell Fourier modes, (0, 1e9] cpp; default 1"},
    {"analysis", "shells", "integer", "lowest |n|^2 shells recorded, [1, 16]; default 4"},
    {"analysis", "dominance", "float", "detector: factor by which the lowest shell dominates, > 1; default 3"},
    {"analysis", "window_cpp", "float", "detector: growth window at the end of the run, (0, 1e9] cpp; default 50"},
    {"analysis", "low_n2", "integer", "detector: shells with |n|^2 <= low_n2 are the lowest (1: 2pi/L; 4: also 4pi/L), [1, 15]; default 1"},
    {"analysis", "growth_sigma", "float", "detector: standard errors by which the growth slope must exceed 0, > 0; default 3"},
    {"analysis", "level", "float", "detector: mean E of the lowest shells over the final window (uncorrelated gas: 1) that is unstable whatever the higher shells do, > 1; default 20"},
    {"output", "file", "string", "HDF5 output file (\"\" for none); default \"\""},
    {"output", "snapshots_every_cpp", "float", "particle snapshot interval, [0, 1e9] cpp (0: first and last only); default 0"},
};

const std::vector<std::string> kSections = {"mixture", "box", "engine", "run", "analysis", "output"};

const KeyInfo* find_key(const std::string& section, const std::string& key) {
  for (const auto& k : kKeys)
    if (k.section == section && k.key == key) return &k;
  return nullptr;
}

std::string suggest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const auto& c : candidates) {
    std::string a = word, b = c;
    std::transform(a.begin(), a.end(), a.begin(), ::tolower);
    std::transform(b.begin(), b.end(), b.begin(), ::tolower);
    const std::size_t d = edit_distance(a, b);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  if (best_d <= std::max<std::size_t>(2, word.size() / 3)) return best;
  return {};
}

std::string where(const toml::node& n, const std::string& source) {
  const auto& src = n.source();
  if (src.begin.line == 0 || (src.path && *src.path == "--set")) return "--set";
  return source + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column);
}

std::string type_name(const toml::node& n) {
  std::ostringstream s;
  s << n.type();
  return s.str();
}

/// Typed access with range checks; every message names section.key.
class Reader {
 public:
  Reader(const toml::table& root, std::string source) : root_(root), source_(std::move(source)) {}

  const toml::node* get(const std::string& section, const std::string& key) const {
    const auto* sec = root_.get_as<toml::table>(section);
    if (!sec) return nullptr;
    return sec->get(key);
  }
  bool has(const std::string& section, const std::string& key) const { return get(section, key) != nullptr; }

  [[noreturn]] void bad_type(const std::string& section, const std::string& key, const toml::node& n,
                             const std::string& expected) const {
    throw InputError(where(n, source_) + ": " + section + "." + key + " must be " + expected + ", got " +
                     type_name(n));
  }
  [[noreturn]] void bad_range(const std::string& section, const std::string& key, const std::string& value,
                              const std::string& range) const {
    throw InputError(section + "." + key + " = " + value + " is outside the allowed range " + range);
  }

  double number(const std::string& section, const std::string& key, double def, double lo, double hi,
                bool lo_open, bool hi_open, const std::string& range) const {
    const toml::node* n = get(section, key);
    if (!n) return def;
    double v;
    if (n->is_floating_point())
      v = n->as_floating_point()->get();
    else if (n->is_integer())
      v = static_cast<double>(n->as_integer()->get());
    else
      bad_type(section, key, *n, "a number");
    const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    if (!ok) bad_range(section, key, short_num(v), range);
    return v;
  }
  double required_number(const std::string& section, const std::string& key, double lo, double hi, bool lo_open,
                         bool hi_open, const std::string& range) const {
    if (!has(section, key))
      throw InputError(section + "." + key + " is required (allowed range " + range + ")");
    return number(section, key, 0, lo, hi, lo_open, hi_open, range);
  }
  std::int64_t integer(const std::string& section, const std::string& key, std::int64_t def, std::int64_t lo,
                       std::int64_t hi) const {
    const toml::node* n = get(section, key);
    if (!n) return def;
    if (!n->is_integer()) {
      if (n->is_floating_point()) {
        const double d = n->as_floating_point()->get();
        if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9e15)
          bad_type(section, key, *n, "an integer (write " + std::to_string(static_cast<std::int64_t>(d)) + ")");
      }
      bad_type(section, key, *n, "an integer");
    }
    const std::int64_t v = n->as_integer()->get();
    if (v < lo || v > hi)
      bad_range(section, key, std::to_string(v), "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }
  bool boolean(const std::string& section, const std::string& key, bool def) const {
    const toml::node* n = get(section, key);
    if (!n) return def;
    if (!n->is_boolean()) bad_type(section, key, *n, "true or false");
    return n->as_boolean()->get();
  }
  std::string string(const std::string& section, const std::string& key, const std::string& def) const {
    const toml::node* n = get(section, key);
    if (!n) return def;
    if (!n->is_string()) bad_type(section, key, *n, "a string");
    return n->as_string()->get();
  }
  std::vector<double> array(const std::string& section, const std::string& key) const {
    const toml::node* n = get(section, key);
    std::vector<double> out;
    if (!n) return out;
    const auto* arr = n->as_array();
    if (!arr) bad_type(section, key, *n, "an array of numbers");
    for (const auto& e : *arr) {
      if (e.is_floating_point())
        out.push_back(e.as_floating_point()->get());
      else if (e.is_integer())
        out.push_back(static_cast<double>(e.as_integer()->get()));
      else
        bad_type(section, key, e, "an array of numbers");
    }
    return out;
  }
  const std::string& source() const { return source_; }

 private:
  const toml::table& root_;
  std::string source_;
};

void check_unknown(const toml::table& root, const std::string& source) {
  for (auto&& [k, v] : root) {
    const std::string sec(k.str());
    if (std::find(kSections.begin(), kSections.end(), sec) == kSections.end()) {
      std::string msg = where(v, source) + ": unknown section [" + sec + "]";
      const std::string s = suggest(sec, kSections);
      if (!s.empty()) msg += " (did you mean [" + s + "]?)";
      msg += "; sections are [mixture], [box], [engine], [run], [analysis], [output]";
      throw InputError(msg);
    }
    const auto* tbl = v.as_table();
    if (!tbl) throw InputError(where(v, source) + ": [" + sec + "] must be a table, got " + type_name(v));
    for (auto&& [kk, vv] : *tbl) {
      const std::string key(kk.str());
      if (find_key(sec, key)) continue;
      std::vector<std::string> in_section, everywhere;
      for (const auto& ki : kKeys) {
        if (ki.section == sec) in_section.push_back(ki.key);
        everywhere.push_back(ki.section + "." + ki.key);
      }
      std::string msg = where(vv, source) + ": unknown key " + sec + "." + key;
      std::string s = suggest(key, in_section);
      if (!s.empty()) {
        msg += " (did you mean " + sec + "." + s + "?)";
      } else {
        for (const auto& ki : kKeys)
          if (ki.key == key) {
            s = ki.section + "." + ki.key;
            break;
          }
        if (s.empty()) s = suggest(sec + "." + key, everywhere);
        if (!s.empty()) msg += " (did you mean " + s + "?)";
      }
      throw InputError(msg);
    }
  }
}

void apply_override(toml::table& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  const auto dot = assignment.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq)
    throw InputError("--set " + assignment + ": expected section.key=value (e.g. --set mixture.alpha=0.8)");
  const std::string section = assignment.substr(0, dot);
  const std::string key = assignment.substr(dot + 1, eq - dot - 1);
  const std::string value = assignment.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, std::string_view("--set"));
  } catch (const toml::parse_error& e) {
    // an integer's digits that TOML cannot hold (beyond 64 bits) are a number out of range, not a
    // bare word: taken as a string they were reported as "must be an integer, got string"
    const std::size_t d = !value.empty() && (value[0] == '+' || value[0] == '-') ? 1 : 0;
    if (value.size() > d && value.find_first_not_of("0123456789_", d) == std::string::npos)
      throw InputError("--set " + assignment + ": " + std::string(e.description()));
    parsed = toml::table{};
    parsed.insert("v", value);  // a bare word: take it as a string
  }
  // one value only: `--set $'mixture.alpha=0.7\nrun.cpp=5'` parsed as two keys, applied the first
  // and dropped the second silently
  if (parsed.size() != 1 || !parsed.contains("v"))
    throw InputError("--set " + assignment + ": the value must be one TOML value (it holds a newline and more keys); " +
                     "give each key its own --set");
  if (!root.contains(section)) root.insert(section, toml::table{});
  auto* sec = root.get_as<toml::table>(section);
  if (!sec) throw InputError("--set " + assignment + ": [" + section + "] is not a table");
  // The box has one size: a --set of one of its three keys replaces the one the scene gave
  // (--set box.N=4000 on a scene sized by L_over_L_vortex); in a file two of them stay an error.
  static const char* const kBoxSizes[] = {"L_over_sigma12", "N", "L_over_L_vortex"};
  if (section == "box" && std::find(std::begin(kBoxSizes), std::end(kBoxSizes), key) != std::end(kBoxSizes))
    for (const char* other : kBoxSizes)
      if (key != other) sec->erase(other);
  // The parsed node carries the source path "--set", so messages point at the override.
  parsed.get("v")->visit([&](auto&& val) {
    using T = std::remove_cv_t<std::remove_reference_t<decltype(val)>>;
    sec->insert_or_assign(key, T(val));
  });
}

/// The s x s restitution matrix (row-major) from mixture.alpha (one common value in (0, 1], or an
/// s x s matrix) and, for two species, mixture.alpha11 / alpha22 / alpha12 (each overrides its
/// entry; all three are required without mixture.alpha). Symmetry and ranges of a matrix are
/// checked by Mixture::validate().
std::vector<double> restitution(const Reader& r, std::size_t s) {
  for (const char* key : {"alpha11", "alpha22", "alpha12"})
    if (r.has("mixture", key) && s != 2)
      throw InputError(std::string("mixture.") + key + " is for two species; give mixture.alpha as " +
                       (s == 1 ? std::string("one number") :
                                 "a " + std::to_string(s) + "x" + std::to_string(s) + " matrix"));
  std::vector<double> alpha(s * s, 0.0);
  const std::string shape = std::to_string(s) + "x" + std::to_string(s);
  const toml::node* a = r.get("mixture", "alpha");
  bool have_alpha = false;
  if (a && a->is_array()) {
    const auto* rows = a->as_array();
    if (rows->size() != s) throw InputError("mixture.alpha must be a number or a " + shape + " matrix (one row per species)");
    for (std::size_t i = 0; i < s; ++i) {
      const auto* row = rows->get_as<toml::array>(i);
      if (!row || row->size() != s)
        throw InputError("mixture.alpha must be a number or a " + shape + " matrix (row " + std::to_string(i + 1) + ")");
      for (std::size_t j = 0; j < s; ++j) {
        const toml::node* e = row->get(j);
        if (!e->is_number()) throw InputError("mixture.alpha: matrix entries must be numbers");
        alpha[i * s + j] = e->value<double>().value();
      }
    }
    have_alpha = true;
  } else if (a) {
    const double v = r.number("mixture", "alpha", 1.0, 0.0, 1.0, true, false, "(0, 1]");
    std::fill(alpha.begin(), alpha.end(), v);
    have_alpha = true;
  }
  if (s == 2) {
    const int idx[3][2] = {{0, 0}, {1, 1}, {0, 1}};
    const char* names[3] = {"alpha11", "alpha22", "alpha12"};
    // a matrix gives every entry: an alpha_ij beside it would silently replace one of them
    if (a && a->is_array())
      for (const char* key : names)
        if (r.has("mixture", key))
          throw InputError(std::string("mixture.") + key + " and the matrix mixture.alpha both give that entry: " +
                           "give one of them (a common mixture.alpha with per-pair alpha11/alpha22/alpha12, or the matrix)");
    for (int k = 0; k < 3; ++k)
      if (r.has("mixture", names[k])) {
        const double v = r.number("mixture", names[k], 1.0, 0.0, 1.0, true, false, "(0, 1]");
        alpha[idx[k][0] * 2 + idx[k][1]] = alpha[idx[k][1] * 2 + idx[k][0]] = v;
      } else if (!have_alpha) {
        throw InputError(std::string("mixture.") + names[k] +
                         " is required when mixture.alpha is not given (allowed range (0, 1])");
      }
  } else if (!have_alpha) {
    throw InputError("mixture.alpha is required (a common value in (0, 1], or a matrix)");
  }
  return alpha;
}

core::Mixture read_mixture(const Reader& r) {
  const bool general = r.has("mixture", "masses") || r.has("mixture", "diameters") || r.has("mixture", "fractions");
  const bool shorthand = r.has("mixture", "x1") || r.has("mixture", "mass_ratio") || r.has("mixture", "size_ratio");
  if (general && shorthand)
    throw InputError(
        "mixture: give either the binary shorthand (x1, mass_ratio, size_ratio) or the general form "
        "(masses, diameters, fractions), not both");
  const double phi = r.required_number("mixture", "phi", core::kPhiMin, core::kPhiRandomClosePacking, false, true,
                                       "[1e-100, 0.64) (0.64 is random close packing)");
  core::Mixture m;
  if (general) {
    m.mass = r.array("mixture", "masses");
    m.diameter = r.array("mixture", "diameters");
    m.fraction = r.array("mixture", "fractions");
    const std::size_t s = m.mass.size();
    for (const char* key : {"masses", "diameters", "fractions"})
      if (!r.has("mixture", key))
        throw InputError(std::string("mixture.") + key + " is required with the general form (masses, diameters, fractions)");
    if (s == 0) throw InputError("mixture.masses must list at least one species");
    if (m.diameter.size() != s || m.fraction.size() != s)
      throw InputError("mixture.masses, mixture.diameters and mixture.fractions must have the same length (got " +
                       std::to_string(s) + ", " + std::to_string(m.diameter.size()) + ", " +
                       std::to_string(m.fraction.size()) + ")");
    m.alpha = restitution(r, s);
    m.phi = phi;
    m.validate();
    return m;
  }
  if (!r.has("mixture", "x1"))
    throw InputError(
        "mixture.x1 is required (binary shorthand, in (0, 1)); or give masses, diameters and fractions for the "
        "general form");
  const double x1 = r.number("mixture", "x1", 0.5, 0.0, 1.0, true, true, "(0, 1)");
  const double mr = r.number("mixture", "mass_ratio", 1.0, 1.0 / core::kScaleMax, core::kScaleMax, false, false,
                             "[1e-100, 1e100]");
  const double sr = r.number("mixture", "size_ratio", 1.0, 1.0 / core::kScaleMax, core::kScaleMax, false, false,
                             "[1e-100, 1e100]");
  const std::vector<double> a = restitution(r, 2);
  m = core::Mixture::binary(x1, mr, sr, phi, a[0], a[3], a[1]);
  m.alpha = a;  // as given: validate() names an entry out of range or a matrix that is not symmetric
  m.validate();
  return m;
}

}  // namespace

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0u : 1u)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

const std::vector<KeyInfo>& scene_keys() { return kKeys; }

core::Scene parse_scene(const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw InputError(source + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                     ": malformed TOML: " + std::string(e.description()));
  }
  for (const auto& o : overrides) apply_override(root, o);
  check_unknown(root, source);
  const Reader r(root, source);
  const double inf = std::numeric_limits<double>::infinity();

  core::Scene sc;
  sc.mixture = read_mixture(r);

  const int given = int(r.has("box", "L_over_sigma12")) + int(r.has("box", "N")) + int(r.has("box", "L_over_L_vortex"));
  if (given != 1)
    throw InputError(std::string("box: give exactly one of box.L_over_sigma12, box.N, box.L_over_L_vortex (got ") +
                     std::to_string(given) + ")");
  if (r.has("box", "L_over_sigma12"))
    sc.box.L_over_sigma12 = r.number("box", "L_over_sigma12", 0, 0.0, inf, true, true, "(0, inf)");
  if (r.has("box", "N")) sc.box.N = r.integer("box", "N", 0, 2, core::kMaxParticles);
  if (r.has("box", "L_over_L_vortex"))
    sc.box.L_over_L_vortex = r.number("box", "L_over_L_vortex", 0, 0.0, inf, true, true, "(0, inf)");

  auto& e = sc.engine;
  e.kind = r.string("engine", "kind", e.kind);
  if (e.kind != "event" && e.kind != "soft")
    throw InputError("engine.kind = \"" + e.kind + "\" is not allowed; allowed values: \"event\", \"soft\"");
  e.tc = r.number("engine", "tc", e.tc, 0.0, 0.1, false, false, "[0, 0.1]");
  e.reference = r.boolean("engine", "reference", e.reference);
  e.simd = r.string("engine", "simd", e.simd);
  if (e.simd != "auto" && e.simd != "avx512" && e.simd != "sse2")
    throw InputError("engine.simd = \"" + e.simd + "\" is not allowed; allowed values: \"auto\", \"avx512\", \"sse2\"");
  e.overlap = r.number("engine", "overlap", e.overlap, 0.0, 0.1, true, false, "(0, 0.1]");
  e.steps_per_contact = static_cast<int>(r.integer("engine", "steps_per_contact", e.steps_per_contact, 10, 100000));
  e.skin = r.number("engine", "skin", e.skin, 0.0, 2.0, true, false, "(0, 2]");
  e.overlap_limit = r.number("engine", "overlap_limit", e.overlap_limit, 1.0, inf, true, true, "(1, inf)");

  auto& ru = sc.run;
  ru.cpp = r.number("run", "cpp", ru.cpp, 0.0, 1e9, true, false, "(0, 1e9]");
  ru.seed = static_cast<std::uint64_t>(r.integer("run", "seed", static_cast<std::int64_t>(ru.seed), 0,
                                                 std::numeric_limits<std::int64_t>::max()));
  ru.rescale = r.boolean("run", "rescale", ru.rescale);
  ru.equilibrate_cpp = r.number("run", "equilibrate_cpp", ru.equilibrate_cpp, 0.0, 1e9, false, false, "[0, 1e9]");
  ru.sample_every_cpp = r.number("run", "sample_every_cpp", ru.sample_every_cpp, 0.0, 1e9, true, false, "(0, 1e9]");
  ru.skip_cpp = r.number("run", "skip_cpp", ru.skip_cpp, 0.0, 1e9, false, false, "[0, 1e9]");
  ru.replicates = static_cast<int>(r.integer("run", "replicates", ru.replicates, 1, 100000));
  ru.threads = static_cast<int>(r.integer("run", "threads", ru.threads, 0, 4096));
  // replicate k runs seed + k: the last must be a seed the scene accepts (9223372036854775806 with
  // 3 replicates wrote 2^63 into the replicates table, which --set run.seed then refused)
  constexpr std::uint64_t kSeedMax = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  if (ru.seed > kSeedMax - static_cast<std::uint64_t>(ru.replicates - 1))
    throw InputError("run.seed = " + std::to_string(ru.seed) + " with run.replicates = " + std::to_string(ru.replicates) +
                     ": the last replicate's seed, run.seed + run.replicates - 1, must be at most " +
                     std::to_string(kSeedMax));

  auto& an = sc.analysis;
  an.vortex = r.boolean("analysis", "vortex", an.vortex);
  an.modes_every_cpp = r.number("analysis", "modes_every_cpp", an.modes_every_cpp, 0.0, 1e9, true, false, "(0, 1e9]");
  an.shells = static_cast<int>(r.integer("analysis", "shells", an.shells, 1, 16));
  an.dominance = r.number("analysis", "dominance", an.dominance, 1.0, inf, true, true, "(1, inf)");
  an.window_cpp = r.number("analysis", "window_cpp", an.window_cpp, 0.0, 1e9, true, false, "(0, 1e9]");
  an.low_n2 = static_cast<int>(r.integer("analysis", "low_n2", an.low_n2, 1, 15));
  an.growth_sigma = r.number("analysis", "growth_sigma", an.growth_sigma, 0.0, inf, true, true, "(0, inf)");
  an.level = r.number("analysis", "level", an.level, 1.0, inf, true, true, "(1, inf)");

  auto& out = sc.output;
  out.file = r.string("output", "file", out.file);
  out.snapshots_every_cpp =
      r.number("output", "snapshots_every_cpp", out.snapshots_every_cpp, 0.0, 1e9, false, false, "[0, 1e9]");
  return sc;
}

std::string toml_quote(const std::string& v) {
  // JSON's escapes are TOML's (before, scene_to_toml escaped only '"' and '\\', and the CLI's --out
  // wrapped the name in quotes unescaped: --out 'we"ird.h5' wrote a file named "we"ird.h5" with the
  // quotes, and a newline in a name made the resolved scene stored in the output unreadable TOML)
  return JsonObject::quote(v);
}

core::Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  // a folder opens as an empty stream on Linux: it would read as an empty scene and fail on
  // the first required key instead of saying what is wrong
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError("scene file " + path + " is a folder, not a TOML file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("scene file " + path + " cannot be read (missing or not readable)");
  // read at most 16 MiB (a scene is a few KB): /dev/zero given as the scene was read without
  // end, its memory growing until the process was killed
  constexpr std::size_t kMaxSceneBytes = std::size_t{16} << 20;
  std::string text(kMaxSceneBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw InputError("scene file " + path + " cannot be read (read error)");
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxSceneBytes)
    throw InputError("scene file " + path + " is larger than 16 MiB: not a scene (a scene file is a few KB of TOML)");
  return parse_scene(text, path, overrides);
}

core::Scene scene_from_overrides(const std::vector<std::string>& overrides) {
  return parse_scene("", "command line", overrides);
}

std::string scene_to_toml(const core::Scene& sc) {
  std::ostringstream o;
  const auto& m = sc.mixture;
  const int s = m.species();
  auto arr = [&](const std::vector<double>& v) {
    std::string t = "[";
    for (std::size_t i = 0; i < v.size(); ++i) t += (i ? ", " : "") + num(v[i]);
    return t + "]";
  };
  o << "# granmix resolved scene (defaults and overrides applied)\n";
  o << "[mixture]\n";
  o << "masses = " << arr(m.mass) << "\n";
  o << "diameters = " << arr(m.diameter) << "\n";
  o << "fractions = " << arr(m.fraction) << "\n";
  o << "alpha = [";
  for (int i = 0; i < s; ++i) {
    std::vector<double> row(m.alpha.begin() + i * s, m.alpha.begin() + (i + 1) * s);
    o << (i ? ", " : "") << arr(row);
  }
  o << "]\n";
  o << "phi = " << num(m.phi) << "\n\n[box]\n";
  if (sc.box.L_over_sigma12) o << "L_over_sigma12 = " << num(*sc.box.L_over_sigma12) << "\n";
  if (sc.box.N) o << "N = " << *sc.box.N << "\n";
  if (sc.box.L_over_L_vortex) o << "L_over_L_vortex = " << num(*sc.box.L_over_L_vortex) << "\n";
  const auto& e = sc.engine;
  o << "\n[engine]\nkind = " << toml_quote(e.kind) << "\ntc = " << num(e.tc) << "\nreference = " << (e.reference ? "true" : "false")
    << "\nsimd = " << toml_quote(e.simd) << "\noverlap = " << num(e.overlap) << "\nsteps_per_contact = " << e.steps_per_contact << "\nskin = " << num(e.skin)
    << "\noverlap_limit = " << num(e.overlap_limit) << "\n";
  const auto& r = sc.run;
  o << "\n[run]\ncpp = " << num(r.cpp) << "\nseed = " << r.seed << "\nrescale = " << (r.rescale ? "true" : "false")
    << "\nequilibrate_cpp = " << num(r.equilibrate_cpp) << "\nsample_every_cpp = " << num(r.sample_every_cpp)
    << "\nskip_cpp = " << num(r.skip_cpp) << "\nreplicates = " << r.replicates << "\nthreads = " << r.threads << "\n";
  const auto& a = sc.analysis;
  o << "\n[analysis]\nvortex = " << (a.vortex ? "true" : "false") << "\nmodes_every_cpp = " << num(a.modes_every_cpp)
    << "\nshells = " << a.shells << "\ndominance = " << num(a.dominance) << "\nwindow_cpp = " << num(a.window_cpp)
    << "\nlow_n2 = " << a.low_n2 << "\ngrowth_sigma = " << num(a.growth_sigma) << "\nlevel = " << num(a.level) << "\n";
  o << "\n[output]\nfile = " << toml_quote(sc.output.file) << "\nsnapshots_every_cpp = " << num(sc.output.snapshots_every_cpp)
    << "\n";
  return o.str();
}

}  // namespace granmix::io
