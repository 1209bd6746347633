/// \file enskog.cpp
/// Revised Enskog theory of an s-species mixture of smooth inelastic hard spheres, d = 3, first Sonine
/// approximation with Maxwellian zeroth-order distributions at the partial temperatures (c_i = 0).
/// Every formula is the one of shared/reference/theory.md (section numbers below refer to it).
///
/// Internal units: mass mbar (arithmetic mean of the species masses), length sigma_ref
/// (sigma_12 = (sigma_1 + sigma_2)/2 for s >= 2, sigma_1 for s = 1) and energy T (the mixture granular
/// temperature, T = 1). Time is then measured in sigma_ref sqrt(mbar/T), and v_H = sqrt(T/mbar) = 1.
/// Starred outputs are therefore independent of the caller's units (up to the rounding of m_i/mbar and
/// sigma_i/sigma_ref); absolute outputs (n, xi2, collision rates) are converted back to the caller's units.
#include "granmix/theory/enskog.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "granmix/core/format.hpp"

namespace granmix::theory {

namespace {

constexpr double kPi = 3.141592653589793238462643383279502884;
constexpr double kPhiMax = 0.64;       // random close packing: the largest phi accepted in granmix
constexpr double kSumTolerance = 1e-10; // |sum_i x_i - 1| allowed (the fractions are then renormalised)
constexpr double kSymTolerance = 1e-12; // |alpha_ij - alpha_ji| allowed (the mean is then used)
constexpr double kLnGammaBracket = 30.0; // initial bracket for ln(T1/T2) (theory.md section 3)
constexpr double kRootTolerance = 1e-14; // step tolerance in ln T_i, i.e. relative tolerance in T_i

std::string fmt(double v) { return core::format_number(v, 12); }

[[noreturn]] void fail(const std::string& field, double value, const std::string& range) {
  throw std::invalid_argument("enskog: " + field + " = " + fmt(value) + " is outside the allowed range " + range);
}

std::string idx(const char* name, int i) { return std::string(name) + "[" + std::to_string(i) + "]"; }
std::string idx2(const char* name, int i, int j) {
  return std::string(name) + "(" + std::to_string(i) + "," + std::to_string(j) + ")";
}

bool positive_finite(double v) { return v > 0.0 && std::isfinite(v); }
bool in_scale(double v) { return v >= 1e-100 && v <= 1e100; }

/// Checks the input (throws std::invalid_argument naming field, value and allowed range).
void validate(const MixtureParams& p) {
  const int s = p.species();
  if (s < 1) throw std::invalid_argument("enskog: mass: at least one species is required (mass is empty)");
  if (static_cast<int>(p.diameter.size()) != s)
    throw std::invalid_argument("enskog: diameter has " + std::to_string(p.diameter.size()) +
                                " entries but mass has " + std::to_string(s) + " (one per species)");
  if (static_cast<int>(p.fraction.size()) != s)
    throw std::invalid_argument("enskog: fraction has " + std::to_string(p.fraction.size()) +
                                " entries but mass has " + std::to_string(s) + " (one per species)");
  if (p.alpha.rows() != s || p.alpha.cols() != s)
    throw std::invalid_argument("enskog: alpha is " + std::to_string(p.alpha.rows()) + " x " +
                                std::to_string(p.alpha.cols()) + " but must be s x s with s = " +
                                std::to_string(s));
  // numeric ranges as core::kPhiMin / core::kScaleMax (core/mixture.hpp, where they are justified)
  if (!(p.phi >= 1e-100 && p.phi < kPhiMax)) fail("phi", p.phi, "[1e-100, 0.64)");
  for (int i = 0; i < s; ++i) {
    if (!in_scale(p.mass[i])) fail(idx("mass", i), p.mass[i], "[1e-100, 1e100]");
    if (!in_scale(p.diameter[i])) fail(idx("diameter", i), p.diameter[i], "[1e-100, 1e100]");
  }
  double sum = 0.0;
  for (int i = 0; i < s; ++i) {
    const double x = p.fraction[i];
    if (s >= 2) {
      if (!(x > 0.0 && x < 1.0)) fail(idx("fraction", i), x, "(0, 1)");
    } else if (!(std::abs(x - 1.0) <= kSumTolerance)) {
      fail(idx("fraction", i), x, "{1} (a single species)");
    }
    sum += x;
  }
  if (!(std::abs(sum - 1.0) <= kSumTolerance))
    fail("fraction (sum)", sum, "{1} (the fractions must sum to 1 within 1e-10)");
  for (int i = 0; i < s; ++i)
    for (int j = 0; j < s; ++j) {
      const double a = p.alpha(i, j);
      if (!(a > 0.0 && a <= 1.0)) fail(idx2("alpha", i, j), a, "(0, 1]");
    }
  for (int i = 0; i < s; ++i)
    for (int j = i + 1; j < s; ++j)
      if (!(std::abs(p.alpha(i, j) - p.alpha(j, i)) <= kSymTolerance))
        throw std::invalid_argument("enskog: alpha(" + std::to_string(i) + "," + std::to_string(j) +
                                    ") = " + fmt(p.alpha(i, j)) + " differs from alpha(" + std::to_string(j) +
                                    "," + std::to_string(i) + ") = " + fmt(p.alpha(j, i)) +
                                    "; alpha must be symmetric");
}

/// The mixture in internal units (see the file comment), with the pair quantities precomputed.
struct Mix {
  int s = 0;
  double mbar = 1, sref = 1, phi = 0;
  double n = 0;    // n sigma_ref^3
  double xi2 = 0;  // (pi/6) sum n_k sigma_k^2, times sigma_ref
  Eigen::VectorXd m, sig, x, ni;
  Eigen::MatrixXd alpha, chi, sij, mu;  // mu(i,j) = m_i / (m_i + m_j)
  bool elastic = true;
};

Mix make_mix(const MixtureParams& p) {
  validate(p);
  Mix r;
  const int s = r.s = p.species();
  r.phi = p.phi;
  double msum = 0.0, xsum = 0.0;
  for (int i = 0; i < s; ++i) {
    msum += p.mass[i];
    xsum += p.fraction[i];
  }
  r.mbar = msum / s;
  r.sref = s >= 2 ? 0.5 * (p.diameter[0] + p.diameter[1]) : p.diameter[0];
  r.m.resize(s);
  r.sig.resize(s);
  r.x.resize(s);
  r.ni.resize(s);
  double m3 = 0.0, m2 = 0.0;
  for (int i = 0; i < s; ++i) {
    r.m[i] = p.mass[i] / r.mbar;
    r.sig[i] = p.diameter[i] / r.sref;
    r.x[i] = p.fraction[i] / xsum;
    m3 += r.x[i] * r.sig[i] * r.sig[i] * r.sig[i];
    m2 += r.x[i] * r.sig[i] * r.sig[i];
  }
  // phi = (pi/6) sum n_i sigma_i^3  =>  n = 6 phi / (pi M_3)   (theory.md section 1).
  r.n = 6.0 * p.phi / (kPi * m3);
  for (int i = 0; i < s; ++i) r.ni[i] = r.x[i] * r.n;
  // xi_2 = (pi/6) sum n_k sigma_k^2 = phi M_2 / M_3 (not phi unless the sizes are equal).
  r.xi2 = kPi / 6.0 * r.n * m2;
  r.alpha.resize(s, s);
  r.chi.resize(s, s);
  r.sij.resize(s, s);
  r.mu.resize(s, s);
  const double g = 1.0 / (1.0 - p.phi);
  for (int i = 0; i < s; ++i)
    for (int j = 0; j < s; ++j) {
      const double a = i == j ? p.alpha(i, i) : 0.5 * (p.alpha(i, j) + p.alpha(j, i));
      r.alpha(i, j) = a;
      if (a != 1.0) r.elastic = false;
      r.sij(i, j) = 0.5 * (r.sig[i] + r.sig[j]);
      r.mu(i, j) = r.m[i] / (r.m[i] + r.m[j]);
      // BMCSL (theory.md section 2): R_ij = sigma_i sigma_j / sigma_ij.
      const double R = r.sig[i] * r.sig[j] / r.sij(i, j);
      const double q = r.xi2 * R;
      r.chi(i, j) = g + 1.5 * q * g * g + 0.5 * q * q * g * g * g;
    }
  return r;
}

// ---------------------------------------------------------------------------------------------
// Homogeneous cooling state (theory.md section 3).

constexpr double kZetaPrefactor = 11.313708498984760390 * 1.7724538509055160273 / 3.0;  // 2^{7/2} sqrt(pi)/3

/// Partial cooling rates zeta_i (internal units) at internal temperatures T_i, and optionally the
/// Jacobian J(i,k) = d zeta_i / d ln T_k.
///
/// zeta_i = (2^{7/2} sqrt(pi)/3) sum_j n_j chi_ij sigma_ij^2 b_ij s_ij [1 - b_ij s_ij^2/(2 a_i)], with
/// a_i = T_i/m_i, s_ij^2 = a_i + a_j, b_ij = mu_ji (1 + alpha_ij). The bracket is evaluated in the
/// algebraically identical, cancellation-free form
///   1 - b s^2/(2 a_i) = G_ij / (2 a_i),  G_ij = 2 (T_i - T_j)/(m_i + m_j) + (1 - alpha_ij) mu_ji s_ij^2,
/// so that near-elastic mixtures keep full relative accuracy.
/// `gross` (optional): per species the sum of the terms' magnitudes, sum_j |term_ij|, the scale of
/// zeta_i's round-off (where heating by a much heavier species nearly cancels the cooling, zeta_i
/// is many orders below its terms).
void partial_cooling(const Mix& r, const double* T, double* zeta, Eigen::MatrixXd* J, double* gross = nullptr) {
  const int s = r.s;
  if (J) J->setZero(s, s);
  for (int i = 0; i < s; ++i) {
    const double ai = T[i] / r.m[i];
    double zi = 0.0, gi = 0.0;
    for (int j = 0; j < s; ++j) {
      const double aj = T[j] / r.m[j];
      const double e = 1.0 - r.alpha(i, j);
      const double muji = r.mu(j, i);
      const double b = muji * (2.0 - e);  // mu_ji (1 + alpha_ij)
      const double s2 = ai + aj;
      const double sq = std::sqrt(s2);
      const double G = 2.0 * (T[i] - T[j]) / (r.m[i] + r.m[j]) + e * muji * s2;
      const double w = kZetaPrefactor * r.ni[j] * r.chi(i, j) * r.sij(i, j) * r.sij(i, j) * b;
      zi += w * sq * G / (2.0 * ai);
      gi += std::abs(w * sq * G / (2.0 * ai));
      if (J) {
        // h = s G / (2 a_i): a_i dh/da_i and a_j dh/da_j (for j == i both apply to the same T).
        const double dGi = 2.0 * r.mu(i, j) + e * muji;
        const double dGj = (e - 2.0) * muji;
        (*J)(i, i) += w * (G / (4.0 * sq) + 0.5 * sq * dGi - sq * G / (2.0 * ai));
        (*J)(i, j) += w * aj * (G / (2.0 * sq) + sq * dGj) / (2.0 * ai);
      }
    }
    zeta[i] = zi;
    if (gross) gross[i] = gi;
  }
}

/// zeta^(0) = sum_i x_i gamma_i zeta_i, written pair by pair (exact identity, no cancellation):
///   n T zeta^(0) = (2^{3/2} sqrt(pi)/3) sum_ij (1 - alpha_ij^2) (m_i m_j/(m_i+m_j)) n_i n_j chi_ij sigma_ij^2 s_ij^3.
/// It equals every zeta_i at the HCS, is > 0 whenever some alpha_ij < 1, and is exactly 0 when elastic.
double total_cooling(const Mix& r, const double* T) {
  double sum = 0.0, nT = 0.0;
  for (int i = 0; i < r.s; ++i) {
    nT += r.ni[i] * T[i];
    for (int j = 0; j < r.s; ++j) {
      const double a = r.alpha(i, j);
      const double s2 = T[i] / r.m[i] + T[j] / r.m[j];
      const double M = r.m[i] * r.m[j] / (r.m[i] + r.m[j]);
      sum += (1.0 - a) * (1.0 + a) * M * r.ni[i] * r.ni[j] * r.chi(i, j) * r.sij(i, j) * r.sij(i, j) * s2 *
             std::sqrt(s2);
    }
  }
  return 0.25 * kZetaPrefactor * sum / nT;
}

struct Hcs {
  Eigen::VectorXd gamma;  // T_i / T, sum x_i gamma_i = 1
  int iterations = 0;
  bool converged = true;
};

/// Normalises absolute temperatures to gamma_i = T_i / T with n T = sum n_i T_i.
Eigen::VectorXd normalise(const Mix& r, const Eigen::VectorXd& T) {
  const double t = r.x.dot(T);
  return T / t;
}

/// s = 2: bracketed, safeguarded Newton in y = ln(T_1/T_2) (T_2 = 1). f(y) = zeta_1 - zeta_2 -> -inf
/// as y -> -inf (the cold species 1 is heated, zeta_1 ~ -1/T_1) and -> +inf as y -> +inf, so
/// [-30, 30] brackets the root (widened if ever needed). A Newton step is taken only if it stays inside
/// the bracket and shrinks fast enough, otherwise the bracket is bisected: convergence is guaranteed.
Hcs hcs_binary(const Mix& r) {
  Hcs h;
  double T[2], z[2];
  Eigen::MatrixXd J(2, 2);
  auto f = [&](double y, double* df) {
    T[0] = std::exp(y);
    T[1] = 1.0;
    partial_cooling(r, T, z, df ? &J : nullptr);
    if (df) *df = J(0, 0) - J(1, 0);
    return z[0] - z[1];
  };
  double lo = -kLnGammaBracket, hi = kLnGammaBracket;
  int evals = 0;
  // Widen the bracket if ever needed (never observed; kept for safety).
  while (!(f(lo, nullptr) < 0.0) && lo > -700.0) lo *= 2.0, ++evals;
  while (!(f(hi, nullptr) > 0.0) && hi < 700.0) hi *= 2.0, ++evals;
  double y = 0.0;  // equipartition (may be outside a widened bracket only in pathological cases)
  if (!(y > lo && y < hi)) y = 0.5 * (lo + hi);
  double dxold = hi - lo, dx = dxold;
  double df = 0.0;
  double fy = f(y, &df);
  h.converged = false;
  int it = 0;
  for (it = 1; it <= 400; ++it) {
    if (fy == 0.0) {
      h.converged = true;
      break;
    }
    if (fy < 0.0)
      lo = y;
    else
      hi = y;
    const double yn = y - fy / df;
    const bool newton_ok = std::isfinite(yn) && yn > lo && yn < hi && std::abs(2.0 * fy) <= std::abs(dxold * df);
    dxold = dx;
    if (newton_ok) {
      dx = yn - y;
      y = yn;
    } else {
      dx = 0.5 * (hi - lo);
      y = lo + dx;
    }
    fy = f(y, &df);
    if (std::abs(dx) <= kRootTolerance * std::max(1.0, std::abs(y)) || hi - lo <= kRootTolerance * std::max(1.0, std::abs(y))) {
      h.converged = true;
      break;
    }
  }
  h.iterations = it + evals;
  Eigen::VectorXd Tv(2);
  Tv << std::exp(y), 1.0;
  h.gamma = normalise(r, Tv);
  return h;
}

/// s > 2. Two formulations of the same root:
///  - Newton: unknowns u_i = ln gamma_i (s of them), equations (zeta_i - zeta_s)/nu = 0 for i < s and
///    sum_i x_i e^{u_i} - 1 = 0 (nu = nu_H, a fixed scale, so that all rows are O(1)); steps capped at 2
///    in ln gamma.
///  - Pseudo-transient continuation: the physical relaxation of the temperature ratios,
///    d y_k / dt = -(zeta_k - zeta_s) with y_k = ln(T_k/T_s), whose stable fixed point is the HCS, in
///    backward-Euler steps (I/dt + J) dy = -r with dt grown by the residual ratio (switched evolution
///    relaxation), until the residual has dropped by 1e-3.
/// Strategy (HcsStrategy::Default):
///  1. plain capped Newton from equipartition, 30 iterations at most (converges in <= 14 on a grid of
///     15876 extreme ternary mixtures: mass ratios 1e-3..1e3, size ratios 0.2..5, alpha 0.05..0.999,
///     phi 0.001..0.6, tracer compositions);
///  2. if that fails (singular Jacobian, no convergence): Newton with a backtracking (Armijo) line search
///     on |R|_2 from the best point seen so far;
///  3. if that fails too: up to 20 rounds of continuation followed by line-search Newton;
///  4. if everything fails, the best point found (smallest relative spread of the zeta_i) is returned with
///     converged = false (Prediction::hcs_residual lets the caller judge); no exception, no NaN.
class GeneralHcsSolver {
 public:
  explicit GeneralHcsSolver(const Mix& r)
      : r_(r), s_(r.s), T_(r.s), z_(r.s), J_(r.s, r.s), R_(r.s), JR_(r.s, r.s) {
    scale_ = 1.0 / (16.0 * std::sqrt(kPi) / 5.0 * r.n);
  }

