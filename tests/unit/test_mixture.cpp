// Derived mixture quantities against values computed by hand (shown in each comment).
#include <gtest/gtest.h>

#include <cmath>

#include "granmix/core/error.hpp"
#include "granmix/core/mixture.hpp"
#include "granmix/core/rng.hpp"

using granmix::core::InputError;
using granmix::core::Mixture;

namespace {
constexpr double kPi = 3.14159265358979323846;
// Closed-form arithmetic only: agreement to a few ulps is expected, 1e-14 relative leaves margin.
constexpr double kTight = 1e-14;
}  // namespace

TEST(Mixture, NumberDensityForSizeRatio3) {
  // x1 = 0.5, sigma1 = 3, sigma2 = 1, phi = 0.2:
  // sum x_i sigma_i^3 = 0.5*27 + 0.5*1 = 14, n = 6*0.2/(14 pi) = 1.2/(14 pi) = 0.0272837045
  const Mixture m = Mixture::binary(0.5, 2.0, 3.0, 0.2, 0.9, 0.9, 0.9);
  const double n = 1.2 / (14.0 * kPi);
  EXPECT_NEAR(m.number_density(), n, kTight * n);
  EXPECT_NEAR(m.number_density(0), 0.5 * n, kTight * n);
  EXPECT_NEAR(n, 0.0272837045, 1e-10);  // the hand value itself (1.2 / 43.9822972)
  // sigma_ij: sigma11 = 3, sigma22 = 1, sigma12 = (3+1)/2 = 2
  EXPECT_DOUBLE_EQ(m.sigma_ij(0, 0), 3.0);
  EXPECT_DOUBLE_EQ(m.sigma_ij(1, 1), 1.0);
  EXPECT_DOUBLE_EQ(m.sigma_ij(0, 1), 2.0);
  EXPECT_DOUBLE_EQ(m.sigma_ref(), 2.0);
  // n sigma12^3 = 8 n = 0.2182696 (not 6 phi / pi = 0.381972)
  EXPECT_NEAR(m.n_sigma_ref3(), 8.0 * n, kTight * 8.0 * n);
  // reduced mass m1 m2/(m1+m2) = 2/3; mu_12 = m1/(m1+m2) = 2/3, mu_21 = 1/3; mbar = 1.5
  EXPECT_NEAR(m.reduced_mass(0, 1), 2.0 / 3.0, kTight);
  EXPECT_NEAR(m.mu_ij(0, 1), 2.0 / 3.0, kTight);
  EXPECT_NEAR(m.mu_ij(1, 0), 1.0 / 3.0, kTight);
  EXPECT_DOUBLE_EQ(m.mbar(), 1.5);
}

TEST(Mixture, MonodisperseDensity) {
  // n sigma^3 = 6 phi / pi for one species.
  const Mixture m = Mixture::monodisperse(0.2, 0.8);
  EXPECT_NEAR(m.number_density(), 1.2 / kPi, kTight);
  EXPECT_DOUBLE_EQ(m.sigma_ref(), 1.0);
}

TEST(Mixture, BoxForSide) {
  // Size ratio 3 as above, L/sigma12 = 10: L = 20, n L^3 = 8000 * 0.0272837 = 218.27 -> N = 218,
  // N_1 = N_2 = 109; phi realised = (pi/6)(109*27 + 109*1)/8000 = 0.199750...
  const Mixture m = Mixture::binary(0.5, 2.0, 3.0, 0.2, 0.9, 0.9, 0.9);
  const auto b = granmix::core::box_for_side(m, 10.0);
  EXPECT_DOUBLE_EQ(b.L, 20.0);
  EXPECT_EQ(b.N, 218);
  EXPECT_EQ(b.N_i[0], 109);
  EXPECT_EQ(b.N_i[1], 109);
  EXPECT_NEAR(b.phi_realised, kPi / 6.0 * 109.0 * 28.0 / 8000.0, kTight);
  EXPECT_NEAR(b.L_over_sigma_ref, 10.0, kTight);
}

TEST(Mixture, BoxForCountLargestRemainder) {
  // x1 = 0.1, N = 1005: exact 100.5 / 904.5; remainders tie at 0.5 -> the first species gets it
  // (stable order), so N_1 = 101, N_2 = 904. L = (N/n)^(1/3).
  const Mixture m = Mixture::binary(0.1, 4.0, 1.0, 0.2, 0.8, 0.8, 0.8);
  const auto b = granmix::core::box_for_count(m, 1005);
  EXPECT_EQ(b.N_i[0] + b.N_i[1], 1005);
  EXPECT_EQ(b.N_i[0], 101);
  const double L = std::cbrt(1005.0 / (1.2 / kPi));
  EXPECT_NEAR(b.L, L, kTight * L);
}

