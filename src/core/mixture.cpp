#include "granmix/core/mixture.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <string>

#include "granmix/core/error.hpp"
#include "granmix/core/format.hpp"

namespace granmix::core {

namespace {
constexpr double kPi = 3.14159265358979323846;

std::string fmt(double v) { return format_number(v, 10); }

[[noreturn]] void fail(const std::string& field, double value, const std::string& range) {
  throw InputError(field + " = " + fmt(value) + " is outside the allowed range " + range);
}
}  // namespace

Mixture Mixture::binary(double x1, double mass_ratio, double size_ratio, double phi, double a11,
                        double a22, double a12) {
  // (x1 <= 2^-54 leaves 1 - x1 = 1 in double precision: species 2 would be all of the mixture)
  if (!(x1 > 0.0 && x1 < 1.0 && 1.0 - x1 < 1.0)) fail("mixture.x1", x1, "(0, 1), above 5.6e-17 (where 1 - x1 rounds to 1)");
  if (!(mass_ratio >= 1.0 / kScaleMax && mass_ratio <= kScaleMax)) fail("mixture.mass_ratio", mass_ratio, "[1e-100, 1e100]");
  if (!(size_ratio >= 1.0 / kScaleMax && size_ratio <= kScaleMax)) fail("mixture.size_ratio", size_ratio, "[1e-100, 1e100]");
  if (!(a11 > 0.0 && a11 <= 1.0)) fail("mixture.alpha11", a11, "(0, 1]");
  if (!(a22 > 0.0 && a22 <= 1.0)) fail("mixture.alpha22", a22, "(0, 1]");
  if (!(a12 > 0.0 && a12 <= 1.0)) fail("mixture.alpha12", a12, "(0, 1]");
  Mixture m;
  m.mass = {mass_ratio, 1.0};
  m.diameter = {size_ratio, 1.0};
  m.fraction = {x1, 1.0 - x1};
  m.alpha = {a11, a12, a12, a22};
  m.phi = phi;
  m.validate();
  return m;
}

Mixture Mixture::monodisperse(double phi, double alpha) {
  Mixture m;
  m.mass = {1.0};
  m.diameter = {1.0};
  m.fraction = {1.0};
  m.alpha = {alpha};
  m.phi = phi;
  m.validate();
  return m;
}

double Mixture::mbar() const {
  return std::accumulate(mass.begin(), mass.end(), 0.0) / static_cast<double>(mass.size());
}

double Mixture::number_density() const {
  double m3 = 0.0;
  for (int i = 0; i < species(); ++i) m3 += fraction[i] * std::pow(diameter[i], 3);
  return 6.0 * phi / (kPi * m3);
}

double Mixture::n_sigma_ref3() const { return number_density() * std::pow(sigma_ref(), 3); }

bool Mixture::elastic() const {
  return std::all_of(alpha.begin(), alpha.end(), [](double a) { return a == 1.0; });
}

void Mixture::validate() const {
  const std::size_t s = mass.size();
  if (s == 0) throw InputError("mixture: at least one species is required");
  if (diameter.size() != s || fraction.size() != s)
    throw InputError("mixture: masses, diameters and fractions must have the same length (got " +
                     std::to_string(s) + ", " + std::to_string(diameter.size()) + ", " +
                     std::to_string(fraction.size()) + ")");
  if (alpha.size() != s * s)
    throw InputError("mixture.alpha: expected an " + std::to_string(s) + "x" + std::to_string(s) +
                     " restitution matrix, got " + std::to_string(alpha.size()) + " entries");
  double sum = 0.0;
  for (std::size_t i = 0; i < s; ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    if (!(mass[i] >= 1.0 / kScaleMax && mass[i] <= kScaleMax)) fail("mixture.masses" + idx, mass[i], "[1e-100, 1e100]");
    if (!(diameter[i] >= 1.0 / kScaleMax && diameter[i] <= kScaleMax))
      fail("mixture.diameters" + idx, diameter[i], "[1e-100, 1e100]");
    if (!(fraction[i] > 0.0 && fraction[i] <= 1.0)) fail("mixture.fractions" + idx, fraction[i], "(0, 1]");
    // with other species beside it, a fraction of 1 means theirs are below double precision
    // (fractions = [1e-300, 1] sums to 1): the theory module would refuse it unnamed
    if (s > 1 && fraction[i] >= 1.0)
      fail("mixture.fractions" + idx, fraction[i], "(0, 1) when there are other species (theirs are below 1e-16 of it)");
    sum += fraction[i];
  }
  // the theory module's tolerance (enskog.cpp, kSumTolerance): 1e-9 here let sums it refuses
  // through, to be refused later as "enskog: fraction (sum)" without the key's name
  if (std::abs(sum - 1.0) > 1e-10)
    throw InputError("mixture.fractions sum to " + fmt(sum) + "; they must sum to 1 (within 1e-10)");
  for (std::size_t i = 0; i < s; ++i)
    for (std::size_t j = 0; j < s; ++j) {
      const double a = alpha[i * s + j];
      const std::string name = "mixture.alpha" + std::to_string(i + 1) + std::to_string(j + 1);
      if (!(a > 0.0 && a <= 1.0)) fail(name, a, "(0, 1]");
      if (a != alpha[j * s + i])
        throw InputError("mixture.alpha: the restitution matrix must be symmetric (alpha" + std::to_string(i + 1) +
                         std::to_string(j + 1) + " = " + fmt(a) + " but alpha" + std::to_string(j + 1) +
                         std::to_string(i + 1) + " = " + fmt(alpha[j * s + i]) + ")");
    }
  if (!(phi >= kPhiMin && phi < kPhiRandomClosePacking))
    fail("mixture.phi", phi, "[1e-100, 0.64) (0.64 is random close packing)");
}

namespace {
BoxCount split(const Mixture& m, double L, std::int64_t N) {
  BoxCount b;
  b.L = L;
  b.N = N;
  const int s = m.species();
  b.N_i.assign(static_cast<std::size_t>(s), 0);
  std::vector<std::pair<double, int>> rem;
  std::int64_t assigned = 0;
  for (int i = 0; i < s; ++i) {
    const double exact = m.fraction[i] * static_cast<double>(N);
    b.N_i[i] = static_cast<std::int64_t>(std::floor(exact));
    assigned += b.N_i[i];
    rem.emplace_back(exact - std::floor(exact), i);
  }
  std::stable_sort(rem.begin(), rem.end(), [](auto& a, auto& c) { return a.first > c.first; });
  for (std::size_t k = 0; assigned < N; ++k, ++assigned) b.N_i[rem[k % rem.size()].second] += 1;
  // a species with no particle makes no mixture (mixture.x1 = 1e-4 at box.N = 200 went on to the
  // theory of the realised composition and ended in "internal error: enskog: fraction[0] = 0")
  for (int i = 0; i < s; ++i)
    if (b.N_i[i] == 0)
      throw InputError("species " + std::to_string(i + 1) + " (fraction " + fmt(m.fraction[i]) + ", mixture.x1 or mixture.fractions) gets no particle of the box's N = " +
                       std::to_string(N) + " (largest-remainder rounding): raise box.N (or the box; from " +
                       fmt(std::ceil(1.0 / m.fraction[i])) + " particles every box gives it one), or the fraction");
  double vol = 0.0;
  for (int i = 0; i < s; ++i) vol += static_cast<double>(b.N_i[i]) * kPi / 6.0 * std::pow(m.diameter[i], 3);
  b.phi_realised = vol / (L * L * L);
  b.L_over_sigma_ref = L / m.sigma_ref();
  return b;
}
}  // namespace

BoxCount box_for_side(const Mixture& m, double L_over_sigma_ref) {
  if (!(L_over_sigma_ref > 0.0) || !std::isfinite(L_over_sigma_ref))
    fail("box.L_over_sigma12", L_over_sigma_ref, "(0, inf)");
  const double L = L_over_sigma_ref * m.sigma_ref();
  const double Nd = std::round(m.number_density() * L * L * L);
  if (Nd < 2.0)
    throw InputError("box.L_over_sigma12 = " + fmt(L_over_sigma_ref) + " gives N = " + fmt(Nd) +
                     " particles at phi = " + fmt(m.phi) + "; at least 2 are required");
  if (Nd > static_cast<double>(kMaxParticles))
    fail("box.L_over_sigma12", L_over_sigma_ref,
         "giving at most " + std::to_string(kMaxParticles) + " particles (32-bit particle indices)");
  return split(m, L, static_cast<std::int64_t>(Nd));
}

BoxCount box_for_count(const Mixture& m, std::int64_t N) {
  if (N < 2 || N > kMaxParticles)
    fail("box.N", static_cast<double>(N), "[2, " + std::to_string(kMaxParticles) + "] (32-bit particle indices)");
  const double L = std::cbrt(static_cast<double>(N) / m.number_density());
  return split(m, L, N);
}

}  // namespace granmix::core
