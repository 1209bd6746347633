#pragma once
/// \file hard_sphere.hpp
/// Device-safe pure functions of smooth inelastic hard-sphere dynamics: the collision time of a
/// pair in free flight and the binary collision rule with normal restitution.
///
/// No Kokkos, no exceptions, no std:: algorithms, no allocation: every function is a plain inline
/// function of doubles, usable from host code and (through GRANMIX_HD) from CUDA/HIP device code.
/// Units are the caller's (any consistent length, time, mass units).
#include <cmath>

#if defined(__CUDACC__) || defined(__HIPCC__)
#define GRANMIX_HD __host__ __device__
#else
#define GRANMIX_HD
#endif

namespace granmix::physics {

/// "No collision": the value collision_delay() returns for pairs that never touch.
/// A very large finite number rather than infinity, so it survives fast-math builds.
inline constexpr double kNever = 1.0e300;

/// Time from now until two spheres in free flight touch.
///
/// \param rx,ry,rz   relative position r = r_i - r_j now (length), periodic image already chosen
/// \param vx,vy,vz   relative velocity v = v_i - v_j (length/time)
/// \param sigma      contact distance sigma_ij = (sigma_i + sigma_j)/2 (length, > 0)
/// \return the delay dt >= 0 (time) until |r + v dt| = sigma while approaching, or kNever when the
///         pair is receding (r.v >= 0) or misses (negative discriminant).
///
/// Numerics: with b = r.v < 0, c = r^2 - sigma^2 and a = v^2, the earlier root of
/// a dt^2 + 2 b dt + c = 0 is written as dt = c / (-b + sqrt(b^2 - a c)), which has no
/// cancellation (-b > 0 and sqrt > 0 add). A pair that round-off leaves marginally overlapping
/// (c < 0) while approaching (b < 0) gets dt = 0: it collides now, never skipped, never in the past.
/// Grazing pairs with b^2 - a c slightly negative through round-off while overlapping are covered
/// by the same c < 0 branch.
GRANMIX_HD inline double collision_delay(double rx, double ry, double rz, double vx, double vy, double vz,
                                         double sigma) {
  const double b = rx * vx + ry * vy + rz * vz;
  if (b >= 0.0) return kNever;  // receding or tangential: no future contact in free flight
  const double c = rx * rx + ry * ry + rz * rz - sigma * sigma;
  if (c <= 0.0) return 0.0;  // (marginally) overlapping and approaching: collide now
  const double a = vx * vx + vy * vy + vz * vz;
  const double disc = b * b - a * c;
  if (disc <= 0.0) return kNever;  // misses (or grazes without momentum transfer)
  return c / (-b + sqrt(disc));
}

/// collision_delay() without data-dependent branches: bitwise the same result for every finite input
/// (the same operations in the same order; only the selection of 0 / kNever is done by selects,
/// with the square root and the division always evaluated, their results discarded when unused).
/// For hot candidate loops, where the receding / missing / hitting cases are unpredictable and a
/// mispredicted branch costs more than the sqrt and division.
GRANMIX_HD inline double collision_delay_branchless(double rx, double ry, double rz, double vx, double vy, double vz,
                                                    double sigma) {
  const double b = rx * vx + ry * vy + rz * vz;
  const double c = rx * rx + ry * ry + rz * rz - sigma * sigma;
  const double a = vx * vx + vy * vy + vz * vz;
  const double disc = b * b - a * c;
  const double root = sqrt(disc > 0.0 ? disc : 0.0);
  const double hit = c / (-b + root);  // inf or NaN where unused (b >= 0 or disc <= 0)
  const bool approaching = b < 0.0, overlapping = c <= 0.0, touches = disc > 0.0;
  const double dt = overlapping ? 0.0 : hit;
  return (approaching & (overlapping | touches)) ? dt : kNever;
}

/// Velocity changes of a binary collision of smooth spheres with normal restitution.
struct CollisionResult {
  double dvix, dviy, dviz;  ///< change of v_i (length/time)
  double dvjx, dvjy, dvjz;  ///< change of v_j (length/time)
  double impulse;           ///< |J| = m_ij (1 + alpha) |g.n| transferred along the normal (mass length/time)
  double dissipated;        ///< kinetic energy lost, (1 - alpha^2) m_ij (g.n)^2 / 2 (>= 0; mass length^2/time^2)
};

/// Collision rule: with n = r/|r| (r = r_i - r_j at contact) and g = v_i - v_j, the normal relative
/// velocity g.n < 0 becomes -alpha g.n; tangential parts are unchanged (smooth spheres).
/// v_i' = v_i - (J/m_i) n, v_j' = v_j + (J/m_j) n with J = m_ij (1 + alpha) (g.n), m_ij = m_i m_j/(m_i+m_j).
/// Momentum m_i dv_i + m_j dv_j = 0 up to round-off.
///
/// \param rx,ry,rz  r_i - r_j at contact (length; need not be exactly sigma long, it is normalised)
/// \param gx,gy,gz  v_i - v_j before the collision
/// \param mi,mj     masses (> 0)
/// \param alpha     normal restitution in (0, 1]
/// If g.n >= 0 (not approaching: can only come from round-off at a graze) nothing changes.
GRANMIX_HD inline CollisionResult collide(double rx, double ry, double rz, double gx, double gy, double gz,
                                          double mi, double mj, double alpha) {
  CollisionResult out{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  const double r2 = rx * rx + ry * ry + rz * rz;
  if (!(r2 > 0.0)) return out;
  const double inv_r = 1.0 / sqrt(r2);
  const double nx = rx * inv_r, ny = ry * inv_r, nz = rz * inv_r;
  const double gn = gx * nx + gy * ny + gz * nz;
  if (gn >= 0.0) return out;
  const double m_red = mi * mj / (mi + mj);
  const double J = m_red * (1.0 + alpha) * gn;  // < 0
  const double ai = J / mi, aj = J / mj;
  out.dvix = -ai * nx;
  out.dviy = -ai * ny;
  out.dviz = -ai * nz;
  out.dvjx = aj * nx;
  out.dvjy = aj * ny;
  out.dvjz = aj * nz;
  out.impulse = -J;
  out.dissipated = 0.5 * (1.0 - alpha * alpha) * m_red * gn * gn;
  return out;
}

/// Time until a point at coordinate x (at its local time) moving with speed v leaves the slab
/// [lo, hi): (hi - x)/v for v > 0, (lo - x)/v for v < 0, kNever for v == 0. Clamped at 0 when
/// round-off has already put the point beyond the wall it moves towards.
GRANMIX_HD inline double slab_exit_delay(double x, double v, double lo, double hi) {
  if (v > 0.0) {
    const double d = (hi - x) / v;
    return d > 0.0 ? d : 0.0;
  }
  if (v < 0.0) {
    const double d = (lo - x) / v;
    return d > 0.0 ? d : 0.0;
  }
  return kNever;
}

}  // namespace granmix::physics
