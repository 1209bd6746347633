/// \file test_enskog.cpp
/// Unit tests of the Enskog theory (granmix/theory/enskog.hpp) against shared/reference/theory.md:
/// monodisperse limits (GD99, classical Enskog), the dilute elastic limit (Chapman-Cowling), the key
/// numbers of theory.md section 6 and methods.md section 2, symmetries and unit invariance, independent
/// GHD theta-form formulas, the HCS root finder at hard points, the paper's qualitative statements, and
/// input validation.
///
/// Tolerances: the implementation evaluates algebraically identical expressions in a different order, so
/// agreement is limited by round-off: ~1e-15 per operation, amplified by at most ~1e2 through the 2x2
/// solves and cancellations at the tested points; "1e-12 relative" therefore has a safety margin of 10-100
/// while still catching any wrong coefficient (which would show up at 1e-3 or worse).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "granmix/theory/enskog.hpp"

namespace {

using granmix::theory::chi_bmcsl;
using granmix::theory::collision_rates;
using granmix::theory::cooling_rates;
using granmix::theory::hcs_temperature_ratios;
using granmix::theory::HcsStrategy;
using granmix::theory::MixtureParams;
using granmix::theory::predict;
using granmix::theory::Prediction;

constexpr double kPi = 3.141592653589793238462643383279502884;

double rel(double a, double b) {
  if (a == b) return 0.0;
  return std::abs(a - b) / std::max(std::abs(a), std::abs(b));
}

#define EXPECT_REL(a, b, tol) EXPECT_LE(rel((a), (b)), (tol)) << #a " = " << (a) << ", " #b " = " << (b)

/// Every double of a Prediction must be finite except the documented infinities.
void expect_no_nan(const Prediction& r) {
  auto finite = [](const Eigen::MatrixXd& m) { return m.allFinite(); };
  EXPECT_TRUE(finite(r.chi));
  EXPECT_TRUE(finite(r.gamma));
  EXPECT_TRUE(finite(r.zeta_i_star));
  EXPECT_TRUE(finite(r.tau_star));
  EXPECT_TRUE(finite(r.eta_k_i_star));
  EXPECT_TRUE(finite(r.collision_rate_T1));
  for (double v : {r.n, r.n_sigma12_cubed, r.xi2, r.T1_over_T2, r.zeta0_star, r.p_over_nT, r.eta_kinetic_star,
                   r.eta_collisional_star, r.eta_star, r.kappa_star, r.kc_perp, r.cpp_rate_T1,
                   r.cooling_rate_per_cpp, r.hcs_residual})
    EXPECT_TRUE(std::isfinite(v)) << v;
  EXPECT_FALSE(std::isnan(r.L_vortex_over_sigma12));
  EXPECT_FALSE(std::isnan(r.L_vortex_over_sigma12_dimensional));
}

MixtureParams ternary(std::vector<double> m, std::vector<double> d, std::vector<double> x, double phi,
                      double alpha) {
  MixtureParams p;
  p.mass = std::move(m);
  p.diameter = std::move(d);
  p.fraction = std::move(x);
  p.alpha = Eigen::MatrixXd::Constant(static_cast<int>(p.mass.size()), static_cast<int>(p.mass.size()), alpha);
  p.phi = phi;
  return p;
}

// --- GD99 monodisperse formulas, theory.md section 5, c = 0 ---------------------------------------
struct Gd99 {
  double chi, zeta, eta_k, eta, kappa, L, p;
};
Gd99 gd99(double phi, double a) {
  Gd99 g;
  g.chi = (1.0 - 0.5 * phi) / std::pow(1.0 - phi, 3);
  g.zeta = 5.0 / 12.0 * g.chi * (1.0 - a * a);
  const double nu_eta = g.chi * (3.0 - a) * (1.0 + a) / 4.0;
  g.eta_k = (1.0 - 0.4 * (1.0 + a) * (1.0 - 3.0 * a) * phi * g.chi) / (nu_eta - 0.5 * g.zeta);
  g.kappa = 128.0 / (5.0 * kPi) * phi * phi * g.chi * (1.0 + a);
  g.eta = g.eta_k * (1.0 + 0.8 * phi * g.chi * (1.0 + a)) + 0.6 * g.kappa;
  // Eq. (7) with n sigma^3 = 6 phi / pi.
  g.L = 5.0 * std::sqrt(kPi) / (4.0 * std::sqrt(2.0)) * std::sqrt(g.eta / g.zeta) / (6.0 * phi / kPi);
  // Monodisperse Enskog pressure, theory.md section 4 with one species: p/(nT) = 1 + 2 phi chi (1 + alpha).
  g.p = 1.0 + 2.0 * phi * g.chi * (1.0 + a);
  return g;
}

void expect_gd99(const Prediction& r, double phi, double a, double tol) {
  const Gd99 g = gd99(phi, a);
  EXPECT_REL(r.chi(0, 0), g.chi, tol);
  EXPECT_REL(r.zeta0_star, g.zeta, tol);
  EXPECT_REL(r.eta_kinetic_star, g.eta_k, tol);
  EXPECT_REL(r.eta_collisional_star, g.eta - g.eta_k, tol);
  EXPECT_REL(r.eta_star, g.eta, tol);
  EXPECT_REL(r.kappa_star, g.kappa, tol);
  EXPECT_REL(r.L_vortex_over_sigma12, g.L, tol);
  EXPECT_REL(r.p_over_nT, g.p, tol);
  EXPECT_REL(r.kc_perp, std::sqrt(2.0 * g.zeta / g.eta), tol);
  // Haff's law per collision per particle at c = 0 (methods.md section 2): (1 - alpha^2)/3.
  EXPECT_REL(r.cooling_rate_per_cpp, (1.0 - a * a) / 3.0, tol);
  EXPECT_REL(r.n_sigma12_cubed, 6.0 * phi / kPi, tol);
}

const std::vector<double> kPhiGrid = {0.01, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5};
const std::vector<double> kAlphaGrid = {0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99, 0.999};

TEST(EnskogMonodisperse, OneSpeciesReproducesGD99) {
  // 1e-12: same formulas evaluated through the general s-species code (round-off only).
  for (double phi : kPhiGrid)
    for (double a : kAlphaGrid) {
      SCOPED_TRACE("phi=" + std::to_string(phi) + " alpha=" + std::to_string(a));
      const Prediction r = predict(MixtureParams::monodisperse(phi, a));
      expect_gd99(r, phi, a, 1e-12);
      EXPECT_EQ(r.gamma[0], 1.0);
      EXPECT_EQ(r.T1_over_T2, 1.0);
      EXPECT_FALSE(r.elastic);
      EXPECT_REL(r.L_vortex_over_sigma12_dimensional, r.L_vortex_over_sigma12, 1e-12);
    }
}

TEST(EnskogMonodisperse, TwoIdenticalSpeciesReproduceGD99AtAnyX1) {
  // 1e-12: the binary sums collapse to the one-species formulas (theory.md section 5) up to round-off.
  for (double x1 : {0.01, 0.1, 0.37, 0.5, 0.9, 0.99})
    for (double phi : kPhiGrid)
      for (double a : kAlphaGrid) {
        SCOPED_TRACE("x1=" + std::to_string(x1) + " phi=" + std::to_string(phi) + " alpha=" + std::to_string(a));
        const Prediction r = predict(MixtureParams::binary(x1, 1.0, 1.0, phi, a));
        expect_gd99(r, phi, a, 1e-12);
        EXPECT_REL(r.T1_over_T2, 1.0, 1e-13);
        // eta_i^k = x_i eta^k for identical species.
        EXPECT_REL(r.eta_k_i_star[0], x1 * r.eta_kinetic_star, 1e-12);
      }
}

TEST(EnskogMonodisperse, KeyMonodisperseNumbers) {
  // theory.md section 6: L/sigma = 10.9726 at phi = 0.2, alpha = 0.8 (4 decimals given: +-5e-5).
  EXPECT_NEAR(predict(MixtureParams::monodisperse(0.2, 0.8)).L_vortex_over_sigma12, 10.9726, 5e-5);
  // methods.md section 2, one decimal given: +-0.05.
  const double alphas[3] = {0.9, 0.8, 0.7};
  const double L01[3] = {28.5, 20.7, 17.4};
  const double L02[3] = {15.5, 11.0, 9.0};
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(predict(MixtureParams::monodisperse(0.1, alphas[k])).L_vortex_over_sigma12, L01[k], 0.05);
    EXPECT_NEAR(predict(MixtureParams::monodisperse(0.2, alphas[k])).L_vortex_over_sigma12, L02[k], 0.05);
  }
}