// A species that rounds to no particle is refused, naming it and the smallest box.N that holds
// one (x1 = 1e-4 at N = 200 went on to the theory of the realised composition and ended in
// "internal error: enskog: fraction[0] = 0"); at that N it gets exactly one.
TEST(Mixture, BoxWithoutASpeciesIsRefused) {
  const Mixture m = Mixture::binary(1e-4, 4.0, 1.0, 0.2, 0.8, 0.8, 0.8);
  try {
    granmix::core::box_for_count(m, 200);
    ADD_FAILURE() << "a box without species 1 accepted";
  } catch (const granmix::core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("species 1 (fraction 0.0001"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("from 10000 particles every box gives it one"), std::string::npos) << e.what();
  }
  EXPECT_THROW(granmix::core::box_for_side(m, 5.0), granmix::core::InputError);
  EXPECT_EQ(granmix::core::box_for_count(m, 10000).N_i[0], 1);
}

TEST(Mixture, ValidationNamesTheField) {
  auto msg = [](auto f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(msg([] { Mixture::binary(0.5, 1, 1, 0.7, 0.9, 0.9, 0.9); }).find("mixture.phi = 0.7"), std::string::npos);
  EXPECT_NE(msg([] { Mixture::binary(0.5, 1, 1, 0.0, 0.9, 0.9, 0.9); }).find("[1e-100, 0.64)"), std::string::npos);
  EXPECT_EQ(msg([] { Mixture::binary(0.5, 1, 1, 1e-100, 0.9, 0.9, 0.9); }), "no error");
  // numeric range of masses and sizes (core::kScaleMax: the theory's T1/T2 was wrong by 1e100 at
  // m1/m2 = 1e308); 1e100 itself is accepted
  EXPECT_NE(msg([] { Mixture::binary(0.5, 1e308, 1, 0.2, 0.9, 0.9, 0.9); }).find("mixture.mass_ratio = 1e+308 is outside the allowed range [1e-100, 1e100]"),
            std::string::npos);
  EXPECT_NE(msg([] { Mixture::binary(0.5, 1, 1e-101, 0.2, 0.9, 0.9, 0.9); }).find("mixture.size_ratio"), std::string::npos);
  EXPECT_EQ(msg([] { Mixture::binary(0.5, 1e100, 1e-100, 0.2, 0.9, 0.9, 0.9); }), "no error");
  EXPECT_NE(msg([] { Mixture::binary(1.5, 1, 1, 0.2, 0.9, 0.9, 0.9); }).find("mixture.x1"), std::string::npos);
  // x1 so small that 1 - x1 rounds to 1 named mixture.x1, not the theory's "fraction[1] = 1"
  EXPECT_NE(msg([] { Mixture::binary(1e-300, 1, 1, 0.2, 0.9, 0.9, 0.9); }).find("mixture.x1 = 1e-300 is outside"),
            std::string::npos);
  EXPECT_EQ(msg([] { Mixture::binary(6e-17, 1, 1, 0.2, 0.9, 0.9, 0.9); }), "no error");
  EXPECT_NE(msg([] {
              Mixture m = Mixture::binary(0.5, 1, 1, 0.2, 0.9, 0.9, 0.9);
              m.fraction = {1e-300, 1.0};
              m.validate();
            }).find("mixture.fractions[1] = 1 is outside the allowed range (0, 1) when there are other species"),
            std::string::npos);
  EXPECT_NE(msg([] { Mixture::binary(0.5, -1, 1, 0.2, 0.9, 0.9, 0.9); }).find("mixture.mass_ratio"), std::string::npos);
  EXPECT_NE(msg([] { Mixture::binary(0.5, 1, 0, 0.2, 0.9, 0.9, 0.9); }).find("mixture.size_ratio"), std::string::npos);
  EXPECT_NE(msg([] { Mixture::binary(0.5, 1, 1, 0.2, 1.1, 0.9, 0.9); }).find("mixture.alpha11 = 1.1"), std::string::npos);
  EXPECT_NE(msg([] { Mixture::binary(0.5, 1, 1, 0.2, 0.9, 0.9, 0.0); }).find("(0, 1]"), std::string::npos);
  EXPECT_NE(msg([] { granmix::core::box_for_side(Mixture::monodisperse(0.01, 0.9), 1.0); }).find("at least 2"),
            std::string::npos);
  Mixture m = Mixture::monodisperse(0.1, 0.9);
  m.mass = {1.0, 1.0};
  m.diameter = {1.0, 1.0};
  m.fraction = {0.5, 0.6};
  m.alpha = {0.9, 0.9, 0.9, 0.9};
  EXPECT_NE(msg([&] { m.validate(); }).find("sum to 1.1"), std::string::npos);
  m.fraction = {0.5, 0.5};
  m.alpha = {0.9, 0.8, 0.7, 0.9};
  EXPECT_NE(msg([&] { m.validate(); }).find("symmetric"), std::string::npos);
}

TEST(Rng, DeterministicAndUniform) {
  granmix::core::Rng a(7), b(7), c(8);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.next(), b.next());
  EXPECT_NE(a.next(), c.next());
  // Mean and variance of 1e5 normals: standard errors 1/sqrt(1e5) = 0.0032 and sqrt(2/1e5) = 0.0045;
  // 5 standard errors as the bound (a false alarm has probability ~1e-6).
  granmix::core::Rng r(123);
  double s = 0, s2 = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    s += x;
    s2 += x * x;
  }
  EXPECT_NEAR(s / n, 0.0, 5 * 0.0032);
  EXPECT_NEAR(s2 / n, 1.0, 5 * 0.0045);
}
