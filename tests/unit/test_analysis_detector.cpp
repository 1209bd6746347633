// The vortex detector on synthetic time series of shell spectra.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "granmix/analysis/detector.hpp"
#include "granmix/core/error.hpp"
#include "granmix/core/rng.hpp"

namespace ga = granmix::analysis;
using granmix::core::Rng;

namespace {
/// Shells 1..4 recorded every 1 cpp from 0 to `end`; E = mean(t) x (1 + rel_noise x normal), clipped > 0.
ga::ModeSeries series(double end, const std::function<double(int shell, double cpp)>& perp,
                      const std::function<double(int shell, double cpp)>& density, double rel_noise,
                      std::uint64_t seed) {
  Rng rng(seed);
  ga::ModeRecorder rec(4, 10.0, 1000);
  ga::ModeSeries s = rec.make_series();
  for (double c = 0; c <= end + 1e-9; c += 1.0) {
    ga::ModeRecord r;
    r.cpp = c;
    r.tau = 0.25 * c;
    for (int i = 0; i < 4; ++i) {
      r.E_perp.push_back(std::max(1e-3, perp(i, c) * (1 + rel_noise * rng.normal())));
      r.E_par.push_back(1.0);
      r.E_density.push_back(std::max(1e-3, density(i, c) * (1 + rel_noise * rng.normal())));
    }
    s.records.push_back(r);
  }
  return s;
}
double flat(int, double) { return 1.0; }
}  // namespace

TEST(AnalysisDetector, FlatSpectrumIsStable) {
  // Relative noise 0.41: one record of shell 1 of a stable gas (mean of 6 unit exponentials).
  const auto s = series(300, flat, flat, 0.41, 1);
  const auto r = ga::detect_vortex(s, ga::DetectorSettings{});
  EXPECT_EQ(r.verdict, ga::Verdict::stable) << r.reason;
  EXPECT_FALSE(r.vortex_onset_cpp.has_value());
  EXPECT_FALSE(r.clusters());
  EXPECT_EQ(r.records_in_window, 51);  // cpp 250..300
}

TEST(AnalysisDetector, GrowingLowestShellIsUnstableWithTheRightOnset) {
  // E_perp(1) = 1 + exp(2 g (t - 100)) with g = 0.04 per cpp (amplitude growth, methods.md §2 at alpha = 0.8,
  // L ~ 1.25 L_c), higher shells flat at 1. Noiseless onset of dominance by F = 3: exp(2 g (t - 100)) = 2,
  // t* = 100 + ln 2 / (2 g) = 108.66 cpp.
  const double g = 0.04;
  auto perp = [g](int i, double c) { return i == 0 ? 1.0 + std::exp(2 * g * (c - 100)) : 1.0; };
  // Relative noise 0.1 (a long-run or larger-system average): the instantaneous ratio then crosses 3 within
  // about ln(1.3)/(d ln E1/dt ~ 0.053) ~ 5 cpp of t*; tolerance 8 cpp.
  const auto s = series(300, perp, flat, 0.1, 2);
  const auto r = ga::detect_vortex(s, ga::DetectorSettings{});
  EXPECT_EQ(r.verdict, ga::Verdict::unstable) << r.reason;
  ASSERT_TRUE(r.vortex_onset_cpp.has_value());
  EXPECT_NEAR(*r.vortex_onset_cpp, 100 + std::log(2.0) / (2 * g), 8.0);
  // Over the window the slope of ln E1 is 2 g = 0.08 per cpp (the +1 is negligible there): 5 % (noise
  // 0.1 per record over 51 records gives a slope error ~ 0.1 / (51^0.5 x 15) ~ 1e-3).
  EXPECT_NEAR(r.transverse.slope_per_cpp, 2 * g, 0.05 * 2 * g);
  EXPECT_FALSE(r.clusters());
}

