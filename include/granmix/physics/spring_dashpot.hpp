#pragma once
/// \file spring_dashpot.hpp
/// Linear spring-dashpot normal contact of smooth spheres (no tangential force, no history):
/// the soft-sphere stand-in for an instantaneous inelastic hard-sphere collision.
///
/// Per species pair (i, j): reduced mass m_ij = m_i m_j/(m_i + m_j), one stiffness k for every
/// pair, damping gamma_ij = 2 beta_ij sqrt(k m_ij) with beta = -ln(alpha)/sqrt(pi^2 + ln^2 alpha).
/// The overlap delta obeys m_ij delta'' + gamma_ij delta' + k delta = 0 during a contact, so an
/// isolated binary collision lasts t_c = pi / (sqrt(k/m_ij) sqrt(1 - beta^2)) and leaves with
/// normal restitution exactly alpha_ij at any impact speed — provided the force is NOT clamped at
/// the end of the contact. granmix does not clamp: in the last part of a contact the dashpot
/// outweighs the spring and the normal force is slightly attractive (at separation it is
/// -gamma_ij v_n, a fraction ~2 beta alpha of the peak force). Clamping it to zero would raise the
/// restitution above alpha (the attraction is what removes the last bit of outgoing speed); tests
/// in tests/physics/test_soft_collision.cpp measure both.
///
/// Hardness: engine.overlap = delta_max/sigma_12 of an undamped head-on collision at the rms
/// relative normal speed sqrt(3T/m_ij), i.e. (1/2) m_ij (3T/m_ij) = (1/2) k delta_max^2, so
/// k = 3T/(overlap sigma_12)^2 for every pair.
#include <cmath>

#ifndef GRANMIX_HD
#if defined(__CUDACC__) || defined(__HIPCC__)
#define GRANMIX_HD __host__ __device__
#else
#define GRANMIX_HD
#endif
#endif

namespace granmix::physics {

/// beta(alpha) = -ln(alpha) / sqrt(pi^2 + ln^2(alpha)), alpha in (0, 1]; beta(1) = 0.
GRANMIX_HD inline double damping_ratio(double alpha) {
  const double l = std::log(alpha);
  return -l / std::sqrt(M_PI * M_PI + l * l);
}

/// Restitution of the damped linear oscillator with damping ratio beta in [0, 1):
/// alpha = exp(-beta pi / sqrt(1 - beta^2)) (inverse of damping_ratio).
GRANMIX_HD inline double restitution_of(double beta) { return std::exp(-beta * M_PI / std::sqrt(1.0 - beta * beta)); }

/// Stiffness from the target overlap: k = 3 T / (overlap sigma12)^2 (force/length).
GRANMIX_HD inline double stiffness_for_overlap(double T, double overlap, double sigma12) {
  const double d = overlap * sigma12;
  return 3.0 * T / (d * d);
}

/// Contact duration of an isolated pair: t_c = pi / (sqrt(k/m_ij) sqrt(1 - beta^2)) (time).
GRANMIX_HD inline double contact_time(double k, double reduced_mass, double beta) {
  return M_PI / (std::sqrt(k / reduced_mass) * std::sqrt(1.0 - beta * beta));
}

/// The pair law as an evaluator (HOOMD style): parameters of one species pair and the force.
struct SpringDashpot {
  struct param_type {
    double sigma = 1;   ///< contact distance sigma_ij
    double k = 1;       ///< stiffness
    double gamma = 0;   ///< dashpot coefficient 2 beta sqrt(k m_ij)
  };

  /// Normal force magnitude on i along n = (r_i - r_j)/|r| (positive: repulsive) for overlap
  /// delta = sigma - |r| > 0 and normal relative velocity v_n = (v_i - v_j).n (negative when
  /// approaching): F = k delta - gamma v_n. Also returns the elastic energy k delta^2 / 2.
  GRANMIX_HD static inline double force(const param_type& p, double delta, double v_n, double& energy) {
    energy = 0.5 * p.k * delta * delta;
    return p.k * delta - p.gamma * v_n;
  }

  /// Fraction of the time step [t - dt/2, t + dt/2] during which a pair sampled at overlap
  /// delta (negative: a gap) with normal speed |v_n| is in contact:
  /// clamp(1/2 + delta / (|v_n| dt), 0, 1). It is 1 inside a contact and 0 away from one; only
  /// the samples next to touch and release get a fraction, which weights the discontinuous
  /// contact force by the part of the step the contact covers.
  GRANMIX_HD static inline double step_fraction(double delta, double v_n, double dt) {
    const double s = (v_n < 0 ? -v_n : v_n) * dt;
    if (2.0 * delta >= s) return 1.0;
    if (2.0 * delta <= -s) return 0.0;
    return 0.5 + delta / s;
  }
};

}  // namespace granmix::physics