// --- Elastic limit -----------------------------------------------------------------------------
TEST(EnskogElastic, ClassicalEnskogViscosity) {
  // theory.md section 5 at alpha = 1: eta/eta_0 = (1 + 8 phi chi/5)^2/chi + 768 phi^2 chi/(25 pi); 1e-12 (round-off).
  for (double phi : kPhiGrid) {
    const double chi = (1.0 - 0.5 * phi) / std::pow(1.0 - phi, 3);
    const double eta = std::pow(1.0 + 1.6 * phi * chi, 2) / chi + 768.0 * phi * phi * chi / (25.0 * kPi);
    for (const MixtureParams& p : {MixtureParams::monodisperse(phi, 1.0), MixtureParams::binary(0.3, 1.0, 1.0, phi, 1.0)}) {
      const Prediction r = predict(p);
      EXPECT_TRUE(r.elastic);
      EXPECT_EQ(r.zeta0_star, 0.0);
      EXPECT_EQ(r.T1_over_T2, 1.0);
      EXPECT_EQ(r.kc_perp, 0.0);
      EXPECT_EQ(r.cooling_rate_per_cpp, 0.0);
      EXPECT_EQ(r.L_vortex_over_sigma12, std::numeric_limits<double>::infinity());
      EXPECT_EQ(r.L_vortex_over_sigma12_dimensional, std::numeric_limits<double>::infinity());
      EXPECT_REL(r.eta_star, eta, 1e-12);
      expect_no_nan(r);
    }
  }
}

