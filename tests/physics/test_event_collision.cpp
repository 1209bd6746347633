// Two-body hard-sphere mathematics (include/granmix/physics/hard_sphere.hpp) and the engine on
// two-body set-ups, against hand-computed outcomes.
// Tolerances: hand values are exact rationals; 1e-14 absolute allows a few ulps of O(1) numbers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "granmix/core/error.hpp"
#include "granmix/engine/event.hpp"
#include "granmix/physics/hard_sphere.hpp"

using granmix::physics::collide;
using granmix::physics::collision_delay;
using granmix::physics::kNever;

namespace {
constexpr double kTol = 1e-14;
}

TEST(HardSphere, HeadOnTime) {
  // gap 1 closed at relative speed 2
  EXPECT_NEAR(collision_delay(-2, 0, 0, 2, 0, 0, 1.0), 0.5, kTol);
}

TEST(HardSphere, GlancingTime) {
  // i at (-3, 0.6, 0) moving +x at 1, j at rest at the origin: (t - 3)^2 + 0.36 = 1 -> t = 2.2
  EXPECT_NEAR(collision_delay(-3, 0.6, 0, 1, 0, 0, 1.0), 2.2, kTol);
}

TEST(HardSphere, MissRecedeOverlap) {
  EXPECT_EQ(collision_delay(-3, 1.2, 0, 1, 0, 0, 1.0), kNever);        // impact parameter 1.2 > sigma: miss
  EXPECT_EQ(collision_delay(3, 0, 0, 1, 0, 0, 1.0), kNever);           // receding
  EXPECT_EQ(collision_delay(0.999, 0, 0, 1, 0, 0, 1.0), kNever);       // overlapping but receding
  EXPECT_EQ(collision_delay(-0.999999999, 0, 0, 1, 0, 0, 1.0), 0.0);   // overlapping and approaching: now
  EXPECT_EQ(collision_delay(-1.0, 0, 0, 1, 0, 0, 1.0), 0.0);           // exactly touching, approaching: now
}

TEST(HardSphere, StableRootForTinyGap) {
  // gap eps = 1e-12 closed at speed 1e3: dt = 1e-15. c = (1+eps)^2 - 1 carries a relative
  // round-off of ~1e-16/2e-12 = 5e-5, so 1e-3 relative is the attainable accuracy; the naive
  // (-b - sqrt(b^2 - ac))/a would lose all digits here (difference of two ~1e3 numbers).
  const double dt = collision_delay(-(1.0 + 1e-12), 0, 0, 1e3, 0, 0, 1.0);
  EXPECT_GT(dt, 0.0);
  EXPECT_NEAR(dt / 1e-15, 1.0, 1e-3);
}

TEST(HardSphere, BranchlessDelayIsBitwiseIdentical) {
  // The branch-free variant used in the engine's candidate loops must return exactly the same
  // double as collision_delay() (EXPECT_EQ, no tolerance), in every case: hit, miss, receding,
  // overlapping, exact contact, zero relative velocity, and random pairs.
  const double cases[][7] = {{-2, 0, 0, 2, 0, 0, 1},          {-3, 0.6, 0, 1, 0, 0, 1}, {-3, 1.2, 0, 1, 0, 0, 1},
                             {3, 0, 0, 1, 0, 0, 1},           {0.999, 0, 0, 1, 0, 0, 1}, {-0.999999999, 0, 0, 1, 0, 0, 1},
                             {-1, 0, 0, 1, 0, 0, 1},          {-2, 0, 0, 0, 0, 0, 1},   {-3, 1, 0, 1, 0, 0, 1},
                             {-(1 + 1e-12), 0, 0, 1e3, 0, 0, 1}, {0, 0, 0, 0, 0, 0, 1}};
  for (const auto& q : cases)
    EXPECT_EQ(granmix::physics::collision_delay_branchless(q[0], q[1], q[2], q[3], q[4], q[5], q[6]),
              collision_delay(q[0], q[1], q[2], q[3], q[4], q[5], q[6]));
  std::uint64_t state = 12345;
  auto u = [&]() {  // uniform in [-1.5, 1.5) (64-bit LCG, deterministic)
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return 3.0 * static_cast<double>(state >> 11) / 9007199254740992.0 - 1.5;
  };
  int hits = 0;
  for (int k = 0; k < 200000; ++k) {
    const double r[3] = {u(), u(), u()}, v[3] = {u(), u(), u()}, sigma = 0.2 + std::abs(u());
    const double a = granmix::physics::collision_delay_branchless(r[0], r[1], r[2], v[0], v[1], v[2], sigma);
    const double b = collision_delay(r[0], r[1], r[2], v[0], v[1], v[2], sigma);
    ASSERT_EQ(a, b) << "case " << k;
    hits += b < kNever;
  }
  EXPECT_GT(hits, 10000);  // the random set exercises the hitting branch too
}

