#pragma once
/// \file enskog.hpp
/// Revised Enskog theory of an s-species mixture of smooth inelastic hard spheres in d = 3:
/// homogeneous cooling state (HCS), Navier–Stokes shear and bulk viscosity in the first Sonine
/// approximation with c_i = 0 (Garzó, Dufty & Hrenya, PRE 76, 031303/031304 (2007)), and the
/// critical length for the vortex (transverse shear) instability (Mitrano, Garzó & Hrenya,
/// PRE 89, 020201(R) (2014), Eqs. 6–7). Formulas: shared/reference/theory.md.
///
/// Numbers in, numbers out: no particles, no engines, Eigen only.
/// Units are the caller's (masses, diameters as given); every starred output is dimensionless in
/// the paper's reduced units (mbar = arithmetic mean mass, v_H = sqrt(T/mbar),
/// nu_H = (16 sqrt(pi)/5) n sigma_12^2 v_H, with sigma_12 = sigma_ref: (sigma_1+sigma_2)/2 for
/// s >= 2, sigma_1 for s = 1).
#include <Eigen/Dense>
#include <limits>
#include <string>
#include <vector>

namespace granmix::theory {

/// Theory input: s species. Validated by predict(), chi_bmcsl(), cooling_rates() and collision_rates()
/// (throws std::invalid_argument with the field name, value and allowed range: phi in (0, 0.64),
/// alpha_ij in (0, 1] and symmetric (to 1e-12), masses and diameters > 0 and finite, fractions in (0, 1)
/// summing to 1 (to 1e-10) for s >= 2, fraction = {1} for s = 1). For s > 2, mbar is sum_i m_i / s and
/// sigma_12 = (sigma_1 + sigma_2)/2, so starred eta*, zeta0*, kappa*, tau* depend on that reference choice
/// (as sqrt(mbar)); L_vortex/sigma12, kc_perp, gamma, p/(nT) and cooling_rate_per_cpp do not depend on mbar.
struct MixtureParams {
  std::vector<double> mass;
  std::vector<double> diameter;
  std::vector<double> fraction;
  Eigen::MatrixXd alpha;  ///< s x s
  double phi = 0.1;

  /// Binary shorthand with m_2 = sigma_2 = 1 (m_1 = mass_ratio, sigma_1 = size_ratio). Throws
  /// std::invalid_argument for x1 outside (0, 1) or a non-positive ratio; phi and alpha are checked by predict().
  static MixtureParams binary(double x1, double mass_ratio, double size_ratio, double phi, double alpha11,
                              double alpha22, double alpha12);
  static MixtureParams binary(double x1, double mass_ratio, double size_ratio, double phi, double alpha) {
    return binary(x1, mass_ratio, size_ratio, phi, alpha, alpha, alpha);
  }
  static MixtureParams monodisperse(double phi, double alpha);
  int species() const { return static_cast<int>(mass.size()); }
};

/// Everything the theory predicts for one mixture.
struct Prediction {
  int s = 0;
  double n = 0;                 ///< number density, 1/length^3
  double n_sigma12_cubed = 0;   ///< n sigma_12^3
  double xi2 = 0;               ///< (pi/6) sum n_k sigma_k^2, 1/length (xi2 R_ij is the dimensionless BMCSL variable)
  Eigen::MatrixXd chi;          ///< chi_ij at contact (BMCSL)
  Eigen::VectorXd gamma;        ///< T_i / T in the HCS (sum x_i gamma_i = 1)
  double T1_over_T2 = 1;        ///< gamma_1/gamma_2 (1 for s = 1)
  double zeta0_star = 0;        ///< zeta^(0) / nu_H
  Eigen::VectorXd zeta_i_star;  ///< partial cooling rates / nu_H at the HCS gamma (all equal to zeta0_star)
  double p_over_nT = 1;         ///< hydrostatic pressure / (n T)
  Eigen::MatrixXd tau_star;     ///< collision frequencies tau_ij / nu_H (theory.md §4)
  Eigen::VectorXd eta_k_i_star; ///< kinetic shear viscosity of each species, reduced like eta*
  double eta_kinetic_star = 0;      ///< sum_i eta_i^k, reduced like eta*
  double eta_collisional_star = 0;  ///< eta^c including its (3/5) kappa term, reduced like eta*
  double eta_star = 0;          ///< nu_H eta / (rho v_H^2)
  double kappa_star = 0;        ///< bulk viscosity, reduced like eta*
  double kc_perp = 0;           ///< sqrt(2 zeta0*/eta*), in the paper's reduced units (length unit 2 v_H / nu_H); 0 when elastic
  /// Eq. (7); inf when elastic. If ever eta* <= 0 (outside the theory's range; never seen for admissible
  /// input on the test grids) every mode is unstable: kc_perp = inf and both L_vortex = 0.
  double L_vortex_over_sigma12 = std::numeric_limits<double>::infinity();
  /// The same from the dimensional route 2 pi sqrt(2 eta/(rho zeta^(0))) / sigma12 (a self-check, agrees to round-off).
  double L_vortex_over_sigma12_dimensional = std::numeric_limits<double>::infinity();
  /// Enskog collision rate nu_ij: collisions per unit time of one particle of species i with
  /// particles of species j, at T = 1 (absolute units: T_i = gamma_i), n_j chi_ij sigma_ij^2 sqrt(8 pi (T_i/m_i + T_j/m_j)).
  Eigen::MatrixXd collision_rate_T1;
  /// cpp per unit time at T = 1: sum_ij x_i nu_ij (each collision counted once per partner).
  double cpp_rate_T1 = 0;
  /// Haff cooling per collision per particle: -d ln T / dC = zeta^(0) / (sum_ij x_i nu_ij).
  double cooling_rate_per_cpp = 0;
  /// HCS root-finding diagnostics. hcs_residual = (max_i zeta_i - min_i zeta_i) / max(zeta^(0),
  /// max_i sum_j |term_ij|) at the returned gamma (0 for s = 1 or elastic): the spread relative to
  /// the scale of the zeta_i's round-off, the gross rates (their terms nearly cancel where a much
  /// heavier species heats a light one; elsewhere that scale is zeta^(0)'s order). s = 2: bracketed safeguarded Newton in ln(T1/T2), always
  /// converges. s > 2: damped Newton, then pseudo-transient continuation as a fallback; if both fail the
  /// best point is returned with hcs_converged = false (no exception).
  int hcs_iterations = 0;
  double hcs_residual = 0;
  bool hcs_converged = true;
  bool elastic = false;  ///< every alpha_ij == 1: zeta0* = 0, gamma = 1, kc_perp = 0, L_vortex = inf