  Hcs solve(HcsStrategy strategy) {
    Hcs h;
    Eigen::VectorXd u = Eigen::VectorXd::Zero(s_);
    best_ = u;
    h.converged = false;
    if (strategy == HcsStrategy::Default) h.converged = newton(u, false);
    if (!h.converged && strategy != HcsStrategy::Continuation) {
      u = best_;
      h.converged = newton(u, true);
    }
    for (int round = 0; round < 20 && !h.converged; ++round) {
      u = best_;
      const bool ptc_ok = continuation(u);
      h.converged = newton(u, true);
      if (!ptc_ok && !h.converged) break;
    }
    if (!h.converged) u = best_;
    h.iterations = iterations_;
    h.gamma = normalise(r_, u.array().exp().matrix());
    return h;
  }

 private:
  const Mix& r_;
  int s_;
  Eigen::VectorXd T_, z_;
  Eigen::MatrixXd J_;
  Eigen::VectorXd R_;
  Eigen::MatrixXd JR_;
  double scale_ = 1;
  int iterations_ = 0;
  Eigen::VectorXd best_;
  double best_rel_ = std::numeric_limits<double>::infinity();

  static void cap(Eigen::VectorXd& d) {
    const double m = d.cwiseAbs().maxCoeff();
    if (m > 2.0) d *= 2.0 / m;
  }