TEST(HardSphere, HeadOnEqualMassElasticSwaps) {
  const auto r = collide(-1, 0, 0, 2, 0, 0, 1.0, 1.0, 1.0);  // v_i = 1, v_j = -1
  EXPECT_NEAR(1 + r.dvix, -1.0, kTol);
  EXPECT_NEAR(-1 + r.dvjx, 1.0, kTol);
  EXPECT_NEAR(r.dissipated, 0.0, kTol);
}

TEST(HardSphere, HeadOnInelastic) {
  // alpha = 0.5: J = m_ij (1+alpha) g.n = 0.5 * 1.5 * (-2) = -1.5; v_i' = -0.5, v_j' = 0.5
  const auto r = collide(-1, 0, 0, 2, 0, 0, 1.0, 1.0, 0.5);
  EXPECT_NEAR(1 + r.dvix, -0.5, kTol);
  EXPECT_NEAR(-1 + r.dvjx, 0.5, kTol);
  EXPECT_NEAR(r.impulse, 1.5, kTol);
  EXPECT_NEAR(r.dissipated, 0.5 * (1 - 0.25) * 0.5 * 4.0, kTol);  // (1-a^2) m_ij (g.n)^2 / 2 = 0.75
}

TEST(HardSphere, GlancingElastic) {
  // contact normal n = (-0.8, 0.6, 0); v_i' = (0.36, 0.48, 0), v_j' = (0.64, -0.48, 0)
  const auto r = collide(-0.8, 0.6, 0, 1, 0, 0, 1.0, 1.0, 1.0);
  EXPECT_NEAR(1 + r.dvix, 0.36, kTol);
  EXPECT_NEAR(r.dviy, 0.48, kTol);
  EXPECT_NEAR(r.dvjx, 0.64, kTol);
  EXPECT_NEAR(r.dvjy, -0.48, kTol);
  EXPECT_NEAR(r.dviz + r.dvjz, 0.0, kTol);
}

TEST(HardSphere, UnequalMassesAndSizes) {
  // m_i = 3, m_j = 1, alpha = 0.8, head-on at 1: m_ij = 0.75, J = -1.35, v_i' = 0.55, v_j' = 1.35
  const auto r = collide(-1.5, 0, 0, 1, 0, 0, 3.0, 1.0, 0.8);
  EXPECT_NEAR(1 + r.dvix, 0.55, kTol);
  EXPECT_NEAR(r.dvjx, 1.35, kTol);
  EXPECT_NEAR(3.0 * r.dvix + 1.0 * r.dvjx, 0.0, kTol);
  EXPECT_NEAR((1 + r.dvix) - r.dvjx, -0.8, kTol);  // relative normal velocity reversed times alpha
}

TEST(HardSphere, NotApproachingIsNoOp) {
  const auto r = collide(-1, 0, 0, -1, 0, 0, 1.0, 1.0, 0.5);
  EXPECT_EQ(r.dvix, 0.0);
  EXPECT_EQ(r.impulse, 0.0);
}

namespace {
granmix::core::Snapshot two_body(double xi, double yi, double vxi, double xj, double vxj, double L) {
  granmix::core::Snapshot s;
  s.L = L;
  s.x = {xi, xj};
  s.y = {yi, 5.0};
  s.z = {5.0, 5.0};
  s.vx = {vxi, vxj};
  s.vy = {0, 0};
  s.vz = {0, 0};
  s.species = {0, 1};
  return s;
}
}  // namespace

