/// \file detector.cpp
/// The vortex detector on a time series of lowest-shell spectra.
#include "granmix/analysis/detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "granmix/core/error.hpp"

namespace granmix::analysis {

namespace {
using core::InputError;

struct LineFit {
  double slope = 0, error = 0;
};

/// Least-squares slope of y(x) with the standard error inflated for lag-1 correlated residuals.
LineFit fit_slope(const std::vector<double>& x, const std::vector<double>& y) {
  const auto n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  LineFit f;
  if (!(sxx > 0)) return f;
  f.slope = sxy / sxx;
  std::vector<double> r(x.size());
  double rss = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    r[i] = y[i] - my - f.slope * (x[i] - mx);
    rss += r[i] * r[i];
  }
  double c1 = 0;
  for (std::size_t i = 0; i + 1 < r.size(); ++i) c1 += r[i] * r[i + 1];
  const double rho = rss > 0 ? std::clamp(c1 / rss, 0.0, 0.99) : 0.0;
  const double se = std::sqrt(rss / std::max(1.0, n - 2.0) / sxx);
  f.error = se * std::sqrt((1.0 + rho) / (1.0 - rho));
  return f;
}

using Getter = const std::vector<double>& (*)(const ModeRecord&);
const std::vector<double>& get_perp(const ModeRecord& r) { return r.E_perp; }
const std::vector<double>& get_density(const ModeRecord& r) { return r.E_density; }

/// `vortex`: the transverse test, with the level and the growth beyond the history (calibrated on the
/// transverse spectra); the density test (clusters) is dominance with growth alone.
ShellTrend trend(const ModeSeries& s, const DetectorSettings& ds, std::size_t first, std::size_t win_first,
                 Getter get, bool vortex) {
  const std::size_t ns = s.shells.size();
  auto low_of = [&](const std::vector<double>& e) {
    double v = 0;
    for (std::size_t i = 0; i < ns; ++i)
      if (s.shells[i] <= ds.low_n2) v = std::max(v, e[i]);
    return v;
  };
  auto high_of = [&](const std::vector<double>& e) {
    double v = 0;
    for (std::size_t i = 0; i < ns; ++i)
      if (s.shells[i] > ds.low_n2) v = std::max(v, e[i]);
    return v;
  };
  ShellTrend t;
  const std::size_t R = s.records.size();
  std::vector<double> mean(ns, 0.0), x, y;
  for (std::size_t r = win_first; r < R; ++r) {
    const auto& e = get(s.records[r]);
    for (std::size_t i = 0; i < ns; ++i) mean[i] += e[i];
    x.push_back(s.records[r].cpp);
    y.push_back(std::log(std::max(low_of(e), 1e-300)));
  }
  const double mh = high_of(mean);
  t.dominance_ratio = mh > 0 ? low_of(mean) / mh : std::numeric_limits<double>::infinity();
  t.dominates = t.dominance_ratio >= ds.dominance;
  const LineFit f = fit_slope(x, y);
  t.slope_per_cpp = f.slope;
  t.slope_error = f.error;
  t.growing = f.slope > 0 && f.slope > ds.growth_sigma * f.error;
  // Growth since the transient: mean ln E_low over the first window after skip_cpp against the final window
  // (only when the two windows do not overlap).
  if (win_first > first) {
    const double t_early_end = s.records[first].cpp + ds.window_cpp;
    double sum = 0;
    int n = 0;
    for (std::size_t r = first; r < win_first && s.records[r].cpp <= t_early_end; ++r) {
      sum += std::log(std::max(low_of(get(s.records[r])), 1e-300));
      ++n;
    }
    double late = 0;
    for (double v : y) late += v;
    late /= static_cast<double>(y.size());
    if (n >= ds.min_records && s.records[win_first].cpp > t_early_end) {
      t.growth_since_skip = std::exp(late - sum / n);
      t.saturated = t.dominates && !t.growing && t.growth_since_skip >= ds.dominance;
    }
  }
  // The level, on the final window as the dominance (a window anywhere in the run made the verdict
  // of a steady plateau near the level depend on the run's length: the default scene at 1.1 L_vortex,
  // a plateau of ~12, gave 2 of 24 unstable in 400 cpp and 17 of 24 in 3000; the final window 1 and 0).
  t.window_mean = low_of(mean) / static_cast<double>(R - win_first);
  t.above_level = vortex && t.window_mean >= ds.level;
  // growth beyond the run's own history (the vortex test only): the final window's mean against the
  // mean from skip_cpp to it
  if (!vortex) {
    t.beyond_history = true;
  } else if (win_first >= first + static_cast<std::size_t>(ds.min_records)) {
    std::vector<double> hist(ns, 0.0);
    for (std::size_t r = first; r < win_first; ++r) {
      const auto& e = get(s.records[r]);
      for (std::size_t i = 0; i < ns; ++i) hist[i] += e[i];
    }
    const double early = low_of(hist) / static_cast<double>(win_first - first);
    t.growth_over_history = early > 0 ? t.window_mean / early : std::numeric_limits<double>::infinity();
    t.beyond_history = t.growth_over_history >= ds.dominance;
  }
  if (t.unstable()) {
    // The onset: the first record of the final window (which judged the run) where the instantaneous
    // criterion holds (its start when none does: its mean, not each record, judged the run), taken
    // back over every earlier record where the criterion holds without a break.
    auto holds = [&](const std::vector<double>& e) {
      const double lo = low_of(e);
      return lo >= ds.dominance * high_of(e) || (vortex && lo >= ds.level);
    };
    std::size_t r = win_first;
    while (r < R && !holds(get(s.records[r]))) ++r;
    if (r == R) r = win_first;
    while (r > first && holds(get(s.records[r - 1]))) --r;
    t.onset_cpp = s.records[r].cpp;
  }
  return t;
}
}  // namespace

