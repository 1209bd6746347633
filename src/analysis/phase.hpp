#pragma once
/// \file phase.hpp
/// Private: a branch-free, vectorisable exp(-2 pi i u) for the exact Fourier sums.
#include <cstdint>

namespace granmix::analysis::detail {

/// (c, s) = (cos 2 pi u, -sin 2 pi u), i.e. exp(-2 pi i u), for |u| < 256 (positions within a few boxes).
/// Reduction: 4u = q + r with q the nearest integer, |r| <= 1/2, theta = (pi/2) r in [-pi/4, pi/4];
/// Taylor series to theta^15 (sin) and theta^16 (cos): truncation below 5e-17, so the result is
/// accurate to a few ulp; then a rotation by i^q.
inline void unit_phase(double u, double& c, double& s) {
  const double t = 4.0 * u;
  const int q = static_cast<int>(t + 1024.5) - 1024;  // nearest integer (t > -1024)
  const double th = 1.5707963267948966192313216916398 * (t - static_cast<double>(q));
  const double x2 = th * th;
  // sin: th (1 - x2/3! + x2^2/5! - ... - x2^7/15!)
  double sn = -7.6471637318198164759011319857e-13;  // -1/15!
  sn = sn * x2 + 1.6059043836821614599392377170e-10;  // 1/13!
  sn = sn * x2 - 2.5052108385441718775052108385e-8;   // -1/11!
  sn = sn * x2 + 2.7557319223985890652557319224e-6;   // 1/9!
  sn = sn * x2 - 1.9841269841269841269841269841e-4;   // -1/7!
  sn = sn * x2 + 8.3333333333333333333333333333e-3;   // 1/5!
  sn = sn * x2 - 1.6666666666666666666666666667e-1;   // -1/3!
  sn = (sn * x2 + 1.0) * th;
  // cos: 1 - x2/2! + ... + x2^8/16!
  double cs = 4.7794773323873852974382074911e-14;     // 1/16!
  cs = cs * x2 - 1.1470745597729724713851697979e-11;  // -1/14!
  cs = cs * x2 + 2.0876756987868098979210090321e-9;   // 1/12!
  cs = cs * x2 - 2.7557319223985890652557319224e-7;   // -1/10!
  cs = cs * x2 + 2.4801587301587301587301587302e-5;   // 1/8!
  cs = cs * x2 - 1.3888888888888888888888888889e-3;   // -1/6!
  cs = cs * x2 + 4.1666666666666666666666666667e-2;   // 1/4!
  cs = cs * x2 - 0.5;                                 // -1/2!
  cs = cs * x2 + 1.0;
  // exp(+i 2 pi u) = i^q (cs + i sn); quadrant m = q mod 4 by blends (no branch)
  const int m = q & 3;
  const double w0 = m == 0 ? 1.0 : 0.0, w1 = m == 1 ? 1.0 : 0.0, w2 = m == 2 ? 1.0 : 0.0,
               w3 = m == 3 ? 1.0 : 0.0;
  const double re = (w0 - w2) * cs - (w1 - w3) * sn;
  const double im = (w0 - w2) * sn + (w1 - w3) * cs;
  c = re;
  s = -im;
}

}  // namespace granmix::analysis::detail
