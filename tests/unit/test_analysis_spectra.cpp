// Spectra on synthetic fields: planted waves, uncorrelated gases, exact sums vs CIC/FFT, Parseval.
#include <gtest/gtest.h>

#include "granmix/core/error.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

#include "granmix/analysis/spectra.hpp"
#include "granmix/core/rng.hpp"

namespace ga = granmix::analysis;
using granmix::core::Rng;
using granmix::core::Snapshot;

namespace {
constexpr double kPi = 3.14159265358979323846;

/// Uniform random positions, Maxwellian velocities at partial temperature T[s] (variance T/m per component).
/// Species s has fraction x[s]; velocities are NOT shifted to zero total momentum (the normalisation uses V).
Snapshot gas(std::size_t N, double L, const std::vector<double>& mass, const std::vector<double>& x,
             const std::vector<double>& T, std::uint64_t seed) {
  Rng rng(seed);
  Snapshot s;
  s.L = L;
  s.mass = mass;
  s.diameter.assign(mass.size(), 1.0);
  for (std::size_t j = 0; j < N; ++j) {
    double u = rng.uniform(), acc = 0;
    int sp = static_cast<int>(mass.size()) - 1;
    for (std::size_t i = 0; i < x.size(); ++i) {
      acc += x[i];
      if (u < acc) {
        sp = static_cast<int>(i);
        break;
      }
    }
    s.species.push_back(sp);
    s.x.push_back(L * rng.uniform());
    s.y.push_back(L * rng.uniform());
    s.z.push_back(L * rng.uniform());
    const double sd = std::sqrt(T[static_cast<std::size_t>(sp)] / mass[static_cast<std::size_t>(sp)]);
    s.vx.push_back(sd * rng.normal());
    s.vy.push_back(sd * rng.normal());
    s.vz.push_back(sd * rng.normal());
  }
  return s;
}

int find(const std::vector<ga::WaveVector>& v, ga::WaveVector w) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v[i] == w) return static_cast<int>(i);
  return -1;
}
}  // namespace

TEST(AnalysisShells, LowestShellsAndVectorCounts) {
  EXPECT_EQ(ga::lowest_shells(7), (std::vector<int>{1, 2, 3, 4, 5, 6, 8}));  // 7 is not a sum of 3 squares
  // Half-space counts (one of each +- pair): full counts 6, 12, 8, 6, 24, 24.
  const int half[] = {3, 6, 4, 3, 12, 12};
  for (int n2 = 1; n2 <= 6; ++n2) EXPECT_EQ(static_cast<int>(ga::shell_vectors(n2).size()), half[n2 - 1]);
  EXPECT_TRUE(ga::shell_vectors(7).empty());
}

TEST(AnalysisShells, PolarisationsAreOrthonormalRightHanded) {
  for (const auto& n : {ga::WaveVector{0, 1, 0}, ga::WaveVector{1, 1, 0}, ga::WaveVector{1, -1, 1},
                        ga::WaveVector{2, 1, 0}, ga::WaveVector{0, 0, 1}}) {
    const auto k = ga::unit_vector(n);
    const auto e = ga::polarisations(n);
    auto dot = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
      return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    };
    // exact up to rounding: 1e-14
    EXPECT_NEAR(dot(e[0], e[0]), 1.0, 1e-14);
    EXPECT_NEAR(dot(e[1], e[1]), 1.0, 1e-14);
    EXPECT_NEAR(dot(e[0], e[1]), 0.0, 1e-14);
    EXPECT_NEAR(dot(e[0], k), 0.0, 1e-14);
    EXPECT_NEAR(dot(e[1], k), 0.0, 1e-14);
    const std::array<double, 3> cross{e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2],
                                      e[0][0] * e[1][1] - e[0][1] * e[1][0]};
    EXPECT_NEAR(dot(cross, k), 1.0, 1e-14);
  }
  const auto e = ga::polarisations({0, 1, 0});
  EXPECT_DOUBLE_EQ(e[0][0], 1.0);  // the documented choice: e1 = x for k along y
}