TEST(EnskogElastic, UnequalElasticMixture) {
  const Prediction r = predict(MixtureParams::binary(0.2, 7.0, 2.5, 0.3, 1.0));
  EXPECT_TRUE(r.elastic);
  EXPECT_EQ(r.gamma[0], 1.0);
  EXPECT_EQ(r.gamma[1], 1.0);
  EXPECT_EQ(r.zeta0_star, 0.0);
  EXPECT_EQ(r.zeta_i_star.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(r.kc_perp, 0.0);
  EXPECT_GT(r.eta_star, 0.0);
  EXPECT_EQ(r.s_perp(0.3), -0.5 * r.eta_star * 0.09);
  expect_no_nan(r);
  // Only some pairs elastic: not elastic.
  EXPECT_FALSE(predict(MixtureParams::binary(0.2, 7.0, 2.5, 0.3, 1.0, 1.0, 0.9)).elastic);
}

// --- Dilute limit ------------------------------------------------------------------------------
/// Chapman-Cowling first approximation [eta]_1 of a binary hard-sphere mixture, written as in
/// Hirschfelder, Curtiss & Bird, "Molecular Theory of Gases and Liquids" (1954), Eqs. (8.2-22)-(8.2-24)
/// (equivalent to Chapman & Cowling, 3rd ed., section 9.84):
///   [eta]_1 = sum_i x_i h_i,  sum_j H_ij h_j = x_i,
///   H_ii = x_i^2/[eta_i]_1 + sum_{k != i} (2 x_i x_k/[eta_ik]_1) (m_i m_k/(m_i+m_k)^2) (5/(3 A*_ik) + m_k/m_i),
///   H_ij = -(2 x_i x_j/[eta_ij]_1) (m_i m_j/(m_i+m_j)^2) (5/(3 A*_ij) - 1),
///   [eta_ij]_1 = (5/8) kT / Omega^(2,2)_ij,  A*_ij = Omega^(2,2)_ij / (2 Omega^(1,1)_ij),
/// with the rigid-sphere omega integrals (Chapman & Cowling section 10.4)
///   Omega^(l,r)_ij = sqrt(kT/(2 pi mu_ij)) ((r+1)!/2) [1 - (1 + (-1)^l)/(2 (1 + l))] pi sigma_ij^2,
/// mu_ij = m_i m_j/(m_i + m_j). kT = 1.
double omega_hard_sphere(int l, int r, double mu, double sigma) {
  double fact = 1.0;
  for (int k = 2; k <= r + 1; ++k) fact *= k;
  const double sign = (l % 2 == 0) ? 1.0 : -1.0;
  return std::sqrt(1.0 / (2.0 * kPi * mu)) * 0.5 * fact * (1.0 - (1.0 + sign) / (2.0 * (1.0 + l))) * kPi * sigma *
         sigma;
}
double chapman_cowling_eta(double x1, double m1, double m2, double s1, double s2) {
  const double x[2] = {x1, 1.0 - x1}, m[2] = {m1, m2}, sg[2] = {s1, s2};
  double etaij[2][2], Astar[2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double mu = m[i] * m[j] / (m[i] + m[j]);
      const double sij = 0.5 * (sg[i] + sg[j]);
      const double o22 = omega_hard_sphere(2, 2, mu, sij), o11 = omega_hard_sphere(1, 1, mu, sij);
      etaij[i][j] = 5.0 / 8.0 / o22;
      Astar[i][j] = o22 / (2.0 * o11);
    }
  Eigen::Matrix2d H;
  for (int i = 0; i < 2; ++i) {
    const int k = 1 - i;
    const double mm = m[i] * m[k] / ((m[i] + m[k]) * (m[i] + m[k]));
    H(i, i) = x[i] * x[i] / etaij[i][i] + 2.0 * x[i] * x[k] / etaij[i][k] * mm * (5.0 / (3.0 * Astar[i][k]) + m[k] / m[i]);
    H(i, k) = -2.0 * x[i] * x[k] / etaij[i][k] * mm * (5.0 / (3.0 * Astar[i][k]) - 1.0);
  }
  const Eigen::Vector2d xv(x[0], x[1]);
  const Eigen::Vector2d h = H.partialPivLu().solve(xv);
  return xv.dot(h);
}

/// Dimensional shear viscosity (binary shorthand units m_2 = sigma_2 = T = 1) from eta*.
double eta_dimensional(const Prediction& r, double x1, double m1, double s1) {
  const double mbar = 0.5 * (m1 + 1.0), sigma12 = 0.5 * (s1 + 1.0);
  const double vH = std::sqrt(1.0 / mbar);
  const double nuH = 16.0 * std::sqrt(kPi) / 5.0 * r.n * sigma12 * sigma12 * vH;
  const double rho = r.n * (x1 * m1 + (1.0 - x1));
  return r.eta_star * rho * vH * vH / nuH;
}

TEST(EnskogDilute, CollisionalPartsVanish) {
  // phi = 1e-9: collisional contributions are O(phi chi sigma^3 n) ~ 1e-9 (up to size-ratio factors ~ 10)
  // relative to the kinetic ones, so < 1e-7 leaves a margin of ~10 while catching any O(1) leak.
  for (double m1 : {0.1, 1.0, 4.0, 50.0})
    for (double s1 : {0.5, 1.0, 3.0})
      for (double a : {0.7, 0.9, 1.0}) {
        const Prediction r = predict(MixtureParams::binary(0.3, m1, s1, 1e-9, a));
        EXPECT_LT(r.eta_collisional_star / r.eta_kinetic_star, 1e-7);
        EXPECT_LT(r.kappa_star / r.eta_star, 1e-7);
        EXPECT_LT(std::abs(r.p_over_nT - 1.0), 1e-7);
        EXPECT_LT(std::abs(r.chi.maxCoeff() - 1.0), 1e-7);
        EXPECT_LT(std::abs(r.chi.minCoeff() - 1.0), 1e-7);
      }
}

TEST(EnskogDilute, ElasticBinaryMatchesChapmanCowling) {
  // phi = 1e-12 so that density corrections (O(10 phi)) are far below the 1e-10 tolerance; the two
  // first approximations (one Sonine term per species) are the same variational solution, so they must
  // agree to round-off.
  for (double x1 : {0.05, 0.3, 0.5, 0.8})
    for (double m1 : {0.01, 0.3, 1.0, 2.0, 10.0, 300.0})
      for (double s1 : {0.2, 0.7, 1.0, 1.5, 4.0}) {
        SCOPED_TRACE("x1=" + std::to_string(x1) + " m1=" + std::to_string(m1) + " s1=" + std::to_string(s1));
        const Prediction r = predict(MixtureParams::binary(x1, m1, s1, 1e-12, 1.0));
        EXPECT_REL(eta_dimensional(r, x1, m1, s1), chapman_cowling_eta(x1, m1, 1.0, s1, 1.0), 1e-10);
      }
}

// --- Key point of theory.md section 6 ------------------------------------------------------------
TEST(EnskogKeyPoint, TheoryTable) {
  // x1 = 0.1, m1/m2 = 4, sigma1/sigma2 = 1, phi = 0.2, alpha = 0.8. Each value to half a unit of its
  // last quoted digit.
  const Prediction r = predict(MixtureParams::binary(0.1, 4.0, 1.0, 0.2, 0.8));
  EXPECT_NEAR(r.chi(0, 0), 1.7578125, 1e-15);
  EXPECT_NEAR(r.chi(0, 1), 1.7578125, 1e-15);
  EXPECT_NEAR(r.T1_over_T2, 1.381513, 5e-7);
  EXPECT_NEAR(r.zeta0_star, 0.3850741, 5e-8);
  EXPECT_NEAR(r.eta_star, 2.536153, 5e-7);
  EXPECT_NEAR(r.eta_kinetic_star, 1.18949, 5e-6);
  EXPECT_NEAR(r.eta_collisional_star, 1.34666, 5e-6);
  EXPECT_NEAR(r.kappa_star, 1.316925, 5e-7);
  EXPECT_NEAR(r.kc_perp, 0.551061, 5e-7);
  EXPECT_NEAR(r.L_vortex_over_sigma12, 10.52578, 5e-6);
  EXPECT_NEAR(r.L_vortex_over_sigma12_dimensional, 10.52578, 5e-6);
  EXPECT_TRUE(r.hcs_converged);
  EXPECT_LE(r.hcs_iterations, 10);  // safeguarded Newton converges quadratically here
}

TEST(EnskogKeyPoint, BothLVortexRoutesAgree) {
  // 1e-12: the two routes differ only by the reduction to starred units (a few round-off operations).
  std::vector<MixtureParams> ps;
  for (double x1 : {0.1, 0.5, 0.9})
    for (double m1 : {0.1, 1.0, 4.0, 10.0})
      for (double s1 : {0.3, 1.0, 3.0})
        for (double a : {0.5, 0.8, 0.99}) ps.push_back(MixtureParams::binary(x1, m1, s1, 0.2, a));
  ps.push_back(MixtureParams::monodisperse(0.3, 0.6));
  ps.push_back(ternary({4.0, 1.0, 0.3}, {1.2, 1.0, 0.6}, {0.2, 0.5, 0.3}, 0.25, 0.75));
  for (const auto& p : ps) {
    const Prediction r = predict(p);
    EXPECT_REL(r.L_vortex_over_sigma12, r.L_vortex_over_sigma12_dimensional, 1e-12);
    // The lowest mode of a box of side L_vortex sits exactly at k_perp^c (reduced units), s_perp = 0 there.
    const double k = r.reduced_k(2.0 * kPi / r.L_vortex_over_sigma12);
    EXPECT_REL(k, r.kc_perp, 1e-12);
    EXPECT_NEAR(r.s_perp(k), 0.0, 1e-12 * r.zeta0_star);
  }
}

// --- Symmetries and units ------------------------------------------------------------------------
TEST(EnskogSymmetry, SwappingLabelsChangesNothing) {
  // 1e-12 relative: relabelling only permutes sums (round-off).
  struct Case {
    double x1, m1, s1, phi, a11, a22, a12;
  };
  for (const Case& c : {Case{0.1, 4.0, 1.0, 0.2, 0.8, 0.8, 0.8}, Case{0.3, 0.2, 2.5, 0.35, 0.6, 0.9, 0.75},
                        Case{0.7, 30.0, 0.4, 0.05, 0.95, 0.5, 0.7}, Case{0.5, 2.0, 3.0, 0.2, 1.0, 1.0, 0.7}}) {
    MixtureParams p = MixtureParams::binary(c.x1, c.m1, c.s1, c.phi, c.a11, c.a22, c.a12);
    MixtureParams q = p;
    q.mass = {p.mass[1], p.mass[0]};
    q.diameter = {p.diameter[1], p.diameter[0]};
    q.fraction = {p.fraction[1], p.fraction[0]};
    q.alpha << c.a22, c.a12, c.a12, c.a11;
    const Prediction a = predict(p), b = predict(q);
    for (auto [u, v] : {std::pair{a.zeta0_star, b.zeta0_star}, {a.eta_star, b.eta_star}, {a.eta_kinetic_star, b.eta_kinetic_star},
                        {a.eta_collisional_star, b.eta_collisional_star}, {a.kappa_star, b.kappa_star},
                        {a.p_over_nT, b.p_over_nT}, {a.kc_perp, b.kc_perp}, {a.L_vortex_over_sigma12, b.L_vortex_over_sigma12},
                        {a.n, b.n}, {a.n_sigma12_cubed, b.n_sigma12_cubed}, {a.xi2, b.xi2}, {a.cpp_rate_T1, b.cpp_rate_T1},
                        {a.cooling_rate_per_cpp, b.cooling_rate_per_cpp}, {a.T1_over_T2, 1.0 / b.T1_over_T2}})
      EXPECT_REL(u, v, 1e-12);
    for (int i = 0; i < 2; ++i) {
      EXPECT_REL(a.gamma[i], b.gamma[1 - i], 1e-12);
      EXPECT_REL(a.eta_k_i_star[i], b.eta_k_i_star[1 - i], 1e-12);
      for (int j = 0; j < 2; ++j) {
        EXPECT_REL(a.chi(i, j), b.chi(1 - i, 1 - j), 1e-12);
        EXPECT_REL(a.tau_star(i, j), b.tau_star(1 - i, 1 - j), 1e-12);
        EXPECT_REL(a.collision_rate_T1(i, j), b.collision_rate_T1(1 - i, 1 - j), 1e-12);
      }
    }
  }
}

TEST(EnskogSymmetry, OutputsDoNotDependOnUnits) {
  // Masses x 3.7, diameters x 0.013: starred outputs identical to 1e-13 (only the rounding of m_i/mbar
  // and sigma_i/sigma_ref differs); absolute outputs scale as their dimensions say.
  const double fm = 3.7, fs = 0.013;
  std::vector<MixtureParams> ps = {MixtureParams::binary(0.1, 10.0, 1.0, 0.2, 0.7),
                                   MixtureParams::binary(0.4, 0.3, 2.2, 0.3, 0.6, 0.9, 0.8),
                                   MixtureParams::monodisperse(0.15, 0.85),
                                   ternary({4.0, 1.0, 0.3}, {1.2, 1.0, 0.6}, {0.2, 0.5, 0.3}, 0.25, 0.75)};
  for (const auto& p : ps) {
    MixtureParams q = p;
    for (auto& m : q.mass) m *= fm;
    for (auto& d : q.diameter) d *= fs;
    const Prediction a = predict(p), b = predict(q);
    for (auto [u, v] : {std::pair{a.zeta0_star, b.zeta0_star}, {a.eta_star, b.eta_star}, {a.kappa_star, b.kappa_star},
                        {a.p_over_nT, b.p_over_nT}, {a.kc_perp, b.kc_perp}, {a.L_vortex_over_sigma12, b.L_vortex_over_sigma12},
                        {a.L_vortex_over_sigma12_dimensional, b.L_vortex_over_sigma12_dimensional},
                        {a.T1_over_T2, b.T1_over_T2}, {a.n_sigma12_cubed, b.n_sigma12_cubed},
                        {a.cooling_rate_per_cpp, b.cooling_rate_per_cpp}, {a.eta_kinetic_star, b.eta_kinetic_star}})
      EXPECT_REL(u, v, 1e-13);
    EXPECT_REL(a.n, b.n * fs * fs * fs, 1e-13);
    EXPECT_REL(a.xi2, b.xi2 * fs, 1e-13);
    // nu ~ n sigma^2 sqrt(T/m) ~ 1/(sigma sqrt(m)) at fixed T.
    EXPECT_REL(a.cpp_rate_T1, b.cpp_rate_T1 * fs * std::sqrt(fm), 1e-13);
    for (int i = 0; i < a.s; ++i) {
      EXPECT_REL(a.gamma[i], b.gamma[i], 1e-13);
      for (int j = 0; j < a.s; ++j) EXPECT_REL(a.tau_star(i, j), b.tau_star(i, j), 1e-13);
    }
  }
}

// --- Independent GHD (theta-form) formulas, theory.md sections 3 and 4 ---------------------------
TEST(EnskogFormulas, ThetaFormOfGhdAgrees) {
  // The theta-form (GD02/GHD II notation) of zeta_i, tau_ij and kappa is an independent transcription of
  // the same expressions; theory.md states they agree to 1e-15. Tolerance 1e-12 (round-off, margin 1e3).
  struct Case {
    double x1, m1, s1, phi, a11, a22, a12;
  };
  for (const Case& c : {Case{0.1, 4.0, 1.0, 0.2, 0.8, 0.8, 0.8}, Case{0.3, 0.2, 2.5, 0.35, 0.6, 0.9, 0.75},
                        Case{0.7, 30.0, 0.4, 0.05, 0.95, 0.5, 0.7}, Case{0.1, 10.0, 1.0, 0.1, 0.7, 0.7, 0.7}}) {
    const MixtureParams p = MixtureParams::binary(c.x1, c.m1, c.s1, c.phi, c.a11, c.a22, c.a12);
    const Prediction r = predict(p);
    const double m[2] = {c.m1, 1.0}, sg[2] = {c.s1, 1.0}, x[2] = {c.x1, 1.0 - c.x1};
    const double al[2][2] = {{c.a11, c.a12}, {c.a12, c.a22}};
    const double mbar = 0.5 * (m[0] + m[1]);
    const double n = 6.0 * c.phi / (kPi * (x[0] * std::pow(sg[0], 3) + x[1] * std::pow(sg[1], 3)));
    const double ni[2] = {x[0] * n, x[1] * n};
    // BMCSL, xi_2 = phi M_2/M_3.
    const double M2 = x[0] * sg[0] * sg[0] + x[1] * sg[1] * sg[1], M3 = x[0] * std::pow(sg[0], 3) + x[1] * std::pow(sg[1], 3);
    const double xi2 = c.phi * M2 / M3;
    double chi[2][2], sij[2][2], mu[2][2];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        sij[i][j] = 0.5 * (sg[i] + sg[j]);
        mu[i][j] = m[i] / (m[i] + m[j]);
        const double R = sg[i] * sg[j] / sij[i][j];
        chi[i][j] = 1.0 / (1.0 - c.phi) + 1.5 * xi2 * R / std::pow(1.0 - c.phi, 2) + 0.5 * xi2 * xi2 * R * R / std::pow(1.0 - c.phi, 3);
        EXPECT_REL(r.chi(i, j), chi[i][j], 1e-14);
      }
    EXPECT_REL(chi_bmcsl(p)(0, 1), chi[0][1], 1e-14);
    EXPECT_REL(r.xi2, kPi / 6.0 * (ni[0] * sg[0] * sg[0] + ni[1] * sg[1] * sg[1]), 1e-14);
    // T = 1: theta_i = m_i T/(mbar T_i), v_0 = sqrt(2 T/mbar).
    const double th[2] = {m[0] / (mbar * r.gamma[0]), m[1] / (mbar * r.gamma[1])};
    const double v0 = std::sqrt(2.0 / mbar);
    const double nuH = 16.0 * std::sqrt(kPi) / 5.0 * n * std::pow(0.5 * (sg[0] + sg[1]), 2) * std::sqrt(1.0 / mbar);
    double zeta[2] = {0, 0}, tau[2][2], kappa = 0.0;
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) {
        const double q = (th[i] + th[j]) / (th[i] * th[j]);
        zeta[i] += 8.0 * std::sqrt(kPi) / 3.0 * v0 * ni[j] * chi[i][j] * sij[i][j] * sij[i][j] * mu[j][i] * (1.0 + al[i][j]) *
                   std::sqrt(q) * (1.0 - 0.5 * mu[j][i] * (1.0 + al[i][j]) * (1.0 + th[i] / th[j]));
        kappa += 2.0 * std::sqrt(kPi) / 9.0 * v0 * mu[i][j] * m[j] * ni[i] * ni[j] * std::pow(sij[i][j], 4) * chi[i][j] *
                 (1.0 + al[i][j]) * std::sqrt(q);
      }
      const int j = 1 - i;
      const double bij = mu[i][j] * th[j] - mu[j][i] * th[i];
      const double S = th[i] + th[j];
      tau[i][i] = 4.0 * std::sqrt(kPi) / 15.0 * v0 *
                  (ni[i] * sg[i] * sg[i] * chi[i][i] / std::sqrt(2.0 * th[i]) * (9.0 - 3.0 * al[i][i]) * (1.0 + al[i][i]) +
                   2.0 * ni[j] * chi[i][j] * sij[i][j] * sij[i][j] * mu[j][i] * (1.0 + al[i][j]) * std::pow(th[i], 1.5) /
                       std::sqrt(th[j]) *
                       (6.0 * bij / (th[i] * th[i] * std::sqrt(S)) + 1.5 * mu[j][i] * (3.0 - al[i][j]) * std::sqrt(S) / (th[i] * th[i]) +
                        5.0 / (th[i] * std::sqrt(S))));
      // tau_ij (i != j) uses the same beta_ij = mu_ij theta_j - mu_ji theta_i.
      tau[i][j] = 8.0 * std::sqrt(kPi) / 15.0 * v0 * ni[i] * chi[i][j] * sij[i][j] * sij[i][j] * mu[i][j] * (1.0 + al[i][j]) *
                  std::pow(th[j], 1.5) / std::sqrt(th[i]) *
                  (6.0 * bij / (th[j] * th[j] * std::sqrt(S)) + 1.5 * mu[j][i] * (3.0 - al[i][j]) * std::sqrt(S) / (th[j] * th[j]) -
                   5.0 / (th[j] * std::sqrt(S)));
    }
    const double rho = ni[0] * m[0] + ni[1] * m[1];
    for (int i = 0; i < 2; ++i) {
      EXPECT_REL(r.zeta_i_star[i], zeta[i] / nuH, 1e-12);
      for (int j = 0; j < 2; ++j) EXPECT_REL(r.tau_star(i, j), tau[i][j] / nuH, 1e-12);
    }
    // kappa* = nu_H kappa / (rho v_H^2), v_H^2 = T/mbar = 1/mbar here.
    EXPECT_REL(r.kappa_star, kappa * nuH * mbar / rho, 1e-12);
    // zeta^(0) = sum_i x_i gamma_i zeta_i (theory.md section 3 check).
    EXPECT_REL(r.zeta0_star, x[0] * r.gamma[0] * r.zeta_i_star[0] + x[1] * r.gamma[1] * r.zeta_i_star[1], 1e-12);
    EXPECT_REL(x[0] * r.gamma[0] + x[1] * r.gamma[1], 1.0, 1e-15);
    // Collision rates: nu_ij = n_j chi_ij sigma_ij^2 sqrt(8 pi (T_i/m_i + T_j/m_j)), also via the free function.
    const Eigen::MatrixXd nu = collision_rates(p, r.gamma);
    double cpp = 0.0;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        const double v = ni[j] * chi[i][j] * sij[i][j] * sij[i][j] * std::sqrt(8.0 * kPi * (r.gamma[i] / m[i] + r.gamma[j] / m[j]));
        EXPECT_REL(r.collision_rate_T1(i, j), v, 1e-13);
        EXPECT_REL(nu(i, j), v, 1e-13);
        cpp += x[i] * v;
      }
    EXPECT_REL(r.cpp_rate_T1, cpp, 1e-13);
    EXPECT_REL(r.cooling_rate_per_cpp, r.zeta0_star * nuH / cpp, 1e-12);
  }
}

