// On-device Fourier mode sums (kernels/modes.hpp) against the host reference analysis::exact_modes
// and analysis::thermal_state, on every enabled backend, for a random three-species state.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "granmix/analysis/spectra.hpp"
#include "granmix/core/rng.hpp"
#include "kernels/modes.hpp"
#include "test_backend.hpp"

namespace {
namespace an = granmix::analysis;
using Vec = Kokkos::View<double*, TestMemSpace>;

Vec put(const std::vector<double>& src, const char* label) {
  Vec v(std::string(label), src.size());
  auto h = Kokkos::create_mirror_view(v);
  for (std::size_t i = 0; i < src.size(); ++i) h(i) = src[i];
  Kokkos::deep_copy(v, h);
  return v;
}
}  // namespace

TEST(KernelModes, DeviceModesEqualExactModes) {
  const int n = 10007, S = 3;
  const double L = 7.5, c = 0.37;  // c: the velocity completion u = v + a c
  granmix::core::Rng rng(2024);
  const std::vector<double> mass = {4.0, 1.0, 0.25};
  std::vector<double> x(n), y(n), z(n), vx(n), vy(n), vz(n), ax(n), ay(n), az(n), ux(n), uy(n), uz(n);
  std::vector<int> species(n);
  for (int i = 0; i < n; ++i) {
    // Some positions outside [0, L): both routes wrap them (periodic phases).
    x[i] = (1.2 * rng.uniform() - 0.1) * L;
    y[i] = rng.uniform() * L;
    z[i] = (3.0 * rng.uniform() - 1.0) * L;
    species[i] = static_cast<int>(rng.below(S));
    const double sd = 1.0 / std::sqrt(mass[species[i]]);
    vx[i] = sd * rng.normal() + 0.05;  // a small drift: V != 0 in the thermal sums
    vy[i] = sd * rng.normal();
    vz[i] = sd * rng.normal();
    ax[i] = rng.normal();
    ay[i] = rng.normal();
    az[i] = rng.normal();
    ux[i] = vx[i] + ax[i] * c;
    uy[i] = vy[i] + ay[i] * c;
    uz[i] = vz[i] + az[i] * c;
  }
  // The recorder's vectors for 16 shells (|n_a| up to 4) plus a few with negative components.
  std::vector<an::WaveVector> vecs = an::ModeRecorder(16, L, n).vectors();
  vecs.push_back({-3, 2, -1});
  vecs.push_back({0, -4, 4});
  std::vector<int> flat;
  for (const auto& v : vecs) flat.insert(flat.end(), {v.nx, v.ny, v.nz});
  const int nv = static_cast<int>(vecs.size());

  Kokkos::View<int*, TestMemSpace> dsp("species", n);
  {
    auto h = Kokkos::create_mirror_view(dsp);
    for (int i = 0; i < n; ++i) h(i) = species[i];
    Kokkos::deep_copy(dsp, h);
  }
  const auto dvec = granmix::kernels::make_mode_vectors<TestMemSpace>(flat.data(), nv);
  EXPECT_EQ(dvec.max_power, 4);
  Vec sums("sums", granmix::kernels::mode_sum_count(nv, S));
  granmix::kernels::mode_sums(TestExecSpace(), put(x, "x"), put(y, "y"), put(z, "z"), put(vx, "vx"), put(vy, "vy"),
                              put(vz, "vz"), put(ax, "ax"), put(ay, "ay"), put(az, "az"), c, dsp, put(mass, "mass"), L,
                              dvec, sums);
  TestExecSpace().fence();
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sums);

  an::ParticlesView p;
  p.N = n;
  p.L = L;
  p.x = x.data();
  p.y = y.data();
  p.z = z.data();
  p.vx = ux.data();
  p.vy = uy.data();
  p.vz = uz.data();
  p.species = species.data();
  p.mass = mass.data();
  p.s = S;
  const auto ref = an::exact_modes(p, vecs);
  // Tolerance: both routes sum the same N terms (phases accurate to a few ulp each: the host's
  // polynomial exp(-2 pi i u) against sin/cos here, the same power-by-multiplication) in different
  // orders. The round-off of such a sum is a random walk of ~eps |term| per addition, about
  // eps sqrt(N) x rms(term) ~ 2e-14 x rms(term), against the sum's own size, about
  // sqrt(N) x rms(term) for random phases: so compare each component to 1e-12 relative to
  // sqrt(sum_j |term_j|^2), the expected modulus of a random-phase sum (a 1e-12 bound on the
  // relative error wherever the mode is not accidentally tiny, with a margin of ~100).
  double s2p = 0, s2n = static_cast<double>(n);
  for (int i = 0; i < n; ++i) {
    const double m = mass[species[i]];
    s2p += m * m * (ux[i] * ux[i] + uy[i] * uy[i] + uz[i] * uz[i]);
  }
  const double tol_p = 1e-12 * std::sqrt(s2p), tol_n = 1e-12 * std::sqrt(s2n);
  for (int v = 0; v < nv; ++v) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(h(8 * v + 2 * a), ref[v].p[a].real(), tol_p) << "vector " << v << " axis " << a;
      EXPECT_NEAR(h(8 * v + 2 * a + 1), ref[v].p[a].imag(), tol_p) << "vector " << v << " axis " << a;
    }
    EXPECT_NEAR(h(8 * v + 6), ref[v].density.real(), tol_n) << "vector " << v;
    EXPECT_NEAR(h(8 * v + 7), ref[v].density.imag(), tol_n) << "vector " << v;
  }

  // Thermal sums: counts exact; T_i, T and norm from thermal_state_from_sums against the two-pass
  // host thermal_state: positive sums of ~3000 terms reordered (~n eps ~ 2e-12 relative at worst),
  // plus the one-pass cancellation eps |V|^2 / <|v - V|^2> (negligible here).
  const unsigned t0 = granmix::kernels::mode_thermal_offset(nv);
  std::vector<std::int64_t> Ni(S);
  std::vector<double> mv2(S);
  std::vector<std::array<double, 3>> mv(S);
  for (int s = 0; s < S; ++s) {
    Ni[s] = static_cast<std::int64_t>(h(t0 + 5 * s) + 0.5);
    mv2[s] = h(t0 + 5 * s + 1);
    mv[s] = {h(t0 + 5 * s + 2), h(t0 + 5 * s + 3), h(t0 + 5 * s + 4)};
  }
  const auto th = an::thermal_state_from_sums(mass, Ni, mv2, mv);
  const auto th_ref = an::thermal_state(p);
  for (int s = 0; s < S; ++s) {
    EXPECT_EQ(Ni[s], th_ref.N_i[s]);
    EXPECT_NEAR(th.T_i[s], th_ref.T_i[s], 5e-12 * th_ref.T_i[s]) << "species " << s;
  }
  EXPECT_NEAR(th.T, th_ref.T, 5e-12 * th_ref.T);
  EXPECT_NEAR(th.norm, th_ref.norm, 5e-12 * th_ref.norm);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(th.V[a], th_ref.V[a], 1e-12);
}

TEST(KernelModes, RejectsZeroAndTooLargeVectors) {
  const int zero[3] = {0, 0, 0};
  EXPECT_THROW(granmix::kernels::make_mode_vectors<TestMemSpace>(zero, 1), granmix::core::InputError);
  const int big[3] = {granmix::kernels::kMaxModePower + 1, 0, 0};
  EXPECT_THROW(granmix::kernels::make_mode_vectors<TestMemSpace>(big, 1), granmix::core::InputError);
}