  /// Constrained residual R(u) (and its Jacobian); returns |R|_2. Tracks the best point by the
  /// relative residual spread(zeta)/|zeta| at the normalised temperatures.
  double eval_u(const Eigen::VectorXd& u, bool jac) {
    const int k = s_ - 1;
    for (int i = 0; i < s_; ++i) T_[i] = std::exp(u[i]);
    partial_cooling(r_, T_.data(), z_.data(), jac ? &J_ : nullptr);
    for (int i = 0; i < k; ++i) {
      R_[i] = (z_[i] - z_[k]) * scale_;
      if (jac)
        for (int c = 0; c < s_; ++c) JR_(i, c) = (J_(i, c) - J_(k, c)) * scale_;
    }
    R_[k] = r_.x.dot(T_) - 1.0;
    if (jac)
      for (int c = 0; c < s_; ++c) JR_(k, c) = r_.x[c] * T_[c];
    track(u, T_.data());
    return R_.norm();
  }

  void track(const Eigen::VectorXd& u, const double* T) {
    const double z0 = total_cooling(r_, T);
    // zeta_i scale as sqrt(T): the relative spread does not depend on the normalisation of T.
    const double rel = (z_.maxCoeff() - z_.minCoeff()) / z0;
    if (std::isfinite(rel) && rel < best_rel_) {
      best_rel_ = rel;
      best_ = u;
    }
  }

