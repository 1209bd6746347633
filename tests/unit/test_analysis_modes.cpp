// Transverse relaxation rates on a synthetic Ornstein-Uhlenbeck series with planted zeta0*, eta*.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "granmix/analysis/modes.hpp"
#include "granmix/core/error.hpp"
#include "granmix/core/rng.hpp"

namespace ga = granmix::analysis;
using granmix::core::Rng;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(AnalysisModes, OrnsteinUhlenbeckRatesAndPlantedCoefficientsRecovered) {
  // Planted theory: zeta0* = 0.4, eta* = 2.5, n sigma^3 = 0.382 (phi = 0.2), sigma = 1:
  // L_vortex/sigma = (5 sqrt(pi)/(4 sqrt 2)) sqrt(eta/zeta)/(n sigma^3) = 10.25; the box is 0.6 of that.
  const double zeta = 0.4, eta = 2.5;
  ga::ReducedUnits u;
  u.sigma12 = 1;
  u.n_sigma12_cubed = 0.382;
  u.mean_free_path = 0.05;  // k l_mfp << 1 for all four shells
  const double Lv = 5 * std::sqrt(kPi) / (4 * std::sqrt(2.0)) * std::sqrt(eta / zeta) / u.n_sigma12_cubed;
  const double L = 0.6 * Lv;
  const ga::ModeRecorder rec(4, L, 1000);
  ga::ModeSeries s = rec.make_series();
  // Each (vector, polarisation) is an independent complex OU process with rate s_n = zeta - eta k_n^2/2 per tau,
  // sampled every dtau = 0.05 (records every 0.2 cpp at dtau/dcpp = 0.25), 20000 records after the skip.
  const double dtau = 0.05;
  const std::size_t R = 20000 + 100;
  std::vector<double> rho(s.vectors.size());
  std::vector<double> planted;
  for (int n2 : s.shells) {
    const double k = u.reduced_k(2 * kPi * std::sqrt(double(n2)) / L);
    planted.push_back(zeta - 0.5 * eta * k * k);
  }
  for (std::size_t v = 0; v < s.vectors.size(); ++v)
    rho[v] = std::exp(planted[static_cast<std::size_t>(s.shell_of_vector[v])] * dtau);
  Rng rng(77);
  std::vector<std::complex<double>> w(2 * s.vectors.size());
  for (auto& z : w) z = {rng.normal() / std::sqrt(2.0), rng.normal() / std::sqrt(2.0)};
  for (std::size_t t = 0; t < R; ++t) {
    ga::ModeRecord r;
    r.cpp = 0.2 * static_cast<double>(t);  // the first 100 records (20 cpp) fall in the skipped transient
    r.tau = dtau * static_cast<double>(t);
    for (std::size_t q = 0; q < w.size(); ++q) {
      const double a = rho[q / 2];
      const double f = std::sqrt((1 - a * a) / 2);
      w[q] = a * w[q] + std::complex<double>(f * rng.normal(), f * rng.normal());
    }
    r.w_perp = w;
    s.records.push_back(std::move(r));
  }
  // A Markov process has no kinetic memory: fit from lag 1 (the defaults skip 2 tau, where the fast shells
  // of this box have decayed to the noise).
  ga::RelaxationSettings st;
  st.min_lag_tau = 0;
  st.min_correlation = 0.1;
  st.max_k_mfp = 0.5;
  const auto fit = ga::fit_relaxation(s, u, st);
  ASSERT_TRUE(fit.valid) << fit.note;
  ASSERT_EQ(fit.shells.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& sh = fit.shells[i];
    ASSERT_TRUE(sh.used) << sh.note;
    // Within 3 jackknife standard errors (the error estimate itself is good to ~1/sqrt(2 x 19) = 16 %), and the
    // error is informative: below 10 % of the rate.
    EXPECT_NEAR(sh.rate, planted[i], 3 * sh.rate_error) << "shell " << sh.n2;
    EXPECT_LT(sh.rate_error, 0.1 * std::abs(planted[i]));
  }
  EXPECT_NEAR(fit.zeta0_star, zeta, 3 * fit.zeta0_error);
  EXPECT_NEAR(fit.eta_star, eta, 3 * fit.eta_error);
  EXPECT_LT(fit.eta_error, 0.1 * eta);
  EXPECT_NEAR(fit.kc, std::sqrt(2 * zeta / eta), 3 * fit.kc_error);
  EXPECT_NEAR(fit.L_vortex_over_sigma12, Lv, 3 * fit.L_vortex_error);
  EXPECT_EQ(fit.records_used, 20000);
  // With zeta0* fixed to its planted value only eta* is fitted (through the fixed intercept): it is recovered
  // within 3 standard errors, and more precisely than by the free fit (no intercept to trade it against).
  ga::RelaxationSettings fixed_st = st;
  fixed_st.zeta0_fixed = zeta;
  const auto fixed = ga::fit_relaxation(s, u, fixed_st);
  ASSERT_TRUE(fixed.valid) << fixed.note;
  EXPECT_EQ(fixed.zeta0_star, zeta);
  EXPECT_EQ(fixed.zeta0_error, 0.0);
  EXPECT_EQ(fixed.dof, 3);
  EXPECT_NEAR(fixed.eta_star, eta, 3 * fixed.eta_error);
  EXPECT_LT(fixed.eta_error, fit.eta_error);
  fixed_st.zeta0_fixed = -0.1;
  EXPECT_THROW(ga::fit_relaxation(s, u, fixed_st), granmix::core::InputError);
}