DetectorSettings DetectorSettings::from_scene(const core::Scene& scene) {
  DetectorSettings d;
  d.low_n2 = scene.analysis.low_n2;
  d.dominance = scene.analysis.dominance;
  d.window_cpp = scene.analysis.window_cpp;
  d.growth_sigma = scene.analysis.growth_sigma;
  d.level = scene.analysis.level;
  d.skip_cpp = scene.run.skip_cpp;
  return d;
}

void DetectorSettings::validate() const {
  auto bad = [](const std::string& f, double v, const char* range) {
    std::ostringstream os;
    os << "detector: " << f << " = " << v << ", need " << range;
    throw InputError(os.str());
  };
  if (low_n2 < 1) bad("analysis.low_n2", low_n2, ">= 1");
  if (!(dominance > 1) || !std::isfinite(dominance)) bad("analysis.dominance", dominance, "> 1");
  if (!(window_cpp > 0) || !std::isfinite(window_cpp)) bad("analysis.window_cpp", window_cpp, "> 0");
  if (!(skip_cpp >= 0) || !std::isfinite(skip_cpp)) bad("run.skip_cpp", skip_cpp, ">= 0");
  if (!(growth_sigma > 0) || !std::isfinite(growth_sigma)) bad("analysis.growth_sigma", growth_sigma, "> 0");
  if (!(level > 1) || !std::isfinite(level)) bad("analysis.level", level, "> 1");
  if (min_records < 3) bad("min_records", min_records, ">= 3");
}

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::stable: return "stable";
    case Verdict::unstable: return "unstable";
    default: return "undetermined";
  }
}

