// Two-body hard-sphere mathematics (include/granmix/physics/hard_sphere.hpp) and the engine on
// two-body set-ups, against hand-computed outcomes.
// Tolerances: hand values are exact rationals; 1e-14 absolute allows a few ulps of O(1) numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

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
    EXPECT_GE(e.min_gap(), -1e-9 * 1.5);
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
  EXPECT_NEAR(e.collision_log()[0].time, 0.5, 1e-12);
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
