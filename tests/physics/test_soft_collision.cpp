// Soft-sphere engine physics on each enabled backend: the restitution of an isolated binary
// collision for every species pair at m1/m2 = 10, sigma1/sigma2 = 3; the overlap at the target;
// energy conservation of an elastic run.
#include <gtest/gtest.h>

#include <cmath>

#include "granmix/core/initial_state.hpp"
#include "granmix/engine/soft_impl.hpp"
#include "test_backend.hpp"

namespace {
using granmix::engine::SoftEngine;

struct Outcome {
  double restitution, max_overlap_over_sigma12, expected_overlap_over_sigma12;
};

// Two particles of species a and b approach head-on (or at impact parameter `b_frac` sigma_ab)
// in a large box; `phase` in [0, 1) shifts the first contact within a time step.
Outcome collide(int a, int b, double b_frac, double phase, int steps_per_contact) {
  granmix::core::Scene sc;
  sc.mixture = granmix::core::Mixture::binary(0.5, 10.0, 3.0, 0.001, 0.7, 0.9, 0.8);
  sc.engine.kind = "soft";
  sc.engine.steps_per_contact = steps_per_contact;
  sc.run.rescale = false;
  const auto& m = sc.mixture;
  const double L = 30.0;
  granmix::core::BoxCount box;
  box.L = L;
  box.N = 2;
  granmix::core::Snapshot s;
  s.L = L;
  s.species = {a, b};
  s.mass = m.mass;
  s.diameter = m.diameter;
  const double sig = m.sigma_ij(a, b), mu = m.reduced_mass(a, b);
  const double v_rel = 1.0;
  // Velocities in the centre-of-mass frame: relative velocity v_rel along -x for particle 0.
  const double ma = m.mass[a], mb = m.mass[b];
  const double off = b_frac * sig;
  s.vx = {-v_rel * mb / (ma + mb), v_rel * ma / (ma + mb)};
  s.vy = {0, 0};
  s.vz = {0, 0};
  SoftEngine<TestExecSpace> probe(sc, box, [&] {
    auto t = s;
    t.x = {10.0, 20.0};
    t.y = {15.0, 15.0};
    t.z = {15.0, 15.0};
    return t;
  }());
  const double dt = probe.dt(), k = probe.stiffness();
  // Start just before contact: the gap closes after (1 + phase) steps.
  const double dx = std::sqrt(sig * sig - off * off) + v_rel * dt * (1.0 + phase);
  s.x = {15.0 + dx, 15.0};
  s.y = {15.0 + off, 15.0};
  s.z = {15.0, 15.0};
  SoftEngine<TestExecSpace> e(sc, box, s);
  const double beta = granmix::physics::damping_ratio(m.alpha_ij(a, b));
  const double tc = granmix::physics::contact_time(k, mu, beta);
  e.step_n(static_cast<std::uint64_t>(3.0 * tc / dt) + 10);
  const auto out = e.snapshot();
  // Normal at contact is along the line of centres at impact.
  const double nx = std::sqrt(sig * sig - off * off) / sig, ny = off / sig;
  const double vn_in = -v_rel * nx;  // (v0 - v1).n before
  const double vn_out = (out.vx[0] - out.vx[1]) * nx + (out.vy[0] - out.vy[1]) * ny;
  Outcome o;
  o.restitution = -vn_out / vn_in;
  o.max_overlap_over_sigma12 = e.stats().max_overlap_over_sigma * sig / m.sigma_ref();
  // Damped oscillator: delta_max = (v_n/omega_0) exp(-beta/sqrt(1-beta^2) atan(sqrt(1-beta^2)/beta)).
  const double w0 = std::sqrt(k / mu), q = std::sqrt(1 - beta * beta);
  o.expected_overlap_over_sigma12 = v_rel * nx / w0 * std::exp(-beta / q * std::atan2(q, beta)) / m.sigma_ref();
  return o;
}
}  // namespace

TEST(SoftCollision, RestitutionIsAlphaForEveryPair) {
  const int pairs[3][2] = {{0, 0}, {1, 1}, {0, 1}};
  const double alpha[3] = {0.7, 0.9, 0.8};
  for (int p = 0; p < 3; ++p)
    for (double bf : {0.0, 0.5})
      for (double phase : {0.0, 0.37, 0.81}) {
        const auto o = collide(pairs[p][0], pairs[p][1], bf, phase, 50);
        // The tolerance: restitution within 1e-3 of alpha_ij at the default 50 steps per
        // contact, whatever the phase of the first contact within a step and the impact parameter.
        EXPECT_NEAR(o.restitution, alpha[p], 1e-3) << "pair " << p << " b " << bf << " phase " << phase;
        // The largest overlap is the damped oscillator's to the resolution of a step:
        // delta changes by at most v dt = delta_max * pi/50 per step, so 1 % relative (observed ~0.1 %).
        EXPECT_NEAR(o.max_overlap_over_sigma12, o.expected_overlap_over_sigma12, 0.01 * o.expected_overlap_over_sigma12);
      }
}

TEST(SoftCollision, ElasticEnergyConserved) {
  granmix::core::Scene sc;
  sc.mixture = granmix::core::Mixture::binary(0.5, 4.0, 1.0, 0.1, 1.0, 1.0, 1.0);
  sc.engine.kind = "soft";
  sc.engine.overlap = 0.01;
  sc.engine.steps_per_contact = 50;
  sc.run.rescale = false;
  const auto box = granmix::core::box_for_count(sc.mixture, 250);
  SoftEngine<TestExecSpace> e(sc, box, 9);
  auto energy = [&] {
    const auto o = e.observe();
    double ke = 0;
    for (std::size_t s = 0; s < o.T_i.size(); ++s) ke += 1.5 * o.T_i[s] * box.N_i[s];
    return ke + e.elastic_energy();
  };
  const double e0 = energy();
  e.step_n(100000);
  const double e1 = energy();
  const auto o = e.observe();
  EXPECT_GT(o.cpp, 50.0);  // ~100 collisions per particle: the test is not vacuous
  // Velocity Verlet keeps the energy of a linear contact bounded (no secular drift); the onset
  // of each contact inside a step leaves an error ~ (omega dt)^2 / 2 ~ 2e-3 of that pair's energy,
  // of random sign, so the total drifts as a random walk: measured ~1e-5 relative over 1e5 steps.
  // The bound 2e-4 is an order of magnitude above that.
  EXPECT_LT(std::abs(e1 - e0), 2e-4 * e0) << "e0 " << e0 << " e1 " << e1;
}