TEST(EventEngineTwoBody, UnequalMassesAndSizes) {
  // sigma_1 = 2, sigma_2 = 1 (sigma_12 = 1.5), m_1 = 3, m_2 = 1, alpha = 0.8: contact after
  // (4 - 1.5)/1 = 2.5, then v_1 = 0.55, v_2 = 1.35 as above. Both the cell path and the reference.
  const auto mix = granmix::core::Mixture::binary(0.5, 3.0, 2.0, 0.1, 0.8, 0.8, 0.8);
  for (bool ref : {false, true}) {
    granmix::core::EngineSettings es;
    es.reference = ref;
    granmix::core::RunSettings rs;
    rs.rescale = false;
    granmix::engine::EventEngine e(mix, es, rs, two_body(3.0, 5.0, 1.0, 7.0, 0.0, 20.0));
    e.record_collisions(true);
    e.advance_collisions(1);
    ASSERT_EQ(e.collision_log().size(), 1u);
    EXPECT_NEAR(e.collision_log()[0].time, 2.5, kTol);
    const auto sn = e.snapshot();
    EXPECT_NEAR(sn.vx[0], 0.55, kTol);
    EXPECT_NEAR(sn.vx[1], 1.35, kTol);
    EXPECT_GE(e.min_gap(), -1e-9 * 1.5);  // the engine's overlap bound, 1e-9 sigma_12 (sigma_12 = 1.5 here)
  }
}

TEST(EventEngineTwoBody, AcrossThePeriodicBoundary) {
  // i near x = L moving +x, j just across the boundary at x = 0.5: gap 1.5 - 1 (sigma 1) ... the
  // pair meets through the periodic image at t = (L - 19.0 + 0.5 - 1)/1 = 0.5 with equal masses:
  // elastic head-on swaps velocities.
  const auto mix = granmix::core::Mixture::monodisperse(0.1, 1.0);
  granmix::core::EngineSettings es;
  granmix::core::RunSettings rs;
  rs.rescale = false;
  auto s = two_body(19.0, 5.0, 1.0, 0.5, 0.0, 20.0);
  s.species = {0, 0};
  granmix::engine::EventEngine e(mix, es, rs, s);
  e.record_collisions(true);
  e.advance_collisions(1);
  ASSERT_EQ(e.collision_log().size(), 1u);
  EXPECT_NEAR(e.collision_log()[0].time, 0.5, kTol);
  const auto sn = e.snapshot();
  EXPECT_NEAR(sn.vx[0], 0.0, kTol);
  EXPECT_NEAR(sn.vx[1], 1.0, kTol);
}

TEST(EventEngineTwoBody, RejectsOverlappingStart) {
  const auto mix = granmix::core::Mixture::monodisperse(0.1, 1.0);
  auto s = two_body(5.0, 5.0, 1.0, 5.5, 0.0, 20.0);
  s.species = {0, 0};
  EXPECT_THROW(granmix::engine::EventEngine(mix, {}, {}, s), granmix::core::InputError);
}

