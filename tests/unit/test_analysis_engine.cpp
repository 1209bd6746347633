// Analysis on engine output (monodisperse phi = 0.2, alpha = 0.8, where the theory is firm:
// L_vortex = 10.97 sigma). The detector tests run by default for both engines (Kokkos is initialised by
// the test's main); the *_Full test only with GRANMIX_FULL=1 (the convention of the event-engine tests):
// it needs thousands of cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "granmix/analysis/detector.hpp"
#include "granmix/analysis/modes.hpp"
#include "granmix/core/error.hpp"
#include "granmix/engine/run.hpp"

namespace ga = granmix::analysis;
using granmix::core::BoxCount;
using granmix::core::Mixture;
using granmix::core::Scene;

namespace {
bool full() {
  const char* f = std::getenv("GRANMIX_FULL");
  return f && std::string(f) == "1";
}

struct Case {
  Scene scene;
  BoxCount box;
  granmix::theory::MixtureParams tp;
  granmix::theory::Prediction pred;
};

Case make_case(const std::string& engine, double L_over_Lv, double cpp) {
  Case c;
  c.tp = granmix::theory::MixtureParams::monodisperse(0.2, 0.8);
  c.pred = granmix::theory::predict(c.tp);
  c.scene.mixture = Mixture::monodisperse(0.2, 0.8);
  c.scene.engine.kind = engine;
  c.scene.run.cpp = cpp;
  c.scene.run.rescale = true;
  c.scene.run.equilibrate_cpp = 10;
  c.box = granmix::core::box_for_side(c.scene.mixture, L_over_Lv * c.pred.L_vortex_over_sigma12);
  return c;
}

/// Run one replicate and record the lowest 4 shells every `every` cpp (no snapshots kept). Both
/// engines are always built, so an engine that cannot be made is a failure (the exception
/// propagates), not a skip.
/// `zeta_direct` (optional): the run's cooling rate zeta0* = -(d ln T_unscaled / d tau) / 2 (tau = (1/2) int nu_H dt)
/// measured from 20 cpp to the end, the direct value the relaxation fit's intercept is compared with.
ga::ModeSeries record(const Case& c, std::uint64_t seed, double every, double* zeta_direct = nullptr) {
  const std::unique_ptr<granmix::engine::Engine> e = granmix::engine::make_engine(c.scene, c.box, seed);
  const ga::ModeRecorder rec(4, c.box.L, c.box.N);
  ga::ModeSeries s = rec.make_series();
  double t0 = -1, lnT0 = 0;
  for (double t = 0; t <= c.scene.run.cpp + 1e-9; t += every) {
    try {
      e->advance_to_cpp(t);
    } catch (const std::exception& err) {
      throw std::runtime_error(std::string(err.what()) + " [while advancing to " + std::to_string(t) + " cpp, N = " +
                               std::to_string(c.box.N) + ", seed " + std::to_string(seed) + "]");
    }
    s.records.push_back(rec.record(e->snapshot()));
    if (zeta_direct && t0 < 0 && t >= 20.0 - 1e-9) {
      const auto o = e->observe();
      t0 = o.tau;
      lnT0 = o.lnT_unscaled;
    }
  }
  if (zeta_direct) {
    const auto o = e->observe();
    *zeta_direct = -(o.lnT_unscaled - lnT0) / (o.tau - t0) / 2.0;
  }
  return s;
}

/// The detector's verdict on `replicates` runs (seeds 7, 8, ...) must be `expect` for a strict
/// majority of them. One run is one trajectory of a chaotic system: on a threaded backend the order
/// of a particle's simultaneous contact terms (atomics) changes its last bits from run to run, and
/// any change of the engine's arithmetic does too, so a marginal seed may go either way (measured:
/// seed 7 at 1.5 L_vortex on OpenMP judged a steady plateau of dominance 3.2 in one run of CI,
/// unstable in the next eight). Several seeds make the test a statement about the box size, which
/// is what it checks. `every_one`: all of them must (where the physics leaves no margin for chance).
void judged(const std::string& engine, double L_over_Lv, double cpp, ga::Verdict expect, int replicates = 1,
            bool every_one = false) {
  const Case c = make_case(engine, L_over_Lv, cpp);
  int agree = 0;
  std::string reasons;
  for (int k = 0; k < replicates; ++k) {
    const auto s = record(c, 7 + static_cast<std::uint64_t>(k), 1.0);
    const auto r = ga::detect_vortex(s, ga::DetectorSettings::from_scene(c.scene));
    std::printf("[%s L = %.2f L_vortex, N = %lld, %g cpp, seed %d] %s; onset %s\n", engine.c_str(), L_over_Lv,
                static_cast<long long>(c.box.N), cpp, 7 + k, r.reason.c_str(),
                r.vortex_onset_cpp ? std::to_string(*r.vortex_onset_cpp).c_str() : "none");
    agree += r.verdict == expect ? 1 : 0;
    reasons += "seed " + std::to_string(7 + k) + ": " + r.reason + "\n";
  }
  if (every_one)
    EXPECT_EQ(agree, replicates) << reasons;
  else
    EXPECT_GT(2 * agree, replicates) << reasons;
}
}  // namespace