// --- HCS root ----------------------------------------------------------------------------------
TEST(EnskogHcs, HardPointOfFigure2) {
  // x1 = 0.1, m1/m2 = 10, alpha = 0.7: plain Newton from equipartition fails there (theory.md section 3).
  for (double phi : {0.1, 0.2}) {
    const MixtureParams p = MixtureParams::binary(0.1, 10.0, 1.0, phi, 0.7);
    const Prediction r = predict(p);
    EXPECT_TRUE(r.hcs_converged);
    EXPECT_GT(r.gamma[0], 0.0);
    EXPECT_GT(r.gamma[1], 0.0);
    EXPECT_GT(r.T1_over_T2, 1.0);  // the heavy species is hotter
    EXPECT_LT(r.hcs_residual, 1e-12);
    // Independent check of the residual through the public cooling_rates().
    const Eigen::VectorXd z = cooling_rates(p, r.gamma);
    EXPECT_LT(std::abs(z[0] - z[1]) / std::abs(z[0]), 1e-12);
    // With equal sizes chi_ij are all equal and cancel from the HCS condition: T1/T2 is phi-independent.
    EXPECT_REL(r.T1_over_T2, predict(MixtureParams::binary(0.1, 10.0, 1.0, 0.3, 0.7)).T1_over_T2, 1e-12);
    expect_no_nan(r);
  }
}