TEST(AnalysisDetector, DominantSteadyPlateauIsStableAndNotSaturated) {
  // A plateau of 10 (a stable HCS at 0.95 L_vortex: 1 / (1 - 0.95^2) = 10.3) dominating flat higher
  // shells tenfold, below the level 20.
  auto perp = [](int i, double) { return i == 0 ? 10.0 : 1.0; };
  const auto r = ga::detect_vortex(series(300, perp, flat, 0.1, 3), ga::DetectorSettings{});
  EXPECT_EQ(r.verdict, ga::Verdict::stable) << r.reason;
  EXPECT_TRUE(r.transverse.dominates);
  EXPECT_FALSE(r.transverse.growing);
  EXPECT_FALSE(r.transverse.saturated);  // it never grew: a steady (if enhanced) plateau
  EXPECT_FALSE(r.transverse.above_level);
  // the final window's mean of a plateau of 10 with 10 % noise per record: 0.1 / sqrt(51) = 1.4 %
  // per window, so 10 within 3 % (two standard errors)
  EXPECT_NEAR(r.transverse.window_mean, 10.0, 0.3);
  EXPECT_NE(r.reason.find("steady plateau"), std::string::npos);
}

TEST(AnalysisDetector, LowestShellFarAboveTheLevelIsUnstableThoughTheSecondGrowsToo) {
  // Above sqrt(2) L_vortex the shell n2 = 2 is unstable too (a helper's probe: at 2 L_vortex shell 1
  // grew from 7 to a window mean of 186 while shell 2 held 69, dominance 2.7 < 3, and the run was
  // judged stable). Shell 1 grows at 0.06 per cpp in ln E from 100 cpp and saturates at 400, shell 2
  // at 0.04 and saturates at 200: dominance 2 at the end.
  auto perp = [](int i, double c) {
    if (i == 0) return std::min(400.0, 1.0 + std::exp(0.06 * (c - 100)));
    if (i == 1) return std::min(200.0, 1.0 + std::exp(0.04 * (c - 100)));
    return 1.0;
  };
  const auto r = ga::detect_vortex(series(400, perp, flat, 0.1, 7), ga::DetectorSettings{});
  EXPECT_EQ(r.verdict, ga::Verdict::unstable) << r.reason;
  EXPECT_FALSE(r.transverse.dominates);
  EXPECT_TRUE(r.transverse.above_level);
  EXPECT_NE(r.reason.find(">= level"), std::string::npos) << r.reason;
  // Onset: shell 1 reaches the level 20 at 100 + ln 19 / 0.06 = 149.1 cpp (before it dominates shell 2
  // by 3, at ~155); from then on E1 >= 20 at every record. The record noise (10 %) moves the crossing
  // by ln(1.1) / 0.06 = 1.6 cpp per standard deviation; 5 cpp is three of them.
  ASSERT_TRUE(r.vortex_onset_cpp.has_value());
  EXPECT_NEAR(*r.vortex_onset_cpp, 100 + std::log(19.0) / 0.06, 5.0);
  // with the level out of reach the same series is stable: the old rule alone
  ga::DetectorSettings high;
  high.level = 1e6;
  EXPECT_EQ(ga::detect_vortex(series(400, perp, flat, 0.1, 7), high).verdict, ga::Verdict::stable);
}

TEST(AnalysisDetector, TheLevelIsJudgedOnTheFinalWindow) {
  // A steady plateau of 12 over flat higher shells (dominance 12, no growth) with a 60-cpp excursion
  // to 30: in mid-run it is stable (judged on any window of the run, a plateau near the level was
  // unstable in 2 of 24 replicates in 400 cpp and 17 of 24 in 3000: the verdict depended on the
  // run's length), in the final window it is unstable by the level.
  auto bump_at = [](double from) {
    return [from](int i, double c) { return i != 0 ? 1.0 : (c >= from && c < from + 60 ? 30.0 : 12.0); };
  };
  const auto mid = ga::detect_vortex(series(400, bump_at(150), flat, 0.05, 10), ga::DetectorSettings{});
  EXPECT_EQ(mid.verdict, ga::Verdict::stable) << mid.reason;
  EXPECT_NEAR(mid.transverse.window_mean, 12.0, 0.5);  // 5 % noise: 0.05 x 12 / sqrt(51) = 0.08
  const auto end = ga::detect_vortex(series(400, bump_at(345), flat, 0.05, 10), ga::DetectorSettings{});
  EXPECT_EQ(end.verdict, ga::Verdict::unstable) << end.reason;
  EXPECT_TRUE(end.transverse.above_level);
  ASSERT_TRUE(end.vortex_onset_cpp.has_value());
  // E >= 20 from 345 cpp; before it the plateau dominates the flat shells by 12 >= 3 at every record,
  // so the criterion holds without a break from the first record judged, skip_cpp = 20
  EXPECT_EQ(*end.vortex_onset_cpp, 20.0);
}