TEST(AnalysisModes, ColoredNoiseShoulderBiasesShortLagFitsAndMinLagTauRemovesIt) {
  // Each series relaxes at the planted rate s but is driven by noise with memory (correlation rate G = 3 per tau,
  // a stand-in for the kinetic stress memory of the hard-sphere runs): c(l) = (G e^{s l} + s e^{-G l})/(G + s),
  // flat at l = 0 and exponential at s only for l >> 1/(G + s). A fit from lag 1 is biased towards slow decay;
  // the default fit, which starts at 2 tau, recovers s.
  const double zeta = 0.4, eta = 2.5, G = 3.0;
  ga::ReducedUnits u;
  u.sigma12 = 1;
  u.n_sigma12_cubed = 0.382;
  u.mean_free_path = 0.05;
  const double Lv = 5 * std::sqrt(kPi) / (4 * std::sqrt(2.0)) * std::sqrt(eta / zeta) / u.n_sigma12_cubed;
  const ga::ModeRecorder rec(2, 0.8 * Lv, 1000);
  ga::ModeSeries s = rec.make_series();
  const double dtau = 0.1;
  const std::size_t R = 100000 + 100;
  std::vector<double> planted;
  for (int n2 : s.shells) {
    const double k = u.reduced_k(2 * kPi * std::sqrt(double(n2)) / (0.8 * Lv));
    planted.push_back(zeta - 0.5 * eta * k * k);
  }
  Rng rng(91);
  const std::size_t Q = 2 * s.vectors.size();
  std::vector<std::complex<double>> w(Q), xi(Q);
  const double b = std::exp(-G * dtau);
  for (std::size_t t = 0; t < R; ++t) {
    ga::ModeRecord r;
    r.cpp = 0.2 * static_cast<double>(t);
    r.tau = dtau * static_cast<double>(t);
    for (std::size_t q = 0; q < Q; ++q) {
      const double a = std::exp(planted[static_cast<std::size_t>(s.shell_of_vector[q / 2])] * dtau);
      xi[q] = b * xi[q] + std::complex<double>(rng.normal(), rng.normal());
      w[q] = a * w[q] + dtau * xi[q];
    }
    r.w_perp.assign(w.begin(), w.end());
    s.records.push_back(std::move(r));
  }
  ga::RelaxationSettings from_lag1;  // the former defaults
  from_lag1.min_lag_tau = 0;
  from_lag1.min_correlation = 0.1;
  const auto biased = ga::fit_relaxation(s, u, from_lag1);
  const auto fit = ga::fit_relaxation(s, u, ga::RelaxationSettings{});
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_TRUE(fit.shells[i].used) << fit.shells[i].note;
    ASSERT_TRUE(biased.shells[i].used) << biased.shells[i].note;
    EXPECT_NEAR(fit.shells[i].rate, planted[i], 3 * fit.shells[i].rate_error) << "shell " << fit.shells[i].n2;
    EXPECT_GT(fit.shells[i].log_amplitude, 0.0);  // the line lies above c(0) = 1: the shoulder
    std::printf("shell %d planted %.4f: from 2 tau %.4f +- %.4f, from lag 1 %.4f +- %.4f\n", fit.shells[i].n2,
                planted[i], fit.shells[i].rate, fit.shells[i].rate_error, biased.shells[i].rate,
                biased.shells[i].rate_error);
  }
  // The faster shell (c spans only ~3 tau) is biased towards slow decay by many standard errors from lag 1.
  EXPECT_GT(biased.shells[1].rate - planted[1], 4 * biased.shells[1].rate_error);
}

TEST(AnalysisModes, ShellsWithLargeKMeanFreePathAreNotFitted) {
  ga::ReducedUnits u{1.0, 0.382, 2.0};  // l_mfp = 2: every shell of a 6-sigma box has k l_mfp > 2
  const ga::ModeRecorder rec(2, 6.0, 100);
  ga::ModeSeries s = rec.make_series();
  Rng rng(3);
  for (int t = 0; t < 2000; ++t) {
    ga::ModeRecord r;
    r.cpp = 20 + t;
    r.tau = 0.25 * t;
    for (std::size_t q = 0; q < 2 * s.vectors.size(); ++q) r.w_perp.emplace_back(rng.normal(), rng.normal());
    s.records.push_back(r);
  }
  const auto fit = ga::fit_relaxation(s, u, ga::RelaxationSettings{});
  EXPECT_FALSE(fit.valid);
  for (const auto& sh : fit.shells) EXPECT_FALSE(sh.used);
}

TEST(AnalysisModes, ReducedUnitsFromTheoryMatchPredictionReducedK) {
  const auto mp = granmix::theory::MixtureParams::monodisperse(0.2, 0.8);
  const auto pr = granmix::theory::predict(mp);
  const auto u = ga::ReducedUnits::from_theory(mp, pr);
  // same formula, two implementations: 1e-12
  EXPECT_NEAR(u.reduced_k(0.7), pr.reduced_k(0.7 * u.sigma12), 1e-12);
  // monodisperse Enskog mean free path 1 / (sqrt 2 pi n sigma^2 chi): the same expression in other
  // code (chi from the same BMCSL), so equal to round-off: 1e-12 relative
  const double lmfp = 1.0 / (std::sqrt(2.0) * kPi * pr.n * pr.chi(0, 0));
  EXPECT_NEAR(u.mean_free_path, lmfp, 1e-12 * lmfp);
}