TEST(AnalysisEngine, Event_UnstableAboveLvortex) {
  // 1.5 L_vortex: ln E of shell 1 grows at (1 - alpha^2)/3 (1 - 1/1.5^2) = 0.067 per cpp; 200 cpp suffice.
  judged("event", 1.5, 200, ga::Verdict::unstable);
}
TEST(AnalysisEngine, Event_UnstableFarAboveLvortex) {
  // 3 L_vortex (N = 13 610): the shells n2 = 1 to 8 are all unstable, ln E of shell 1 grows at
  // 0.107 per cpp and of shell 2 at 0.093, so shell 1 never dominates shell 2 by 3 before both
  // saturate; a helper's probe found 5 of 12 such runs judged stable with shell 1 at 280-1100 times
  // an uncorrelated gas. Every replicate must be unstable (here by the level; with the level out of
  // reach, analysis.level = 1e6, seed 10 is judged stable: dominance 2.54 < 3, shell 1 at 1280).
  judged("event", 3.0, 300, ga::Verdict::unstable, 4, true);
}
TEST(AnalysisEngine, Event_StableAt0p6Lvortex) {
  judged("event", 0.6, 300, ga::Verdict::stable);
}
TEST(AnalysisEngine, Soft_UnstableAboveLvortex) {
  // Three seeds (the event engine's single run is deterministic: same arithmetic every run).
  judged("soft", 1.5, 200, ga::Verdict::unstable, 3);
}
TEST(AnalysisEngine, Soft_StableAt0p6Lvortex) {
  judged("soft", 0.6, 300, ga::Verdict::stable);
}