TEST(AnalysisSpectra, FastPhasesMatchDirectSums) {
  // The per-axis polynomial phases and their powers against std::cos/std::sin, including positions outside
  // [0, L). Tolerance 1e-12 relative to sum_j |w_j|: the phase is accurate to a few ulp and powers up to 2
  // add a few more; sums of 500 terms lose at most ~500 ulp.
  Snapshot s = gas(500, 7.3, {1.0, 3.0}, {0.5, 0.5}, {1.0, 2.0}, 11);
  s.x[0] = -3.1;
  s.y[1] = 9.9;
  s.z[2] = 21.0;
  const auto vecs = ga::shell_vectors(5);
  const auto m = ga::exact_modes(ga::ParticlesView::of(s), vecs);
  for (std::size_t v = 0; v < vecs.size(); ++v) {
    std::complex<double> px{}, n0{};
    double scale = 0;
    for (std::size_t j = 0; j < s.size(); ++j) {
      const double ph = 2 * kPi / s.L * (vecs[v].nx * s.x[j] + vecs[v].ny * s.y[j] + vecs[v].nz * s.z[j]);
      const std::complex<double> e(std::cos(ph), -std::sin(ph));
      px += s.mass[static_cast<std::size_t>(s.species[j])] * s.vx[j] * e;
      if (s.species[j] == 0) n0 += e;
      scale += std::abs(s.mass[static_cast<std::size_t>(s.species[j])] * s.vx[j]);
    }
    EXPECT_LT(std::abs(m[v].p[0] - px), 1e-12 * scale);
    EXPECT_LT(std::abs(m[v].density_species[0] - n0), 1e-12 * 500);
  }
}

TEST(AnalysisSpectra, PlantedShearWaveFoundAtShellOnePolarisationX) {
  const std::size_t N = 20000;
  const double L = 20, A = 0.5, T = 1.0, m = 1.0;
  Snapshot s = gas(N, L, {m}, {1.0}, {T}, 3);
  for (std::size_t j = 0; j < N; ++j) s.vx[j] += A * std::sin(2 * kPi * s.y[j] / L);
  const auto vecs = ga::shell_vectors(1);
  const int iy = find(vecs, {0, 1, 0});
  ASSERT_GE(iy, 0);
  const auto modes = ga::exact_modes(ga::ParticlesView::of(s), vecs);
  // p_x(k) = sum m A sin(k y) e^{-iky} -> N m A (-i/2). Noise: thermal N m^2 T plus the position sampling
  // of the wave, variance N m^2 A^2 / 4 per mode; tolerance 5 standard deviations of their sum.
  const double sig = std::sqrt(N * m * m * (T + A * A / 4));
  const double expect = N * m * A / 2;
  const auto& my = modes[static_cast<std::size_t>(iy)];
  EXPECT_NEAR(my.p[0].imag(), -expect, 5 * sig);
  EXPECT_NEAR(my.p[0].real(), 0.0, 5 * sig);
  const auto w = ga::transverse_amplitudes(my);
  EXPECT_NEAR(std::abs(w[0]), expect, 5 * sig);      // polarisation e1 = x
  EXPECT_LT(std::abs(w[1]), 5 * std::sqrt(N * m * m * T));  // e2 = -z: thermal noise only
  EXPECT_LT(std::abs(ga::longitudinal(my)), 5 * std::sqrt(N * m * m * T));
  // The other shell-1 vectors see noise only (thermal + sampling of the wave, variance <= N m^2 A^2/2).
  for (std::size_t v = 0; v < vecs.size(); ++v) {
    if (static_cast<int>(v) == iy) continue;
    for (int a = 0; a < 3; ++a)
      EXPECT_LT(std::abs(modes[v].p[static_cast<std::size_t>(a)]), 5 * std::sqrt(N * m * m * (T + A * A / 2)));
  }
  // Shell spectrum: shell 1 carries the wave, E_perp(1) ~ (N m A/2)^2 / (6 norm) >> the higher shells (~ 1;
  // factor 10 is far below the expected ~ N A^2/24 / 1 ~ 200).
  const auto sp = ga::exact_shell_spectrum(ga::ParticlesView::of(s), 4);
  for (std::size_t i = 1; i < sp.n2.size(); ++i) EXPECT_GT(sp.E_perp[0], 10 * sp.E_perp[i]);
}