// A heavy, point-like species (m1/m2 up to 1e100, sigma1/sigma2 down to 1e-100, the ends of the
// allowed ranges, up to phi = 0.6399): the light species' cooling and the heating by the heavy one
// cancel to ~m2/m1 of either, so zeta^(0) lies orders below the terms of each zeta_i. The root is
// checked as above (zeta_1 - zeta_2 changes sign across T1 (1 -+ 1e-10)), and the residual, taken
// relative to the gross rates (Prediction::hcs_residual), stays at round-off (before 2026-12-22 it
// was taken relative to zeta^(0) alone and read 0.22 at m1/m2 = 1e12 and 1e88 at 1e100 for roots
// found to round-off). T1/T2 / (m1/m2) reaches its large-ratio limit: equal at 1e50 and 1e100.
TEST(EnskogHcs, HeavyPointLikeSpeciesConvergesWithARoundOffResidual) {
  for (double mr : {1e12, 1e50, 1e100})
    for (double sr : {1e-100, 1e-5})
      for (double phi : {0.2, 0.6399}) {
        const MixtureParams p = MixtureParams::binary(0.5, mr, sr, phi, 0.8);
        const Prediction r = predict(p);
        ASSERT_TRUE(r.hcs_converged) << mr << " " << sr << " " << phi;
        EXPECT_LT(r.hcs_residual, 1e-10) << mr << " " << sr << " " << phi;
        Eigen::VectorXd Tm = r.gamma, Tp = r.gamma;
        Tm[0] *= 1.0 - 1e-10;
        Tp[0] *= 1.0 + 1e-10;
        const Eigen::VectorXd zm = cooling_rates(p, Tm), zp = cooling_rates(p, Tp);
        EXPECT_LE(zm[0] - zm[1], 0.0) << mr << " " << sr << " " << phi;
        EXPECT_GE(zp[0] - zp[1], 0.0) << mr << " " << sr << " " << phi;
        if (mr == 1e100) {
          const double limit = predict(MixtureParams::binary(0.5, 1e50, sr, phi, 0.8)).T1_over_T2 / 1e50;
          EXPECT_REL(r.T1_over_T2 / mr, limit, 1e-11);  // the root is located to 1e-14 in ln(T1/T2) (kRootTolerance); its sign change is checked at 1e-10 above
        }
        expect_no_nan(r);
      }
}