TEST(AnalysisDetector, EveryUnstableVerdictHasAnOnset) {
  // A helper's probe: runs judged unstable on the final window's mean, whose last record dipped below
  // dominance by 3 (ratio 2.4), had no onset (NaN), since the onset needed dominance at every later
  // record. Shell 1 grows from 230 cpp to a plateau of 12 (below the level, from 270 cpp on),
  // dominating flat higher shells, and its last record is pulled down to 2: the window's mean still
  // dominates, and is ~8 times the shell's mean before the window.
  auto perp = [](int i, double c) {
    if (i != 0) return 1.0;
    if (c > 299.5) return 2.0;
    return std::min(12.0, 1.0 + std::exp(0.06 * (c - 230)));
  };
  const auto r = ga::detect_vortex(series(300, perp, flat, 0.05, 8), ga::DetectorSettings{});
  ASSERT_EQ(r.verdict, ga::Verdict::unstable) << r.reason;
  EXPECT_TRUE(r.transverse.beyond_history);
  ASSERT_TRUE(r.vortex_onset_cpp.has_value());
  // dominance by 3 from 230 + ln 2 / 0.06 = 241.6 cpp (noise 5 %: 0.8 cpp per standard deviation)
  EXPECT_NEAR(*r.vortex_onset_cpp, 230 + std::log(2.0) / 0.06, 3.0);
}

TEST(AnalysisDetector, RisingFluctuationOfASteadyPlateauIsStable) {
  // Near L_vortex a stable plateau dominates shell 2 by ~3 and drifts slowly: a helper's probe found
  // replicates at 0.9 L_vortex judged unstable on a 50-cpp slope that passed 3 standard errors by
  // chance. Here shell 1 is 5 exp(0.5 sin(2 pi t / 150)), a plateau breathing with a period of 150
  // cpp, rising through the final window [250, 300] (phase 240 to 360 degrees: slope of ln E 0.0087
  // per cpp, ~20 standard errors at 5 % noise), mean there ~4 over flat higher shells (dominance 4).
  // The slope rule alone called it unstable; its final window is 0.8 of its mean since skip_cpp.
  auto perp = [](int i, double c) { return i == 0 ? 5.0 * std::exp(0.5 * std::sin(2 * M_PI * c / 150)) : 1.0; };
  const auto r = ga::detect_vortex(series(300, perp, flat, 0.05, 9), ga::DetectorSettings{});
  EXPECT_TRUE(r.transverse.dominates);
  EXPECT_TRUE(r.transverse.growing);
  EXPECT_LT(r.transverse.growth_over_history, 1.0);
  EXPECT_EQ(r.verdict, ga::Verdict::stable) << r.reason;
  EXPECT_NE(r.reason.find("a steady plateau, or a vortex that saturated below the level"), std::string::npos) << r.reason;
}