TEST(AnalysisSpectra, PureLongitudinalWaveHasNoTransversePart) {
  const std::size_t N = 20000;
  const double L = 20, A = 0.5;
  // Cold: the only velocity is the wave u_y = A sin(2 pi y / L), so p(k) at (0, 1, 0) is exactly along k^
  // and its transverse part vanishes to rounding (1e-12 of |p|).
  Snapshot s = gas(N, L, {1.0}, {1.0}, {0.0}, 5);
  for (std::size_t j = 0; j < N; ++j) s.vy[j] = A * std::sin(2 * kPi * s.y[j] / L);
  const auto modes = ga::exact_modes(ga::ParticlesView::of(s), {{0, 1, 0}});
  const auto t = ga::transverse(modes[0]);
  const double l = std::abs(ga::longitudinal(modes[0]));
  EXPECT_NEAR(l, N * A / 2, 5 * std::sqrt(N * A * A / 4.0));  // 5 sigma of the sampling noise
  for (const auto& c : t) EXPECT_LT(std::abs(c), 1e-12 * l);
  // Warm: the transverse part is thermal noise only (5 sigma of sqrt(N m^2 T)).
  Snapshot w = gas(N, L, {1.0}, {1.0}, {1.0}, 6);
  for (std::size_t j = 0; j < N; ++j) w.vy[j] += A * std::sin(2 * kPi * w.y[j] / L);
  const auto mw = ga::exact_modes(ga::ParticlesView::of(w), {{0, 1, 0}});
  for (const auto& a : ga::transverse_amplitudes(mw[0])) EXPECT_LT(std::abs(a), 5 * std::sqrt(double(N)));
}

namespace {
/// Mean and standard error over realisations of the exact shell spectra of an uncorrelated gas.
void check_uncorrelated(const std::vector<double>& mass, const std::vector<double>& x, const std::vector<double>& T) {
  const int R = 200, shells = 4;
  const std::size_t N = 1000;
  std::vector<std::vector<double>> vals(4 + mass.size(), std::vector<double>());
  std::vector<double> sum(static_cast<std::size_t>(shells) * (3 + mass.size()), 0.0),
      sum2(static_cast<std::size_t>(shells) * (3 + mass.size()), 0.0);
  const std::size_t F = 3 + mass.size();
  for (int r = 0; r < R; ++r) {
    const Snapshot s = gas(N, 10.0, mass, x, T, 1000 + static_cast<std::uint64_t>(r));
    const auto sp = ga::exact_shell_spectrum(ga::ParticlesView::of(s), shells);
    for (std::size_t i = 0; i < static_cast<std::size_t>(shells); ++i) {
      std::vector<double> e{sp.E_perp[i], sp.E_par[i], sp.E_density[i]};
      for (std::size_t q = 0; q < mass.size(); ++q) e.push_back(sp.E_species[q][i]);
      for (std::size_t f = 0; f < F; ++f) {
        sum[i * F + f] += e[f];
        sum2[i * F + f] += e[f] * e[f];
      }
    }
  }
  for (std::size_t i = 0; i < static_cast<std::size_t>(shells); ++i)
    for (std::size_t f = 0; f < F; ++f) {
      const double mean = sum[i * F + f] / R;
      const double var = sum2[i * F + f] / R - mean * mean;
      const double se = std::sqrt(var / R);
      // 4 standard errors (4 shells x (3 + species) fields: 16 checks for one species, 20 for two; a false
      // alarm has probability ~ 20 x 6.3e-5 ~ 1e-3); the O(1/N) bias of the
      // V-subtracted normalisation (~1e-3) is far inside. se itself is ~0.03 for shell 1 (1/sqrt(6 R)).
      EXPECT_NEAR(mean, 1.0, 4 * se) << "shell " << i << " field " << f;
      EXPECT_LT(se, 0.1);
    }
}
}  // namespace