TEST(EventEngineTwoBody, FirstCollisionAfterManyBoxLengths) {
  // Two spheres (sigma = 1) in a box of L = 10 fly apart at relative speed 1 in a random
  // direction: on the torus they meet, on average, after a relative path of L^3 / (pi sigma^2) =
  // 318 = 32 box lengths, through an image far from the one they started near. Truth: a search
  // over every image k in [-K, K]^3 (K = 40) in long double (64-bit mantissa), exact for every
  // collision before t_cover, the time the relative displacement along some axis could first reach
  // an image outside that range; a later first collision only bounds the engine's from below.
  // Tolerance: the engine predicts in double, possibly from the start (distance R = |v| t), and
  // disc = b^2 - a c cancels from ~R^2 down to sigma^2 - b_imp^2 (b_imp: impact parameter), so
  // its time carries an error up to ~eps R^2 / sqrt(sigma^2 - b_imp^2); allowed: 4 x that +
  // 1e-13 t (measured: at most 0.30 of the allowance, 8.2e-10 at t = 614 with b_imp^2 = 0.996,
  // both modes). A wrong image or a missed collision is off by O(1). 40 random trials, both modes; the all-pairs
  // reference once searched the images next to the start only and stalled here.
  const auto mix = granmix::core::Mixture::monodisperse(0.1, 1.0);
  const double L = 10.0, sigma = 1.0, eps = 0x1.0p-53;
  const int K = 40;
  std::uint64_t state = 2024;
  auto u = [&]() {  // uniform in [0, 1) (64-bit LCG, deterministic)
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  int exact = 0;
  for (int trial = 0; trial < 40; ++trial) {
    granmix::core::Snapshot s;
    s.L = L;
    double r0[3], v[3];
    for (;;) {  // two positions more than 1.05 sigma apart in the nearest image
      s.x = {L * u(), L * u()};
      s.y = {L * u(), L * u()};
      s.z = {L * u(), L * u()};
      r0[0] = s.x[0] - s.x[1];
      r0[1] = s.y[0] - s.y[1];
      r0[2] = s.z[0] - s.z[1];
      double d2 = 0;
      for (double c : r0) d2 += std::pow(c - L * std::nearbyint(c / L), 2);
      if (d2 > 1.05 * 1.05) break;
    }
    double n2 = 0;
    for (double& c : v) {
      c = 2.0 * u() - 1.0;
      n2 += c * c;
    }
    for (double& c : v) c /= std::sqrt(n2);  // relative velocity, |v| ~ 1: +v/2 and -v/2 (exact halves)
    s.vx = {0.5 * v[0], -0.5 * v[0]};
    s.vy = {0.5 * v[1], -0.5 * v[1]};
    s.vz = {0.5 * v[2], -0.5 * v[2]};
    s.species = {0, 0};
    long double tb = kNever, impact2 = 0;
    const long double a = static_cast<long double>(v[0]) * v[0] + static_cast<long double>(v[1]) * v[1] +
                          static_cast<long double>(v[2]) * v[2];
    for (int kz = -K; kz <= K; ++kz)
      for (int ky = -K; ky <= K; ++ky)
        for (int kx = -K; kx <= K; ++kx) {
          const long double rx = static_cast<long double>(r0[0]) - kx * L, ry = static_cast<long double>(r0[1]) - ky * L,
                            rz = static_cast<long double>(r0[2]) - kz * L;
          const long double b = rx * v[0] + ry * v[1] + rz * v[2];
          if (b >= 0) continue;
          const long double c = rx * rx + ry * ry + rz * rz - sigma * sigma;
          const long double disc = b * b - a * c;
          if (disc <= 0) continue;
          const long double t = c / (-b + std::sqrt(disc));
          if (t < tb) {
            tb = t;
            impact2 = (rx * rx + ry * ry + rz * rz) - b * b / a;
          }
        }
    double t_cover = kNever;
    for (int d = 0; d < 3; ++d)
      if (v[d] != 0.0) t_cover = std::min(t_cover, (K * L - sigma - std::abs(r0[d])) / std::abs(v[d]));
    const double t_true = static_cast<double>(tb);
    const double R2 = t_true * t_true * static_cast<double>(a);
    const double tol = 4.0 * eps * R2 / std::sqrt(static_cast<double>(sigma * sigma - impact2)) + 1e-13 * t_true;
    for (bool ref : {true, false}) {
      SCOPED_TRACE(std::string(ref ? "reference" : "cells") + ", trial " + std::to_string(trial));
      granmix::core::EngineSettings es;
      es.reference = ref;
      granmix::core::RunSettings rs;
      rs.rescale = false;
      granmix::engine::EventEngine e(mix, es, rs, s);
      if (!ref) {
        ASSERT_GT(e.cells_per_side(), 0);
      }
      e.record_collisions(true);
      e.advance_collisions(1);
      ASSERT_EQ(e.collision_log().size(), 1u);
      const double te = e.collision_log()[0].time;
      if (t_true <= t_cover) {
        EXPECT_NEAR(te, t_true, tol);
      } else {
        EXPECT_GT(te, t_cover);
      }
    }
    if (t_true <= t_cover) ++exact;
  }
  std::printf("two bodies, L = 10 sigma: %d of 40 first collisions checked exactly (the rest bounded)\n", exact);
  EXPECT_GE(exact, 30);  // the check must mostly be the exact one, not the bound
}