  /// Growth rate of the scaled transverse mode, s_perp(k) = zeta0* - eta* k^2 / 2 (k in the paper's reduced units).
  double s_perp(double k) const { return zeta0_star - 0.5 * eta_star * k * k; }
  /// The paper's reduced wave number (conjugate to ell = (nu_H / (2 v_H)) r) of a dimensional wave number k:
  /// k_reduced = k * 2 v_H / nu_H = (k sigma12) * 5 / (8 sqrt(pi) n sigma12^3).
  /// For the lowest mode of a periodic box of side L pass k sigma12 = 2 pi / (L/sigma12).
  double reduced_k(double k_times_sigma12) const;
};

/// BMCSL pair correlation at contact chi_ij (theory.md §2). d = 3.
Eigen::MatrixXd chi_bmcsl(const MixtureParams& p);

/// Partial cooling rates zeta_i (absolute, 1/time, in the caller's mass/length units with energy in the
/// unit of T_i) at given absolute partial temperatures T_i (theory.md section 3). Validates p and T_i > 0.
Eigen::VectorXd cooling_rates(const MixtureParams& p, const Eigen::VectorXd& T_i);

/// Enskog collision rates nu_ij (absolute, 1/time) at given absolute partial temperatures T_i:
/// nu_ij = n_j chi_ij sigma_ij^2 sqrt(8 pi (T_i/m_i + T_j/m_j)).
Eigen::MatrixXd collision_rates(const MixtureParams& p, const Eigen::VectorXd& T_i);

/// How the HCS temperature ratios are found (see hcs_temperature_ratios). Default is what predict() uses.
enum class HcsStrategy {
  Default,           ///< s = 2: bracketed safeguarded Newton in ln(T1/T2); s > 2: Newton, then the fallbacks
  LineSearchNewton,  ///< (any s >= 2) the s > 2 fallback chain without the plain-Newton first stage
  Continuation,      ///< (any s >= 2) pseudo-transient continuation + line-search Newton only
};

/// HCS temperature ratios gamma_i = T_i/T (sum x_i gamma_i = 1) with a chosen strategy; the non-default
/// strategies exist so that the fallback paths can be tested. Validates like predict().
Eigen::VectorXd hcs_temperature_ratios(const MixtureParams& p, HcsStrategy strategy = HcsStrategy::Default,
                                       int* iterations = nullptr, bool* converged = nullptr);

/// The full prediction. Throws std::invalid_argument for non-physical input, and std::domain_error if the
/// kinetic-viscosity system is singular (never observed for admissible input).
Prediction predict(const MixtureParams& p);

}  // namespace granmix::theory