TEST(EnskogHcs, BracketingAlwaysConverges) {
  // Extreme grid. Convergence is checked independently of the solver's own diagnostics: zeta_1 - zeta_2
  // (public cooling_rates) must change sign across T1/T2 (1 -+ 1e-12), i.e. the root is located to 1e-12
  // relative (a residual threshold would be meaningless near alpha = 1, where zeta -> 0 and the residual
  // relative to zeta is set by the conditioning, not by the solver).
  int points = 0;
  for (double lm = -3.0; lm <= 3.0001; lm += 0.5)
    for (double sr : {0.2, 0.5, 1.0, 2.0, 5.0})
      for (double a : {0.05, 0.3, 0.7, 0.95, 0.999999, 1.0})
        for (double phi : {0.001, 0.1, 0.3, 0.6})
          for (double x1 : {0.01, 0.5, 0.99}) {
            const MixtureParams p = MixtureParams::binary(x1, std::pow(10.0, lm), sr, phi, a);
            const Prediction r = predict(p);
            ++points;
            ASSERT_TRUE(r.hcs_converged);
            ASSERT_GT(r.gamma.minCoeff(), 0.0);
            ASSERT_TRUE(r.gamma.allFinite());
            EXPECT_REL(x1 * r.gamma[0] + (1.0 - x1) * r.gamma[1], 1.0, 1e-14);
            expect_no_nan(r);
            EXPECT_GT(r.L_vortex_over_sigma12, 0.0);
            if (r.elastic) continue;
            // Moderate dissipation: the residual itself is tiny too.
            if (a <= 0.95) {
              EXPECT_LT(r.hcs_residual, 1e-10);
            }
            Eigen::VectorXd Tm = r.gamma, Tp = r.gamma;
            Tm[0] *= 1.0 - 1e-12;
            Tp[0] *= 1.0 + 1e-12;
            const Eigen::VectorXd zm = cooling_rates(p, Tm), zp = cooling_rates(p, Tp);
            EXPECT_LE(zm[0] - zm[1], 0.0) << "lm=" << lm << " sr=" << sr << " a=" << a << " phi=" << phi << " x1=" << x1;
            EXPECT_GE(zp[0] - zp[1], 0.0) << "lm=" << lm << " sr=" << sr << " a=" << a << " phi=" << phi << " x1=" << x1;
          }
  EXPECT_EQ(points, 13 * 5 * 6 * 4 * 3);
}