DetectorResult detect_vortex(const ModeSeries& s, const DetectorSettings& ds) {
  ds.validate();
  const std::size_t ns = s.shells.size();
  bool has_low = false, has_high = false;
  for (int n2 : s.shells) {
    has_low = has_low || n2 <= ds.low_n2;
    has_high = has_high || n2 > ds.low_n2;
  }
  if (!has_low || !has_high)
    throw InputError("detector: the series needs shells on both sides of low_n2 = " + std::to_string(ds.low_n2) +
                     " (raise analysis.shells)");
  for (std::size_t r = 0; r < s.records.size(); ++r) {
    const auto& rec = s.records[r];
    if (rec.E_perp.size() != ns || rec.E_density.size() != ns)
      throw InputError("detector: record " + std::to_string(r) + " does not have one entry per shell");
    if (r > 0 && !(rec.cpp > s.records[r - 1].cpp))
      throw InputError("detector: records must be in increasing cpp (record " + std::to_string(r) + ")");
  }
  DetectorResult res;
  if (s.records.empty()) {
    res.reason = "no records";
    return res;
  }
  const double end = s.records.back().cpp;
  res.window_end_cpp = end;
  res.window_begin_cpp = std::max(ds.skip_cpp, end - ds.window_cpp);
  std::size_t first = 0;
  while (first < s.records.size() && s.records[first].cpp < ds.skip_cpp) ++first;
  std::size_t win = first;
  while (win < s.records.size() && s.records[win].cpp < res.window_begin_cpp) ++win;
  res.records_in_window = static_cast<int>(s.records.size() - win);
  std::ostringstream why;
  if (end < ds.skip_cpp + ds.window_cpp) {
    why << "run too short: ends at " << end << " cpp, need skip_cpp + window_cpp = " << ds.skip_cpp + ds.window_cpp;
    res.reason = why.str();
    return res;
  }
  if (res.records_in_window < ds.min_records) {
    why << "only " << res.records_in_window << " records in the window, need " << ds.min_records;
    res.reason = why.str();
    return res;
  }
  res.transverse = trend(s, ds, first, win, get_perp, true);
  res.density = trend(s, ds, first, win, get_density, false);
  const auto& t = res.transverse;
  if (t.unstable()) {
    res.verdict = Verdict::unstable;
    res.vortex_onset_cpp = t.onset_cpp;
    if (t.by_dominance()) {
      why << "unstable: lowest shell dominates by " << t.dominance_ratio << " >= " << ds.dominance;
      if (t.growing)
        why << " and grows at " << t.slope_per_cpp << " +- " << t.slope_error << " per cpp";
      else
        why << " and has grown by " << t.growth_since_skip << " since the transient (saturated vortex)";
      why << ", " << t.growth_over_history << " times its mean since skip_cpp";
      if (t.above_level) why << "; its window mean " << t.window_mean << " >= level " << ds.level;
    } else {
      why << "unstable: the lowest shell's window mean " << t.window_mean << " >= level " << ds.level
          << " times an uncorrelated gas (dominance " << t.dominance_ratio << " over the higher shells, which grow too)";
    }
  } else {
    res.verdict = Verdict::stable;
    why << "stable: dominance " << t.dominance_ratio << (t.dominates ? " >= " : " < ") << ds.dominance
        << ", growth " << t.slope_per_cpp << " +- " << t.slope_error << " per cpp"
        << (t.growing ? " (significant)" : " (not significant)");
    if (t.dominates && !(t.growing || t.saturated))
      why << "; dominant but neither growing nor grown since the transient (steady plateau)";
    else if (t.dominates && t.growth_over_history == 0)
      why << "; dominant and " << (t.growing ? "rising" : "risen")
          << ", but too few records before the window for the history test (need " << ds.min_records << ")";
    else if (t.dominates)
      why << "; dominant and " << (t.growing ? "rising" : "risen") << " in the window, but only "
          << t.growth_over_history << " times its mean since skip_cpp (< " << ds.dominance
          << "): a steady plateau, or a vortex that saturated below the level";
    why << "; window mean " << t.window_mean << " < level " << ds.level;
  }
  if (res.clusters()) {
    res.cluster_onset_cpp = res.density.onset_cpp;
    why << "; density modes grow (clusters)";
  }
  res.reason = why.str();
  return res;
}

}  // namespace granmix::analysis