  /// Damped Newton from u; returns true when the step has reached round-off. u is updated.
  bool newton(Eigen::VectorXd& u, bool line_search) {
    double rn = eval_u(u, true);
    for (int it = 0; it < (line_search ? 50 : 30); ++it) {
      ++iterations_;
      if (rn == 0.0) return true;
      Eigen::VectorXd d = JR_.fullPivLu().solve(-R_);
      if (!d.allFinite()) return false;
      cap(d);
      double lam = 1.0, rn_new = 0.0;
      Eigen::VectorXd un;
      for (;;) {
        un = u + lam * d;
        rn_new = eval_u(un, false);
        if (std::isfinite(rn_new) && (!line_search || rn_new <= (1.0 - 1e-4 * lam) * rn)) break;
        lam *= 0.5;
        if (lam < 1e-6) break;
      }
      const double step = lam * d.cwiseAbs().maxCoeff();
      if (step <= kRootTolerance * std::max(1.0, u.cwiseAbs().maxCoeff())) {
        if (std::isfinite(rn_new) && rn_new <= rn) u = un;
        return true;
      }
      if (lam < 1e-6) return false;
      u = un;
      rn = eval_u(u, true);
    }
    return false;
  }

  /// Pseudo-transient continuation in y = ln(T_k/T_s) from the best point; on return u holds the
  /// (normalised) end point. Returns false if it made no progress.
  bool continuation(Eigen::VectorXd& u) {
    const int k = s_ - 1;
    Eigen::VectorXd y(k), res(k);
    Eigen::MatrixXd Jr(k, k);
    for (int i = 0; i < k; ++i) y[i] = u[i] - u[k];
    auto eval = [&](const Eigen::VectorXd& yy, bool jac) {
      for (int i = 0; i < k; ++i) T_[i] = std::exp(yy[i]);
      T_[k] = 1.0;
      partial_cooling(r_, T_.data(), z_.data(), jac ? &J_ : nullptr);
      for (int i = 0; i < k; ++i) {
        res[i] = z_[i] - z_[k];
        if (jac)
          for (int c = 0; c < k; ++c) Jr(i, c) = J_(i, c) - J_(k, c);
      }
      return res.norm();
    };
    double rn = eval(y, true);
    const double rn0 = rn;
    auto track_y = [&]() { track(normalise(r_, T_).array().log().matrix(), T_.data()); };
    double dt = 0.1 / std::max(1e-300, z_.cwiseAbs().maxCoeff());
    bool progress = false;
    for (int it = 0; it < 500; ++it) {
      ++iterations_;
      Eigen::MatrixXd M = Jr;
      M.diagonal().array() += 1.0 / dt;
      Eigen::VectorXd d = M.fullPivLu().solve(-res);
      if (!d.allFinite()) {
        dt *= 0.25;
        continue;
      }
      cap(d);
      const Eigen::VectorXd yn = y + d;
      const double rn_new = eval(yn, false);
      if (!std::isfinite(rn_new) || rn_new > 2.0 * rn) {
        dt *= 0.25;
        continue;
      }
      y = yn;
      const double rn_old = rn;
      rn = eval(y, true);
      track_y();
      if (rn < rn0) progress = true;
      if (rn <= 1e-3 * rn0 || rn == 0.0) break;
      dt *= std::min(10.0, rn_old / std::max(rn, 1e-300));
    }
    Eigen::VectorXd Tn(s_);
    for (int i = 0; i < k; ++i) Tn[i] = std::exp(y[i]);
    Tn[k] = 1.0;
    u = normalise(r_, Tn).array().log().matrix();
    return progress;
  }
};

Hcs hcs_general(const Mix& r, HcsStrategy strategy) { return GeneralHcsSolver(r).solve(strategy); }

Hcs solve_hcs(const Mix& r, HcsStrategy strategy = HcsStrategy::Default) {
  if (r.s == 1 || r.elastic) {
    Hcs h;
    h.gamma = Eigen::VectorXd::Ones(r.s);  // one species, or elastic: equipartition exactly
    return h;
  }
  return r.s == 2 && strategy == HcsStrategy::Default ? hcs_binary(r) : hcs_general(r, strategy);
}

Eigen::VectorXd check_temperatures(const MixtureParams& p, const Eigen::VectorXd& T_i) {
  if (T_i.size() != p.species())
    throw std::invalid_argument("enskog: T_i has " + std::to_string(T_i.size()) + " entries but mass has " +
                                std::to_string(p.species()) + " (one per species)");
  for (int i = 0; i < T_i.size(); ++i)
    if (!positive_finite(T_i[i])) fail(idx("T_i", i), T_i[i], "(0, inf)");
  return T_i;
}

/// Internal collision rates nu_ij = n_j chi_ij sigma_ij^2 sqrt(8 pi (T_i/m_i + T_j/m_j)).
Eigen::MatrixXd collision_rates_internal(const Mix& r, const double* T) {
  Eigen::MatrixXd nu(r.s, r.s);
  for (int i = 0; i < r.s; ++i)
    for (int j = 0; j < r.s; ++j)
      nu(i, j) = r.ni[j] * r.chi(i, j) * r.sij(i, j) * r.sij(i, j) *
                 std::sqrt(8.0 * kPi * (T[i] / r.m[i] + T[j] / r.m[j]));
  return nu;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

MixtureParams MixtureParams::binary(double x1, double mass_ratio, double size_ratio, double phi, double alpha11,
                                    double alpha22, double alpha12) {
  if (!(x1 > 0.0 && x1 < 1.0)) fail("x1", x1, "(0, 1)");
  if (!in_scale(mass_ratio)) fail("mass_ratio", mass_ratio, "[1e-100, 1e100]");
  if (!in_scale(size_ratio)) fail("size_ratio", size_ratio, "[1e-100, 1e100]");
  MixtureParams p;
  p.mass = {mass_ratio, 1.0};
  p.diameter = {size_ratio, 1.0};
  p.fraction = {x1, 1.0 - x1};
  p.alpha.resize(2, 2);
  p.alpha << alpha11, alpha12, alpha12, alpha22;
  p.phi = phi;
  return p;
}

MixtureParams MixtureParams::monodisperse(double phi, double alpha) {
  MixtureParams p;
  p.mass = {1.0};
  p.diameter = {1.0};
  p.fraction = {1.0};
  p.alpha = Eigen::MatrixXd::Constant(1, 1, alpha);
  p.phi = phi;
  return p;
}

double Prediction::reduced_k(double k_times_sigma12) const {
  return k_times_sigma12 * 5.0 / (8.0 * std::sqrt(kPi) * n_sigma12_cubed);
}

Eigen::MatrixXd chi_bmcsl(const MixtureParams& p) { return make_mix(p).chi; }

Eigen::VectorXd hcs_temperature_ratios(const MixtureParams& p, HcsStrategy strategy, int* iterations,
                                       bool* converged) {
  const Mix r = make_mix(p);
  const Hcs h = solve_hcs(r, strategy);
  if (iterations) *iterations = h.iterations;
  if (converged) *converged = h.converged;
  return h.gamma;
}

Eigen::VectorXd cooling_rates(const MixtureParams& p, const Eigen::VectorXd& T_i) {
  const Mix r = make_mix(p);
  const Eigen::VectorXd T = check_temperatures(p, T_i);
  Eigen::VectorXd z(r.s);
  partial_cooling(r, T.data(), z.data(), nullptr);
  // internal time unit: sigma_ref sqrt(mbar / E), E the caller's energy unit.
  return z / (r.sref * std::sqrt(r.mbar));
}

Eigen::MatrixXd collision_rates(const MixtureParams& p, const Eigen::VectorXd& T_i) {
  const Mix r = make_mix(p);
  const Eigen::VectorXd T = check_temperatures(p, T_i);
  return collision_rates_internal(r, T.data()) / (r.sref * std::sqrt(r.mbar));
}

Prediction predict(const MixtureParams& p) {
  const Mix r = make_mix(p);
  const int s = r.s;
  Prediction out;
  out.s = s;
  out.elastic = r.elastic;
  out.n = r.n / (r.sref * r.sref * r.sref);
  out.n_sigma12_cubed = r.n;
  out.xi2 = r.xi2 / r.sref;
  out.chi = r.chi;

  // --- HCS (section 3) ---
  const Hcs h = solve_hcs(r);
  const Eigen::VectorXd& g = h.gamma;  // T_i with T = 1
  out.gamma = g;
  out.T1_over_T2 = s >= 2 ? g[0] / g[1] : 1.0;
  out.hcs_iterations = h.iterations;
  out.hcs_converged = h.converged;

  Eigen::VectorXd zeta(s), gross(s);
  if (r.elastic) {
    zeta.setZero();
    gross.setZero();
  } else {
    partial_cooling(r, g.data(), zeta.data(), nullptr, gross.data());
  }
  const double zeta0 = r.elastic ? 0.0 : total_cooling(r, g.data());
  // Relative to the larger of zeta^(0) and the largest gross rate: where a much heavier species'
  // heating nearly cancels a light one's cooling (m1/m2 = 1e12, sigma1/sigma2 = 1e-100: zeta0 ~
  // 1e-12 of the terms), the zeta_i carry the round-off of their terms, and the spread over
  // zeta^(0) alone read 0.22 (1e88 at m1/m2 = 1e100) at a root found to round-off.
  out.hcs_residual = r.elastic || s == 1 ? 0.0 : (zeta.maxCoeff() - zeta.minCoeff()) / std::max(zeta0, gross.maxCoeff());

  // Reduced units: v_H = sqrt(T/mbar) = 1, nu_H = (16 sqrt(pi)/5) n sigma_12^2 v_H.
  const double nuH = 16.0 * std::sqrt(kPi) / 5.0 * r.n;
  double rho = 0.0;
  for (int i = 0; i < s; ++i) rho += r.ni[i] * r.m[i];
  out.zeta0_star = zeta0 / nuH;
  out.zeta_i_star = zeta / nuH;

  // --- Pressure, tau_ij, Y_i, kappa (section 4), shorthand a_i, s_ij, b_ij ---
  const double c_tau_ii = 4.0 * std::sqrt(kPi) / 5.0;
  const double c_tau = 4.0 * std::sqrt(2.0 * kPi) / 15.0;
  const double c_Y = 2.0 * kPi / 15.0;
  const double c_kappa = 2.0 * std::sqrt(2.0 * kPi) / 9.0;
  const double c_p = 2.0 * kPi / 3.0;
  const double c_etac = 4.0 * kPi / 15.0;
  Eigen::MatrixXd tau(s, s);
  Eigen::VectorXd rhs(s);
  double kappa = 0.0, pcoll = 0.0;
  for (int i = 0; i < s; ++i) {
    const double ai = g[i] / r.m[i];
    double tii = c_tau_ii * (1.0 + r.alpha(i, i)) * (3.0 - r.alpha(i, i)) * r.ni[i] * r.chi(i, i) * r.sig[i] *
                 r.sig[i] * std::sqrt(ai);
    double Y = 0.0;
    for (int j = 0; j < s; ++j) {
      const double aj = g[j] / r.m[j];
      const double a = r.alpha(i, j);
      const double b = r.mu(j, i) * (1.0 + a);
      const double s2 = ai + aj;
      const double sq = std::sqrt(s2);
      const double chis2 = r.chi(i, j) * r.sij(i, j) * r.sij(i, j);
      if (j != i) {
        tii += c_tau * r.ni[j] * chis2 * b * (12.0 * ai + 10.0 * aj - 3.0 * b * s2) / sq;
        // tau_ij carries n_i (not n_j).
        tau(i, j) = c_tau * r.ni[i] * chis2 * (r.m[i] / r.m[j]) * b * (2.0 * ai - 3.0 * b * s2) / sq;
      }
      Y += r.ni[j] * chis2 * r.sij(i, j) * b * (3.0 * b * s2 - 4.0 * ai);
      kappa += r.ni[i] * r.ni[j] * (r.m[i] * r.m[j] / (r.m[i] + r.m[j])) * chis2 * r.sij(i, j) * r.sij(i, j) *
               (1.0 + a) * sq;
      pcoll += b * chis2 * r.sij(i, j) * r.ni[i] * r.ni[j] * g[i];
    }
    tau(i, i) = tii;
    rhs[i] = r.ni[i] * g[i] + c_Y * r.m[i] * r.ni[i] * Y;
  }
  kappa *= c_kappa;
  out.p_over_nT = 1.0 + c_p * pcoll / r.n;
  out.tau_star = tau / nuH;

  // --- Kinetic viscosities: sum_j (tau_ij - zeta0/2 delta_ij) eta_j = n_i T_i + Y_i ---
  Eigen::MatrixXd A = tau;
  A.diagonal().array() -= 0.5 * zeta0;
  Eigen::VectorXd etak;
  if (s == 1) {
    etak = rhs / A(0, 0);
  } else if (s == 2) {
    const double det = A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0);
    etak.resize(2);
    etak << (A(1, 1) * rhs[0] - A(0, 1) * rhs[1]) / det, (A(0, 0) * rhs[1] - A(1, 0) * rhs[0]) / det;
  } else {
    etak = A.fullPivLu().solve(rhs);
  }
  if (!etak.allFinite())
    throw std::domain_error("enskog: the kinetic-viscosity system (tau - zeta0/2) eta = n T + Y is singular");
  double etac = 0.0;
  for (int i = 0; i < s; ++i)
    for (int j = 0; j < s; ++j)
      etac += r.ni[j] * r.chi(i, j) * r.sij(i, j) * r.sij(i, j) * r.sij(i, j) * r.mu(j, i) * (1.0 + r.alpha(i, j)) *
              etak[i];
  etac = c_etac * etac + 0.6 * kappa;
  const double eta_k = etak.sum();
  const double eta = eta_k + etac;

  // eta* = nu_H eta / (rho v_H^2), with v_H = 1.
  out.eta_k_i_star = etak * (nuH / rho);
  out.eta_kinetic_star = eta_k * nuH / rho;
  out.eta_collisional_star = etac * nuH / rho;
  out.eta_star = eta * nuH / rho;
  out.kappa_star = kappa * nuH / rho;

  // --- Transverse mode (section 6) ---
  if (r.elastic) {
    out.kc_perp = 0.0;
    out.L_vortex_over_sigma12 = std::numeric_limits<double>::infinity();
    out.L_vortex_over_sigma12_dimensional = std::numeric_limits<double>::infinity();
  } else if (!(out.eta_star > 0.0)) {
    // Outside the theory's range (negative total viscosity): every mode grows.
    out.kc_perp = std::numeric_limits<double>::infinity();
    out.L_vortex_over_sigma12 = 0.0;
    out.L_vortex_over_sigma12_dimensional = 0.0;
  } else {
    out.kc_perp = std::sqrt(2.0 * out.zeta0_star / out.eta_star);
    // Eq. (7), d = 3: (5 sqrt(pi)/(4 sqrt 2)) sqrt(eta*/zeta0*) / (n sigma_12^3).
    out.L_vortex_over_sigma12 =
        5.0 * std::sqrt(kPi) / (4.0 * std::sqrt(2.0)) * std::sqrt(out.eta_star / out.zeta0_star) / r.n;
    // Dimensional route in the caller's units: L = 2 pi sqrt(2 eta / (rho zeta^(0))).
    const double time_unit = r.sref * std::sqrt(r.mbar);  // T = 1 in the caller's energy unit
    const double eta_dim = eta * r.mbar / (r.sref * time_unit);
    const double zeta_dim = zeta0 / time_unit;
    double rho_dim = 0.0;
    for (int i = 0; i < s; ++i) rho_dim += r.x[i] * out.n * p.mass[i];
    const double sigma12_dim = r.sref;
    out.L_vortex_over_sigma12_dimensional = 2.0 * kPi * std::sqrt(2.0 * eta_dim / (rho_dim * zeta_dim)) / sigma12_dim;
  }

  // --- Collision rates (absolute, T = 1 in the caller's energy unit) ---
  const Eigen::MatrixXd nu = collision_rates_internal(r, g.data());
  double cpp = 0.0;
  for (int i = 0; i < s; ++i) cpp += r.x[i] * nu.row(i).sum();
  const double time_unit = r.sref * std::sqrt(r.mbar);
  out.collision_rate_T1 = nu / time_unit;
  out.cpp_rate_T1 = cpp / time_unit;
  out.cooling_rate_per_cpp = zeta0 / cpp;
  return out;
}

}  // namespace granmix::theory
