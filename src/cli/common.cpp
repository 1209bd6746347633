#include "common.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "granmix/core/error.hpp"
#include "granmix/core/format.hpp"
#include "granmix/io/json.hpp"

namespace granmix::cli {

theory::MixtureParams to_theory(const core::Mixture& m) {
  theory::MixtureParams p;
  p.mass = m.mass;
  p.diameter = m.diameter;
  p.fraction = m.fraction;
  const int s = m.species();
  p.alpha.resize(s, s);
  for (int i = 0; i < s; ++i)
    for (int j = 0; j < s; ++j) p.alpha(i, j) = m.alpha_ij(i, j);
  p.phi = m.phi;
  return p;
}

core::BoxCount resolve_box(core::Scene& scene) {
  if (scene.box.L_over_L_vortex) {
    theory::Prediction pr;
    try {
      pr = theory::predict(to_theory(scene.mixture));
    } catch (const std::invalid_argument& e) {
      throw core::InputError(e.what());
    }
    if (!std::isfinite(pr.L_vortex_over_sigma12))
      throw core::InputError("box.L_over_L_vortex needs a cooling mixture: with every alpha = 1 L_vortex is infinite; use box.L_over_sigma12 or box.N");
    const double given = *scene.box.L_over_L_vortex;
    const double L = given * pr.L_vortex_over_sigma12;
    scene.box.L_over_L_vortex.reset();
    scene.box.L_over_sigma12 = L;
    if (!scene.box.N) {
      // the box's checks name the key given (they named box.L_over_sigma12, which the user had
      // not set: "box.L_over_sigma12 = 1.097 gives N = 1"; a helper's probe)
      try {
        return core::box_for_side(scene.mixture, L);
      } catch (const core::InputError& e) {
        throw core::InputError("box.L_over_L_vortex = " + core::format_number(given, 10) + " (L/sigma12 = " +
                               core::format_number(L, 10) + ", L_vortex/sigma12 = " +
                               core::format_number(pr.L_vortex_over_sigma12, 10) + "): " + e.what());
      }
    }
  }
  if (scene.box.N) return core::box_for_count(scene.mixture, *scene.box.N);
  return core::box_for_side(scene.mixture, *scene.box.L_over_sigma12);
}

std::string theory_table(const core::Mixture& m, const theory::Prediction& p) {
  std::ostringstream o;
  o << std::setprecision(7);
  const int s = p.s;
  auto row = [&](const std::string& name, const std::string& value, const std::string& unit) {
    o << "  " << std::left << std::setw(28) << name << std::setw(18) << value << unit << "\n";
  };
  auto f = [](double v) { return core::format_number(v, 7); };  // inf prints as "inf"
  o << "Enskog theory (GHD 2007, first Sonine, c_i = 0), d = 3\n";
  o << "mixture: " << s << " species, phi = " << m.phi << "\n";
  for (int i = 0; i < s; ++i)
    o << "  species " << i + 1 << ": m = " << m.mass[i] << ", sigma = " << m.diameter[i] << ", x = " << m.fraction[i]
      << "\n";
  o << "reduced units: mbar = arithmetic mean mass, v_H = sqrt(T/mbar), nu_H = (16 sqrt(pi)/5) n sigma12^2 v_H\n\n";
  row("quantity", "value", "unit");
  row("n sigma12^3", f(p.n_sigma12_cubed), "-");
  for (int i = 0; i < s; ++i)
    for (int j = i; j < s; ++j) row("chi" + std::to_string(i + 1) + std::to_string(j + 1), f(p.chi(i, j)), "-");
  for (int i = 0; i < s; ++i) row("T" + std::to_string(i + 1) + "/T", f(p.gamma(i)), "-");
  if (s >= 2) row("T1/T2", f(p.T1_over_T2), "-");
  row("zeta0*", f(p.zeta0_star), "nu_H");
  row("p/(nT)", f(p.p_over_nT), "-");
  row("eta* (total)", f(p.eta_star), "rho v_H^2 / nu_H");
  row("eta* kinetic", f(p.eta_kinetic_star), "rho v_H^2 / nu_H");
  row("eta* collisional", f(p.eta_collisional_star), "rho v_H^2 / nu_H");
  row("kappa*", f(p.kappa_star), "rho v_H^2 / nu_H");
  row("k_perp^c", f(p.kc_perp), "nu_H / (2 v_H)");
  row("L_vortex/sigma12", p.elastic ? std::string("inf (elastic)") : f(p.L_vortex_over_sigma12), "sigma12");
  row("-dlnT/dC (Haff)", f(p.cooling_rate_per_cpp), "per collision per particle");
  row("cpp rate at T = 1", f(p.cpp_rate_T1), "sqrt(T/m2)/sigma2 units");
  return o.str();
}

std::string theory_json(const theory::Prediction& p) {
  io::JsonObject j;
  j.integer("species", p.s);
  const int s = p.s;
  for (int a = 0; a < s; ++a)
    for (int b = a; b < s; ++b) j.num("chi" + std::to_string(a + 1) + std::to_string(b + 1), p.chi(a, b));
  std::vector<double> g(p.gamma.data(), p.gamma.data() + p.gamma.size());
  j.array("T_i_over_T", g);
  j.num("T1_over_T2", p.T1_over_T2);
  j.num("zeta0_star", p.zeta0_star);
  j.num("eta_star", p.eta_star);
  j.num("eta_kinetic_star", p.eta_kinetic_star);
  j.num("eta_collisional_star", p.eta_collisional_star);
  j.num("kappa_star", p.kappa_star);
  j.num("p_over_nT", p.p_over_nT);
  j.num("kc_perp", p.kc_perp);
  j.num("L_vortex_over_sigma12", p.L_vortex_over_sigma12);  // null when infinite (elastic)
  j.boolean("L_vortex_infinite", !std::isfinite(p.L_vortex_over_sigma12));
  j.num("n_sigma12_cubed", p.n_sigma12_cubed);
  j.num("cooling_rate_per_cpp", p.cooling_rate_per_cpp);
  j.num("cpp_rate_T1", p.cpp_rate_T1);
  j.integer("hcs_iterations", p.hcs_iterations);
  j.num("hcs_residual", p.hcs_residual);
  j.boolean("hcs_converged", p.hcs_converged);
  return j.str();
}

}  // namespace granmix::cli