TEST(AnalysisSpectra, UncorrelatedMonodisperseGasGivesOne) { check_uncorrelated({1.0}, {1.0}, {1.0}); }

TEST(AnalysisSpectra, UncorrelatedBinaryGasUnequalMassesAndTemperaturesGivesOne) {
  // m1/m2 = 4, x1 = 0.3, T1/T2 = 1.4/0.9: N mbar T would be off by sum x_i m_i T_i / (mbar T) = 1.68.
  check_uncorrelated({4.0, 1.0}, {0.3, 0.7}, {1.4, 0.9});
}

TEST(AnalysisSpectra, ExactSumsAndFftAgreeToCicError) {
  const std::size_t N = 5000;
  const int M = 64;
  const Snapshot s = gas(N, 12.0, {2.0, 1.0}, {0.4, 0.6}, {1.2, 1.0}, 21);
  const auto view = ga::ParticlesView::of(s);
  ga::GridSpectrum grid(M);
  grid.compute(view);
  std::vector<ga::WaveVector> vecs;
  for (int n2 : ga::lowest_shells(4))
    for (const auto& v : ga::shell_vectors(n2)) vecs.push_back(v);
  vecs.push_back({0, -1, -1});  // a vector stored as the conjugate of its mirror
  const auto exact = ga::exact_modes(view, vecs);
  double w2p = 0, w2n = static_cast<double>(N);
  std::vector<double> w2s(2, 0.0);
  for (std::size_t j = 0; j < N; ++j) {
    const double m = s.mass[static_cast<std::size_t>(s.species[j])];
    w2p += m * m * (s.vx[j] * s.vx[j] + s.vy[j] * s.vy[j] + s.vz[j] * s.vz[j]) / 3;
    w2s[static_cast<std::size_t>(s.species[j])] += 1;
  }
  for (std::size_t v = 0; v < vecs.size(); ++v) {
    const auto g = grid.mode(vecs[v]);
    // After dividing by W, one particle's CIC phase has relative error at most sum_a theta_a^2/12 (+ O(theta^3),
    // theta_a = 2 pi n_a / M); independent particles add in quadrature, so |exact - grid| <~ eps sqrt(sum w_j^2).
    // Tolerance 3 eps sqrt(sum w^2) (the rms is ~ 0.4 eps: a wide margin for the max over ~100 comparisons).
    double eps = 0;
    for (int na : {vecs[v].nx, vecs[v].ny, vecs[v].nz}) {
      const double th = 2 * kPi * na / M;
      eps += th * th / 12 * (1 + std::abs(th));
    }
    for (int a = 0; a < 3; ++a)
      EXPECT_LT(std::abs(g.p[static_cast<std::size_t>(a)] - exact[v].p[static_cast<std::size_t>(a)]),
                3 * eps * std::sqrt(w2p))
          << v;
    EXPECT_LT(std::abs(g.density - exact[v].density), 3 * eps * std::sqrt(w2n));
    for (std::size_t q = 0; q < 2; ++q)
      EXPECT_LT(std::abs(g.density_species[q] - exact[v].density_species[q]), 3 * eps * std::sqrt(w2s[q]));
  }
}

TEST(AnalysisSpectra, ParsevalHoldsForTheGriddedField) {
  const Snapshot s = gas(3000, 9.0, {1.0, 5.0}, {0.5, 0.5}, {1.0, 1.0}, 8);
  ga::GridSpectrum grid(32);
  grid.compute(ga::ParticlesView::of(s));
  ASSERT_EQ(grid.parseval_real().size(), 6u);  // m v_a (3), number, two species
  for (std::size_t f = 0; f < 6; ++f) {
    // Both sides are sums of 32^3 positive squares: their rounding is bounded by M^3 eps = 7.3e-12
    // relative (the FFT's own, ~eps log2(M^3) per term, is far below). 1e-11 covers that bound.
    std::printf("Parseval field %zu: Fourier / real - 1 = %.2e\n", f,
                grid.parseval_fourier()[f] / grid.parseval_real()[f] - 1.0);
    EXPECT_NEAR(grid.parseval_fourier()[f] / grid.parseval_real()[f], 1.0, 1e-11) << f;
  }
}