TEST(EnskogHcs, FallbackStrategiesAgree) {
  // The s > 2 fallbacks (line-search Newton, pseudo-transient continuation) also solve binaries and
  // ternaries; they must land on the same root (1e-11: root located to ~1e-14 in ln T, amplified by
  // the conditioning at alpha = 0.95).
  std::vector<MixtureParams> ps = {MixtureParams::binary(0.1, 10.0, 1.0, 0.2, 0.7),
                                   MixtureParams::binary(0.01, 1e3, 5.0, 0.6, 0.05),
                                   MixtureParams::binary(0.99, 1e-3, 0.2, 0.001, 0.95),
                                   ternary({1.0, 1e3, 1e-2}, {1.0, 0.2, 0.2}, {0.01, 0.01, 0.98}, 0.001, 0.999),
                                   ternary({1.0, 1e-3, 1e3}, {1.0, 5.0, 0.2}, {0.98, 0.01, 0.01}, 0.3, 0.05),
                                   ternary({4.0, 1.0, 0.3}, {1.2, 1.0, 0.6}, {0.2, 0.5, 0.3}, 0.25, 0.75)};
  for (const auto& p : ps) {
    const Eigen::VectorXd g0 = hcs_temperature_ratios(p);
    for (HcsStrategy st : {HcsStrategy::LineSearchNewton, HcsStrategy::Continuation}) {
      int it = 0;
      bool conv = false;
      const Eigen::VectorXd g = hcs_temperature_ratios(p, st, &it, &conv);
      EXPECT_TRUE(conv);
      EXPECT_GT(it, 0);
      for (int i = 0; i < g.size(); ++i) EXPECT_REL(g[i], g0[i], 1e-11);
    }
  }
}

TEST(EnskogHcs, TernaryExtremeGridConverges) {
  // s = 3 damped Newton (+ fallbacks) on extreme ternaries: converged, positive, normalised, no NaN.
  for (double l2 : {-3.0, 0.0, 3.0})
    for (double l3 : {-3.0, 1.0, 3.0})
      for (double s3 : {0.2, 5.0})
        for (double a : {0.05, 0.7, 0.999})
          for (double phi : {0.001, 0.3, 0.6})
            for (int xc = 0; xc < 3; ++xc) {
              const std::vector<double> x = xc == 0 ? std::vector<double>{1.0 / 3, 1.0 / 3, 1.0 / 3}
                                            : xc == 1 ? std::vector<double>{0.98, 0.01, 0.01}
                                                      : std::vector<double>{0.01, 0.01, 0.98};
              MixtureParams p = ternary({1.0, std::pow(10.0, l2), std::pow(10.0, l3)}, {1.0, 0.5, s3}, x, phi, a);
              const Prediction r = predict(p);
              ASSERT_TRUE(r.hcs_converged);
              EXPECT_GT(r.gamma.minCoeff(), 0.0);
              EXPECT_REL(p.fraction[0] * r.gamma[0] + p.fraction[1] * r.gamma[1] + p.fraction[2] * r.gamma[2], 1.0, 1e-14);
              if (a <= 0.7) {
                EXPECT_LT(r.hcs_residual, 1e-10);
              }
              EXPECT_LE(r.hcs_iterations, 30);
              expect_no_nan(r);
            }
}

// --- s = 3 with two identical species ----------------------------------------------------------
TEST(EnskogTernary, TwoIdenticalSpeciesReproduceBinary) {
  // Splitting a species into two identical halves must not change the physics. Starred quantities scale
  // as sqrt(mbar) (mbar = arithmetic mean of the listed masses differs between s = 2 and s = 3), so they
  // are compared after that rescaling; L_vortex, gamma, kc, p/(nT) are compared directly. 1e-10: the HCS
  // is solved by different algorithms (bracketed Newton for s = 2, s-dimensional Newton for s = 3).
  struct Case {
    double x1, m1, s1, phi, a;
  };
  for (const Case& c : {Case{0.1, 4.0, 1.0, 0.2, 0.8}, Case{0.1, 10.0, 1.0, 0.1, 0.7}, Case{0.5, 2.0, 3.0, 0.2, 0.7},
                        Case{0.3, 0.2, 0.5, 0.4, 0.9}}) {
    const MixtureParams pb = MixtureParams::binary(c.x1, c.m1, c.s1, c.phi, c.a);
    const Prediction b = predict(pb);
    const double x2 = 1.0 - c.x1;
    // (A, B, B') and (A, B, A'): species 3 identical to species 2, or to species 1.
    for (int twin : {1, 0}) {
      MixtureParams pt;
      if (twin == 1)
        pt = ternary({c.m1, 1.0, 1.0}, {c.s1, 1.0, 1.0}, {c.x1, 0.4 * x2, 0.6 * x2}, c.phi, c.a);
      else
        pt = ternary({c.m1, 1.0, c.m1}, {c.s1, 1.0, c.s1}, {0.25 * c.x1, x2, 0.75 * c.x1}, c.phi, c.a);
      const Prediction t = predict(pt);
      SCOPED_TRACE("twin=" + std::to_string(twin) + " m1=" + std::to_string(c.m1));
      const double mb = 0.5 * (c.m1 + 1.0), mt = (pt.mass[0] + pt.mass[1] + pt.mass[2]) / 3.0;
      const double f = std::sqrt(mb / mt);
      EXPECT_REL(t.gamma[0], b.gamma[0], 1e-10);
      EXPECT_REL(t.gamma[1], b.gamma[1], 1e-10);
      EXPECT_REL(t.gamma[2], b.gamma[twin], 1e-10);
      EXPECT_REL(t.T1_over_T2, b.T1_over_T2, 1e-10);
      EXPECT_REL(t.L_vortex_over_sigma12, b.L_vortex_over_sigma12, 1e-10);
      EXPECT_REL(t.kc_perp, b.kc_perp, 1e-10);
      EXPECT_REL(t.p_over_nT, b.p_over_nT, 1e-10);
      EXPECT_REL(t.cooling_rate_per_cpp, b.cooling_rate_per_cpp, 1e-10);
      EXPECT_REL(t.n_sigma12_cubed, b.n_sigma12_cubed, 1e-12);
      EXPECT_REL(t.zeta0_star * f, b.zeta0_star, 1e-10);
      EXPECT_REL(t.eta_star * f, b.eta_star, 1e-10);
      EXPECT_REL(t.eta_kinetic_star * f, b.eta_kinetic_star, 1e-10);
      EXPECT_REL(t.kappa_star * f, b.kappa_star, 1e-10);
      EXPECT_REL((t.eta_k_i_star[twin] + t.eta_k_i_star[2]) * f, b.eta_k_i_star[twin], 1e-10);
      EXPECT_LT(t.hcs_residual, 1e-12);
      EXPECT_REL(t.L_vortex_over_sigma12_dimensional, t.L_vortex_over_sigma12, 1e-12);
    }
  }
}