TEST(AnalysisDetector, VortexThatGrewAndSaturatedIsUnstable) {
  // Grows at 0.08 per cpp in ln E from t = 60 and saturates at E = 40 (t ~ 106): flat over the final window.
  auto perp = [](int i, double c) { return i == 0 ? std::min(40.0, 1.0 + std::exp(0.08 * (c - 60))) : 1.0; };
  const auto r = ga::detect_vortex(series(300, perp, flat, 0.1, 6), ga::DetectorSettings{});
  EXPECT_EQ(r.verdict, ga::Verdict::unstable) << r.reason;
  EXPECT_TRUE(r.transverse.saturated);
  EXPECT_FALSE(r.transverse.growing);
  // growth between the first window after the transient, [20, 70] (noiseless mean of ln E: ln 1.445),
  // and the final one, [250, 300] (ln 40): 27.7 without noise (computed below); with this seed
  // 26.8 (printed). 10 % margin: the 10 % noise per record moves each window's mean ln E by
  // 0.1 / sqrt(51) = 0.014, the ratio by ~2 % (1 standard error), so 10 % is 5 of them.
  double noiseless = 0;
  for (int c = 20; c < 70; ++c) noiseless += std::log(std::min(40.0, 1.0 + std::exp(0.08 * (c - 60)))) / 50.0;
  noiseless = 40.0 / std::exp(noiseless);
  std::printf("growth since the transient %.3f (noiseless %.3f)\n", r.transverse.growth_since_skip, noiseless);
  EXPECT_NEAR(r.transverse.growth_since_skip, noiseless, 0.1 * noiseless);
  ASSERT_TRUE(r.vortex_onset_cpp.has_value());
  EXPECT_NEAR(*r.vortex_onset_cpp, 60 + std::log(2.0) / 0.08, 8.0);  // as above: noiseless 68.7 cpp
}

TEST(AnalysisDetector, GrowingDensityModesAreReportedAsClusters) {
  auto perp = [](int i, double c) { return i == 0 ? 1.0 + std::exp(0.08 * (c - 100)) : 1.0; };
  auto dens = [](int i, double c) { return i == 0 ? 1.0 + std::exp(0.05 * (c - 150)) : 1.0; };
  const auto r = ga::detect_vortex(series(300, perp, dens, 0.1, 4), ga::DetectorSettings{});
  EXPECT_EQ(r.verdict, ga::Verdict::unstable);
  EXPECT_TRUE(r.clusters());
  ASSERT_TRUE(r.cluster_onset_cpp.has_value());
  // noiseless onset 150 + ln 2 / 0.05 = 163.9 cpp; slower growth than above, tolerance 12 cpp
  EXPECT_NEAR(*r.cluster_onset_cpp, 150 + std::log(2.0) / 0.05, 12.0);
}

TEST(AnalysisDetector, ShortRunIsUndeterminedAndBadSettingsThrow) {
  const auto s = series(60, flat, flat, 0.1, 5);  // < skip 20 + window 50
  EXPECT_EQ(ga::detect_vortex(s, ga::DetectorSettings{}).verdict, ga::Verdict::undetermined);
  ga::DetectorSettings d;
  d.low_n2 = 4;  // no recorded shell above it
  EXPECT_THROW(ga::detect_vortex(s, d), granmix::core::InputError);
  d = {};
  d.dominance = 0.5;
  EXPECT_THROW(ga::detect_vortex(s, d), granmix::core::InputError);
  d = {};
  d.level = 1.0;  // an uncorrelated gas holds 1: the level must lie above it
  EXPECT_THROW(ga::detect_vortex(s, d), granmix::core::InputError);
}

TEST(AnalysisDetector, SettingsComeFromTheScene) {
  granmix::core::Scene sc;
  sc.analysis.dominance = 5;
  sc.analysis.window_cpp = 80;
  sc.analysis.low_n2 = 2;
  sc.analysis.growth_sigma = 4;
  sc.analysis.level = 50;
  sc.run.skip_cpp = 30;
  const auto d = ga::DetectorSettings::from_scene(sc);
  EXPECT_EQ(d.dominance, 5);
  EXPECT_EQ(d.window_cpp, 80);
  EXPECT_EQ(d.low_n2, 2);
  EXPECT_EQ(d.growth_sigma, 4);
  EXPECT_EQ(d.level, 50);
  EXPECT_EQ(d.skip_cpp, 30);
}
