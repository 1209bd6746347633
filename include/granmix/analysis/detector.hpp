#pragma once
/// \file detector.hpp
/// The operational vortex detector (shared/reference/methods.md §3): judges a run from its time series of
/// lowest-shell spectra (ModeRecords), never from particles.
///
/// Criterion. Let E_low(t) = max over the shells with n2 <= low_n2 of E_perp(n2, t), E_high(t) = max over
/// the recorded shells with n2 > low_n2. Over the final window [t_end - window_cpp, t_end] (records with
/// cpp >= skip_cpp only):
///  * dominance: mean_window E_low >= F x max over higher shells of mean_window E_perp(n2)  (F = dominance);
///  * growth: the least-squares slope of ln E_low against cpp over the window is positive by more than
///    growth_sigma standard errors; the standard error is inflated by sqrt((1 + rho)/(1 - rho)), rho the lag-1
///    autocorrelation of the residuals, because successive records are correlated.
/// Unstable when both hold and the lowest shell has also grown beyond its own history: its final-window
/// mean is at least F x its mean over the run from skip_cpp to the window (which needs min_records
/// records there). Also unstable ("saturated vortex") when dominance and that growth hold, the slope is not
/// significant, but the lowest shell has grown by at least F between the first window after skip_cpp and the
/// final window. The growth beyond the history is there because near L_vortex a stable plateau dominates
/// shell 2 and drifts slower than the window (the relaxation time of shell 1 grows as 1/(1 - x^2),
/// x = L/L_vortex), so a 50-cpp slope passes 3 standard errors by chance: a helper's probe, 2026-12-22,
/// found 2-4 of 24 replicates judged unstable at 0.9 L_vortex (phi = 0.1, alpha = 0.9, 400 and 2000 cpp;
/// x1 = 0.5, m1/m2 = 2, sigma1/sigma2 = 3, 400 cpp), dominance 3.03-5.4, onsets in the last 75 cpp of the
/// run. With the history test the same runs give 0 of 24 at 0.9 L_vortex in all three, and 24 of 24 at
/// 1.1 L_vortex in both mixtures (README, "Vortex detector"). A vortex that grows early in the run lifts
/// its own history mean, so this route judges a vortex whose growth comes late; the level below judges
/// the others (in the README's runs it decided every unstable verdict).
/// Also unstable ("vortex above the level") when the mean of E_low over the final window reaches `level`
/// (default 20, in units of an uncorrelated gas), whatever the higher shells do: above sqrt(2) L_vortex
/// the shell n2 = 2 is itself unstable and grows beside shell 1, so dominance by F over it stops telling
/// a vortex from noise (a helper's probe, 2026-12-22: at 2 and 3 L_vortex replicates whose shell 1 held
/// 190-1100 times the uncorrelated level were judged stable, dominance 1.2-2.8). A stable box holds the
/// lowest shell at a plateau that rises with L: measured (README "Vortex detector", both engines)
/// means of ~2.5 at 0.8 L_vortex, ~3.6 at 0.9 and ~5.8 at 1.0 (the linear-theory form 1/(1 - x^2) gives
/// 2.8, 5.3 and a divergence), and no window mean above 7.2 at 0.8-0.9 L_vortex or 12.8 at 1.0, so the
/// level sits 1.6 x above the largest window mean seen at L_vortex. It is tested on the final window
/// only, as dominance is: a window anywhere in the run made the verdict of a steady plateau depend on
/// the run's length (the default scene at 1.1 L_vortex holds a steady ~12: 2 of 24 replicates reached
/// the level in some window in 400 cpp, 17 of 24 in 3000). The level is calibrated for window_cpp = 50
/// and low_n2 = 1: a shorter window or more lowest shells raise the window mean's spread.
/// Stable otherwise; undetermined when the run is shorter than skip_cpp + window_cpp or the window holds
/// fewer than min_records records.
/// vortex_onset_cpp, reported whenever the verdict is unstable: the first record of the final window
/// where E_low(t) >= F E_high(t) or E_low(t) >= level holds (the window's first record when none does: its
/// mean, not each record, judged the run), taken back over every earlier record where it holds without a
/// break. An onset at the first record judged (the first at or after skip_cpp) means the criterion held
/// from there on. The dominance test
/// with growth (growing or saturated, without the history test and the level, which are calibrated on
/// the transverse spectra only) on E_density reports density growth (clusters) and cluster_onset_cpp.
///
/// Defaults (Scene: analysis.dominance = 3, window_cpp = 50, low_n2 = 1, growth_sigma = 3, level = 20;
/// run.skip_cpp = 20).
/// Reasoning on the monodisperse cases: shell 1 averages 3 vectors x 2 polarisations, so a single record of a
/// stable gas fluctuates like a Gamma(6) variable (relative rms 0.41) and a stable HCS shows an enhanced but
/// steady plateau; far from threshold mean-over-window dominance by 3 is therefore not reached by noise
/// (near it, it is: see the history test above), and the growth tests reject an enhanced but steady
/// plateau. Near threshold the amplitude grows by
/// (1 - alpha^2)/6 (1 - (k/k_c)^2) per cpp (methods.md §2), i.e. ln E by twice that: at alpha = 0.8,
/// L = 1.25 L_c, about 0.043 per cpp, 2.2 e-folds of E over the 50 cpp window, far above the noise of a
/// slope over ~50 correlated records. Engine-based calibration (a run above L_vortex unstable, one at
/// 0.6 L_vortex stable) belongs to the physics tests.
#include <optional>
#include <string>