// --- The paper's qualitative statements ----------------------------------------------------------
TEST(EnskogPaper, Figure2aCurvesCrossBetweenMassRatio9And10) {
  // Fig. 2a: x1 = 0.1, sigma1/sigma2 = 1, phi = 0.1. The alpha = 0.7 and alpha = 0.8 curves of
  // L_vortex/sigma12 versus m1/m2 cross between 9 and 10.
  auto L = [](double m, double a) { return predict(MixtureParams::binary(0.1, m, 1.0, 0.1, a)).L_vortex_over_sigma12; };
  EXPECT_LT(L(9.0, 0.7) - L(9.0, 0.8), 0.0);
  EXPECT_GT(L(10.0, 0.7) - L(10.0, 0.8), 0.0);
  // ... and they approach each other as m1/m2 grows ("begin to converge for large mass ratios").
  EXPECT_LT(std::abs(L(8.0, 0.7) - L(8.0, 0.8)), std::abs(L(4.0, 0.7) - L(4.0, 0.8)));
}

TEST(EnskogPaper, Figure3aLVortexRisesWithSizeRatio) {
  // Fig. 3a: x1 = 0.5, m1/m2 = 2, phi = 0.2, sigma1/sigma2 from 1 to 3.
  for (double a : {0.9, 0.8, 0.7}) {
    double prev = 0.0;
    for (double sr = 1.0; sr <= 3.0 + 1e-9; sr += 0.1) {
      const double L = predict(MixtureParams::binary(0.5, 2.0, sr, 0.2, a)).L_vortex_over_sigma12;
      EXPECT_GT(L, prev) << "alpha=" << a << " sigma1/sigma2=" << sr;
      prev = L;
    }
  }
}

// --- Validation ------------------------------------------------------------------------------------
void expect_throw_naming(const MixtureParams& p, const std::string& field) {
  try {
    (void)predict(p);
    ADD_FAILURE() << "no exception for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(EnskogValidation, EachPathThrowsNamingTheField) {
  const MixtureParams ok = MixtureParams::binary(0.3, 2.0, 1.5, 0.2, 0.8);
  EXPECT_NO_THROW((void)predict(ok));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (double phi : {0.0, -0.1, 0.64, 0.7, nan}) {
    MixtureParams p = ok;
    p.phi = phi;
    expect_throw_naming(p, "phi");
  }
  for (double a : {0.0, -0.5, 1.0000001, nan}) {
    MixtureParams p = ok;
    p.alpha(1, 1) = a;
    expect_throw_naming(p, "alpha(1,1)");
  }
  {
    MixtureParams p = ok;
    p.alpha(0, 1) = 0.7;  // alpha(1,0) stays 0.8
    expect_throw_naming(p, "symmetric");
    expect_throw_naming(p, "alpha(0,1)");
  }
  for (double m : {0.0, -1.0, nan, std::numeric_limits<double>::infinity()}) {
    MixtureParams p = ok;
    p.mass[1] = m;
    expect_throw_naming(p, "mass[1]");
  }
  for (double d : {0.0, -1.0, nan}) {
    MixtureParams p = ok;
    p.diameter[0] = d;
    expect_throw_naming(p, "diameter[0]");
  }
  {
    MixtureParams p = ok;
    p.fraction = {1.2, -0.2};
    expect_throw_naming(p, "fraction[0]");
    p.fraction = {0.0, 1.0};
    expect_throw_naming(p, "fraction[0]");
    p.fraction = {0.3, 0.6};
    expect_throw_naming(p, "fraction (sum)");
  }
  {
    MixtureParams p = ok;
    p.diameter = {1.0};
    expect_throw_naming(p, "diameter");
    p = ok;
    p.fraction = {1.0};
    expect_throw_naming(p, "fraction");
    p = ok;
    p.alpha = Eigen::MatrixXd::Constant(3, 3, 0.8);
    expect_throw_naming(p, "alpha");
    p = ok;
    p.mass.clear();
    expect_throw_naming(p, "mass");
  }
  {
    MixtureParams p = MixtureParams::monodisperse(0.2, 0.8);
    p.fraction = {0.5};
    expect_throw_naming(p, "fraction[0]");
  }
  // Binary shorthand: x1 and the ratios are checked at construction.
  for (double x1 : {0.0, 1.0, -0.1, 1.5, nan}) {
    try {
      (void)MixtureParams::binary(x1, 2.0, 1.0, 0.2, 0.8);
      ADD_FAILURE() << "no exception for x1 = " << x1;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("x1"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW((void)MixtureParams::binary(0.5, -2.0, 1.0, 0.2, 0.8), std::invalid_argument);
  EXPECT_THROW((void)MixtureParams::binary(0.5, 2.0, 0.0, 0.2, 0.8), std::invalid_argument);
  // Messages name the value and the allowed range too.
  try {
    MixtureParams p = ok;
    p.phi = 0.7;
    (void)predict(p);
    ADD_FAILURE() << "no exception for phi = 0.7";
  } catch (const std::invalid_argument& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("0.7"), std::string::npos) << w;
    EXPECT_NE(w.find("[1e-100, 0.64)"), std::string::npos) << w;
  }
  // The free functions validate too.
  MixtureParams bad = ok;
  bad.phi = 0.0;
  EXPECT_THROW((void)chi_bmcsl(bad), std::invalid_argument);
  EXPECT_THROW((void)cooling_rates(bad, Eigen::Vector2d(1.0, 1.0)), std::invalid_argument);
  EXPECT_THROW((void)cooling_rates(ok, Eigen::Vector2d(1.0, -1.0)), std::invalid_argument);
  EXPECT_THROW((void)collision_rates(ok, Eigen::Vector3d(1.0, 1.0, 1.0)), std::invalid_argument);
}

}  // namespace