TEST(AnalysisSpectra, GriddedUncorrelatedGasIsOneWithShotNoiseDeconvolution) {
  const std::size_t N = 20000;
  const Snapshot s = gas(N, 15.0, {1.0}, {1.0}, {1.0}, 9);
  ga::GridSpectrum grid(32);
  const auto sp = grid.compute(ga::ParticlesView::of(s), ga::Deconvolution::shot_noise);
  ASSERT_EQ(sp.n2.front(), 1);
  ASSERT_EQ(sp.n2.back(), 225);  // (M/2 - 1)^2
  double wsum = 0, wperp = 0, wpar = 0, wden = 0;
  for (std::size_t i = 0; i < sp.n2.size(); ++i) {
    const double c = sp.count[i];
    // per shell: E_perp averages c exponentials of mean 1 (c/2 independent +- pairs x 2 polarisations), so its
    // sd is 1/sqrt(c); E_par and E_density sqrt(2/c). 6 sd per shell (about 220 shells x 3 checks).
    // Below c = 36 (E_perp) and c = 72 (E_par, E_density) 6 sd exceed 1, so there only the upper
    // side binds (a spectrum can not be negative); the pooled check below covers those shells too.
    if (c >= 24) {
      EXPECT_NEAR(sp.E_perp[i], 1.0, 6 / std::sqrt(c)) << sp.n2[i];
      EXPECT_NEAR(sp.E_par[i], 1.0, 6 * std::sqrt(2 / c)) << sp.n2[i];
      EXPECT_NEAR(sp.E_density[i], 1.0, 6 * std::sqrt(2 / c)) << sp.n2[i];
    }
    wsum += c;
    wperp += c * sp.E_perp[i];
    wpar += c * sp.E_par[i];
    wden += c * sp.E_density[i];
  }
  // Over all ~M^3 pi/6 vectors: 4 sd of the pooled mean. Without the aliasing correction the high shells
  // would sit at (1 - 2/3 sin^2)/sinc^4 per axis, up to ~ 2.5 at the corner: the test separates the two.
  EXPECT_NEAR(wperp / wsum, 1.0, 4 / std::sqrt(wsum));
  EXPECT_NEAR(wpar / wsum, 1.0, 4 * std::sqrt(2 / wsum));
  EXPECT_NEAR(wden / wsum, 1.0, 4 * std::sqrt(2 / wsum));
}

TEST(AnalysisSpectra, ModeRecordMatchesShellSpectrum) {
  Snapshot s = gas(2000, 10.0, {3.0, 1.0}, {0.5, 0.5}, {1.1, 0.9}, 13);
  s.cpp = 42;
  s.tau = 7;
  const auto sp = ga::exact_shell_spectrum(ga::ParticlesView::of(s), 4);
  const ga::ModeRecorder rec(4, s.L, static_cast<std::int64_t>(s.size()));
  const auto r = rec.record(s);
  const auto series = rec.make_series();
  EXPECT_EQ(series.vectors.size(), 16u);
  EXPECT_EQ(r.w_perp.size(), 32u);
  EXPECT_EQ(r.cpp, 42);
  EXPECT_EQ(r.tau, 7);
  for (std::size_t i = 0; i < 4; ++i) {
    // the same sums, two code paths: equal to rounding (1e-12)
    EXPECT_NEAR(r.E_perp[i], sp.E_perp[i], 1e-12 * sp.E_perp[i]);
    EXPECT_NEAR(r.E_par[i], sp.E_par[i], 1e-12 * sp.E_par[i]);
    EXPECT_NEAR(r.E_density[i], sp.E_density[i], 1e-12 * sp.E_density[i]);
  }
  EXPECT_NEAR(r.norm, sp.thermal.norm, 1e-12 * r.norm);
  EXPECT_THROW(ga::ModeRecorder(4, 11.0, 2000).record(s), granmix::core::InputError);
}