#include "granmix/analysis/spectra.hpp"
#include "granmix/core/scene.hpp"

namespace granmix::analysis {

struct DetectorSettings {
  int low_n2 = 1;             ///< shells n2 <= low_n2 are the lowest; >= 1, and a higher shell must be recorded
  double dominance = 3.0;     ///< F > 1
  double window_cpp = 50;     ///< final growth window, cpp > 0
  double skip_cpp = 20;       ///< HCS transient excluded, cpp >= 0
  double growth_sigma = 3.0;  ///< significance of the growth slope, > 0
  double level = 20.0;        ///< window mean of E_low that is unstable whatever the higher shells do, > 1
  int min_records = 5;        ///< records needed inside the window, >= 3

  /// From scene.analysis (low_n2, dominance, window_cpp, growth_sigma, level) and scene.run.skip_cpp.
  static DetectorSettings from_scene(const core::Scene& scene);
  /// Throws core::InputError naming the field, value and allowed range.
  void validate() const;
};

enum class Verdict { stable, unstable, undetermined };
/// "stable", "unstable", "undetermined".
const char* to_string(Verdict v);

/// Growth and dominance of one family of shells (transverse or density) over the final window.
struct ShellTrend {
  double dominance_ratio = 0;   ///< mean_window E_low / max_high mean_window E
  double slope_per_cpp = 0;     ///< d ln E_low / d cpp over the window
  double slope_error = 0;       ///< its standard error (correlation-inflated)
  bool dominates = false;
  bool growing = false;
  /// exp(mean ln E_low over the final window - mean over the first window after skip_cpp); 0 when the
  /// run is too short for two separate windows.
  double growth_since_skip = 0;
  bool saturated = false;           ///< dominates, not growing now, but grew by >= F since the transient
  /// mean E_low over the final window / its mean from skip_cpp to the window (0 when fewer than
  /// min_records records lie there)
  double growth_over_history = 0;
  bool beyond_history = false;      ///< growth_over_history >= F (always true for the density test)
  double window_mean = 0;           ///< mean E_low over the final window
  bool above_level = false;         ///< window_mean >= level (transverse test only)
  std::optional<double> onset_cpp;  ///< first time of persistent dominance or level, when unstable()
  /// the dominance route (dominates, growing or saturated, grown beyond its history) or the level
  bool by_dominance() const { return dominates && (growing || saturated) && beyond_history; }
  bool unstable() const { return by_dominance() || above_level; }
};

struct DetectorResult {
  Verdict verdict = Verdict::undetermined;
  std::string reason;            ///< one line explaining the verdict
  double window_begin_cpp = 0, window_end_cpp = 0;
  int records_in_window = 0;
  ShellTrend transverse;         ///< the vortex test
  ShellTrend density;            ///< the same test on E_density (clusters)
  std::optional<double> vortex_onset_cpp;   ///< = transverse.onset_cpp when unstable
  std::optional<double> cluster_onset_cpp;  ///< = density.onset_cpp when the density modes grow
  bool clusters() const { return density.unstable(); }
};

/// Judge one run. Records must be in increasing cpp and carry one entry per shell of the series.
/// Throws core::InputError for invalid settings, mismatched records, or no shell above low_n2.
DetectorResult detect_vortex(const ModeSeries& series, const DetectorSettings& settings);

}  // namespace granmix::analysis