TEST(AnalysisEngine, Event_RelaxationRatesGiveEnskogCoefficients_Full) {
  if (!full()) GTEST_SKIP() << "set GRANMIX_FULL=1";
  // 0.8 L_vortex (N ~ 260), R x 1000 cpp recorded every 0.25 cpp (~0.3 s each): shell 1 decays at
  // s = zeta0*(1 - 1/0.64), a correlation time of ~ 25 cpp. Only two shells have k l_mfp <= 0.35, so a free
  // intercept is the extrapolation zeta0* = 2 s_1 - s_2: about twice the shell-1 error (400 runs: +- 0.008, 3.3 %
  // of zeta0*, so a 3 % check on it would fail a third of the time on noise alone) and twice any shell-1 bias.
  // And shell 1 has one (issue #6): measured at 400 runs, s_1 = -0.1779 +- 0.0034 against zeta0*(direct) -
  // eta*(Enskog) k^2/2 = -0.1653 (7.6 % faster), s_2 = -0.5937 +- 0.0044 against -0.5772, free fit zeta0* =
  // 0.2379 +- 0.0081 (direct 0.2467). Cause: nonlinear mode coupling (advection) among the enhanced lowest modes
  // (<|w|^2> = 2.53 at shell 1, the linear fluctuating-hydrodynamics value 1/(1 - k_c^2/k^2) = 2.49; effect
  // O(<|w|^2>/N), absent from linear Enskog hydrodynamics, fixed by N at fixed L/L_vortex): conditioned on the
  // energy Z of the other shell-1 modes' velocity along k^ at the time origin, s_1 = -0.1680 - 0.0047 Z (Z = 0 to
  // 4.8, slope 4.4 sigma); on their perpendicular polarisations (which cannot advect the mode) no such rise.
  // The acceptance (free fit within 10 % of Enskog, its zeta0* within 3 % of the direct cooling rate)
  // is checked as stated: the 3 % check fails here by that bias (about -3.5 %) plus noise, a measured physical
  // effect of this N, not a tolerance to widen. Beside it, with zeta0* fixed to the directly measured cooling
  // rate, the fitted eta* is checked against Enskog. GRANMIX_RELAX_RUNS sets R (default 400, ~2-4 min).
  // Larger ensembles (2026-12-17, two of 1800 runs side by side: GRANMIX_RELAX_RUNS=1800 GRANMIX_RELAX_SEED0=11
  // and =1811, 14 min each): free fit zeta0* = 0.2320 +- 0.0041 and 0.2380 +- 0.0030 against the direct 0.2468
  // (weighted together -4.4 +- 1.0 %: 4.5 standard errors from zero, 1.4 beyond the 3 % line), eta* = 1.879 +- 0.013 and 1.896 +- 0.012 (Enskog
  // 1.887); s_1 = -0.1782 +- 0.0017 and -0.1759 +- 0.0008 (6.5-7.9 % faster than -0.1652), s_2 = -0.5884 +- 0.0023
  // and -0.5899 +- 0.0025; the first ensemble's free zeta0* is also 12 % below Enskog's 0.2637 (the direct rate
  // itself is 6.4 % below it).
  // GRANMIX_RELAX_L=0.6 (400 runs): direct zeta0* = 0.2537, shell 1 (k_red = 0.881, k l_mfp = 0.32)
  // -0.4629 +- 0.0069 against -0.4787 (3.3 % slower; no dependence on Z there: finite-k l_mfp viscosity), and
  // only one shell with k l_mfp <= 0.35: the free fit has no intercept, the fixed one gives eta* = 1.85.
  const char* l_env = std::getenv("GRANMIX_RELAX_L");  // L / L_vortex, for probing the box-size dependence
  Case c = make_case("event", l_env ? std::atof(l_env) : 0.8, 1000);
  c.scene.engine.tc = 1e-3;
  std::vector<ga::ModeSeries> runs;
  double zeta_direct = 0;
  const char* runs_env = std::getenv("GRANMIX_RELAX_RUNS");
  const int R = runs_env ? std::max(4, std::atoi(runs_env)) : 400;
  // GRANMIX_RELAX_SEED0 (default 11): the first seed, so that independent ensembles can run side by side
  const char* seed_env = std::getenv("GRANMIX_RELAX_SEED0");
  const std::uint64_t seed0 = seed_env ? std::strtoull(seed_env, nullptr, 10) : 11;
  for (int r = 0; r < R; ++r) {
    double z = 0;
    runs.push_back(record(c, seed0 + static_cast<std::uint64_t>(r), 0.25, &z));
    zeta_direct += z / R;
  }
  ASSERT_GT(runs.front().N, 0);
  const auto u = ga::ReducedUnits::from_theory(c.tp, c.pred);
  const auto fit = ga::fit_relaxation(runs, u, ga::RelaxationSettings{});
  ga::RelaxationSettings fixed_st;
  fixed_st.zeta0_fixed = zeta_direct;
  const auto fixed = ga::fit_relaxation(runs, u, fixed_st);
  for (const auto& sh : fit.shells) {
    std::printf("n2 = %d k_red = %.3f k l = %.3f rate = %.4f +- %.4f (theory %.4f, with the direct zeta0* %.4f) fit "
                "lags %.2f..%.2f tau, log amplitude %.4f %s\n", sh.n2, sh.k_reduced, sh.k_mfp, sh.rate, sh.rate_error,
                c.pred.s_perp(sh.k_reduced), zeta_direct - 0.5 * c.pred.eta_star * sh.k_reduced * sh.k_reduced,
                sh.fit_first_lag_tau, sh.fit_last_lag_tau, sh.log_amplitude, sh.note.c_str());
    // Diagnostics: the local decay rate d ln c / d tau over ~1 tau windows (an exponential gives a flat line).
    std::printf("   local rate:");
    for (std::size_t l = 0; l + 4 < sh.c.size() && sh.c[l + 4] > 0.02; l += 4)
      std::printf(" %.1f:%.3f", sh.lag_tau[l + 2], std::log(sh.c[l + 4] / sh.c[l]) / (sh.lag_tau[l + 4] - sh.lag_tau[l]));
    std::printf("\n");
  }
  std::printf("zeta0* = %.4f +- %.4f (theory %.4f), eta* = %.4f +- %.4f (theory %.4f), L_vortex = %.3f +- %.3f (%.3f)\n",
              fit.zeta0_star, fit.zeta0_error, c.pred.zeta0_star, fit.eta_star, fit.eta_error, c.pred.eta_star,
              fit.L_vortex_over_sigma12, fit.L_vortex_error, c.pred.L_vortex_over_sigma12);
  std::printf("zeta0* measured directly from the cooling: %.4f\n", zeta_direct);
  std::printf("zeta0* fixed to it: eta* = %.4f +- %.4f (theory %.4f), L_vortex = %.3f +- %.3f\n", fixed.eta_star,
              fixed.eta_error, c.pred.eta_star, fixed.L_vortex_over_sigma12, fixed.L_vortex_error);
  ASSERT_TRUE(fixed.valid) << fixed.note;
  // eta* from the rates with zeta0* fixed to the direct cooling rate: within 10 % of Enskog (Sonine, finite-k
  // and the shell-1 mode coupling above are a few %).
  EXPECT_NEAR(fixed.eta_star, c.pred.eta_star, 0.1 * c.pred.eta_star);
  EXPECT_NEAR(c.pred.zeta0_star, zeta_direct, 0.1 * c.pred.zeta0_star);
  ASSERT_TRUE(fit.valid) << fit.note;
  // The acceptance for the free two-parameter fit: within 10 % of the Enskog values (Sonine and finite-k
  // corrections are a few %), and its zeta0* within 3 % of the directly measured cooling rate of the same runs
  // (fails at 0.8 L_vortex: the intercept carries twice the shell-1 mode-coupling bias, see above).
  EXPECT_NEAR(fit.zeta0_star, c.pred.zeta0_star, 0.1 * c.pred.zeta0_star);
  EXPECT_NEAR(fit.eta_star, c.pred.eta_star, 0.1 * c.pred.eta_star);
  EXPECT_NEAR(fit.zeta0_star, zeta_direct, 0.03 * zeta_direct);
}
