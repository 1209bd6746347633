/// \file spectra.cpp
/// Exact Fourier sums for the lowest shells, shell spectra, and on-the-fly mode records.
#include "granmix/analysis/spectra.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>

#include "granmix/core/error.hpp"
#include "granmix/core/format.hpp"
#include "phase.hpp"

namespace granmix::analysis {

namespace {

using core::InputError;

constexpr std::size_t kBlock = 256;  // particles per block: the per-block phase tables stay in L1/L2

/// The hot loop of exact_modes: per block of particles, per-axis phase tables, then one vectorised pass per
/// wave vector. Compiled twice (AVX2 and baseline x86-64), picked at load time by the CPU (GCC target_clones).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
__attribute__((target_clones("avx2", "default")))
#endif
void accumulate_blocks(const ParticlesView& p, const std::vector<WaveVector>& vectors, int P,
                       std::vector<std::array<double, 8>>& acc, std::vector<double>& acc_s) {
  const std::size_t nv = vectors.size();
  const auto Pp = static_cast<std::size_t>(P) + 1;
  // Phase tables per axis and power 0..P, real and imaginary parts, for one block of particles:
  // E[axis][power][re/im][j] = exp(-2 pi i power u_j).
  std::vector<double> tab(3 * Pp * 2 * kBlock);
  auto T = [&](int axis, std::size_t power, int part) {
    return tab.data() + ((static_cast<std::size_t>(axis) * Pp + power) * 2 + static_cast<std::size_t>(part)) * kBlock;
  };
  std::vector<double> wx(kBlock), wy(kBlock), wz(kBlock), ph_re(kBlock), ph_im(kBlock), ind(kBlock);
  const double invL = 1.0 / p.L;
  const double* pos[3] = {p.x, p.y, p.z};
  for (std::size_t j0 = 0; j0 < p.N; j0 += kBlock) {
    const std::size_t B = std::min(kBlock, p.N - j0);
    for (int axis = 0; axis < 3; ++axis) {
      const double* r = pos[axis] + j0;
      double* c0 = T(axis, 0, 0);
      double* s0 = T(axis, 0, 1);
      for (std::size_t j = 0; j < B; ++j) {
        c0[j] = 1.0;
        s0[j] = 0.0;
      }
      if (P >= 1) {
        double* c1 = T(axis, 1, 0);
        double* s1 = T(axis, 1, 1);
#pragma omp simd
        for (std::size_t j = 0; j < B; ++j) detail::unit_phase(r[j] * invL, c1[j], s1[j]);
        for (std::size_t q = 2; q < Pp; ++q) {
          double* cq = T(axis, q, 0);
          double* sq = T(axis, q, 1);
          const double* cp = T(axis, q - 1, 0);
          const double* sp = T(axis, q - 1, 1);
#pragma omp simd
          for (std::size_t j = 0; j < B; ++j) {
            cq[j] = cp[j] * c1[j] - sp[j] * s1[j];
            sq[j] = cp[j] * s1[j] + sp[j] * c1[j];
          }
        }
      }
    }
    for (std::size_t j = 0; j < B; ++j) {
      const double m = p.mass[p.species[j0 + j]];
      wx[j] = m * p.vx[j0 + j];
      wy[j] = m * p.vy[j0 + j];
      wz[j] = m * p.vz[j0 + j];
    }
    for (std::size_t v = 0; v < nv; ++v) {
      const auto& n = vectors[v];
      const int comp[3] = {n.nx, n.ny, n.nz};
      const double* cr[3];
      const double* ci[3];
      double sg[3];
      for (int a = 0; a < 3; ++a) {
        const auto q = static_cast<std::size_t>(std::abs(comp[a]));
        cr[a] = T(a, q, 0);
        ci[a] = T(a, q, 1);
        sg[a] = comp[a] < 0 ? -1.0 : 1.0;  // exp(-i q u)^(-1) = conj
      }
      double pxr = 0, pxi = 0, pyr = 0, pyi = 0, pzr = 0, pzi = 0, nr = 0, ni = 0;
      const double* xr = cr[0];
      const double* xi = ci[0];
      const double* yr = cr[1];
      const double* yi = ci[1];
      const double* zr = cr[2];
      const double* zi = ci[2];
      const double sx = sg[0], sy = sg[1], sz = sg[2];
#pragma omp simd reduction(+ : pxr, pxi, pyr, pyi, pzr, pzi, nr, ni)
      for (std::size_t j = 0; j < B; ++j) {
        const double ax = xr[j], bx = sx * xi[j];
        const double ay = yr[j], by = sy * yi[j];
        const double az = zr[j], bz = sz * zi[j];
        const double tr = ax * ay - bx * by, ti = ax * by + bx * ay;
        const double fr = tr * az - ti * bz, fi = tr * bz + ti * az;
        ph_re[j] = fr;
        ph_im[j] = fi;
        pxr += wx[j] * fr;
        pxi += wx[j] * fi;
        pyr += wy[j] * fr;
        pyi += wy[j] * fi;
        pzr += wz[j] * fr;
        pzi += wz[j] * fi;
        nr += fr;
        ni += fi;
      }
      auto& A = acc[v];
      A[0] += pxr;
      A[1] += pxi;
      A[2] += pyr;
      A[3] += pyi;
      A[4] += pzr;
      A[5] += pzi;
      A[6] += nr;
      A[7] += ni;
      for (int sp = 0; sp + 1 < p.s; ++sp) {  // the last species is density minus the others
        for (std::size_t j = 0; j < B; ++j) ind[j] = p.species[j0 + j] == sp ? 1.0 : 0.0;
        double sr = 0, si = 0;
#pragma omp simd reduction(+ : sr, si)
        for (std::size_t j = 0; j < B; ++j) {
          sr += ind[j] * ph_re[j];
          si += ind[j] * ph_im[j];
        }
        acc_s[(v * static_cast<std::size_t>(p.s) + static_cast<std::size_t>(sp)) * 2] += sr;
        acc_s[(v * static_cast<std::size_t>(p.s) + static_cast<std::size_t>(sp)) * 2 + 1] += si;
      }
    }
  }
}

}  // namespace

ParticlesView ParticlesView::of(const core::Snapshot& s) {
  ParticlesView v;
  v.N = s.size();
  v.L = s.L;
  v.x = s.x.data();
  v.y = s.y.data();
  v.z = s.z.data();
  v.vx = s.vx.data();
  v.vy = s.vy.data();
  v.vz = s.vz.data();
  v.species = s.species.data();
  v.mass = s.mass.data();
  v.s = static_cast<int>(s.mass.size());
  v.time = s.time;
  v.cpp = s.cpp;
  v.tau = s.tau;
  if (s.y.size() != v.N || s.z.size() != v.N || s.vx.size() != v.N || s.vy.size() != v.N ||
      s.vz.size() != v.N || s.species.size() != v.N)
    throw InputError("snapshot: position, velocity and species arrays must all have size N = " +
                     std::to_string(v.N));
  return v;
}

namespace {
std::string g6(double v) { return core::format_number(v); }
}  // namespace

void ParticlesView::validate() const {
  if (N == 0) throw InputError("particles: N = 0, need at least 1 particle");
  if (!(L > 0) || !std::isfinite(L)) throw InputError("particles: L = " + std::to_string(L) + ", need L > 0");
  if (!x || !y || !z || !vx || !vy || !vz || !species || !mass)
    throw InputError("particles: a null array in the view");
  if (s < 1) throw InputError("particles: s = " + std::to_string(s) + ", need s >= 1");
  for (int i = 0; i < s; ++i)
    if (!(mass[i] > 0) || !std::isfinite(mass[i]))
      throw InputError("particles: mass[" + std::to_string(i) + "] = " + std::to_string(mass[i]) +
                       ", need > 0");
  for (std::size_t j = 0; j < N; ++j) {
    if (species[j] < 0 || species[j] >= s)
      throw InputError("particles: species[" + std::to_string(j) + "] = " + std::to_string(species[j]) +
                       ", need in [0, " + std::to_string(s) + ")");
    // a NaN or infinite coordinate has no grid cell or Fourier phase (the CIC grid's cast of it
    // to int was undefined); such a state is refused, not turned into a spectrum of NaNs. Beyond
    // 1e9 L a phase k x carries a round-off of ~1e-6 rad (granmix wraps at 100 L at most).
    const double q = x[j] + y[j] + z[j] + vx[j] + vy[j] + vz[j];
    if (!std::isfinite(q) || std::abs(x[j]) > 1e9 * L || std::abs(y[j]) > 1e9 * L || std::abs(z[j]) > 1e9 * L)
      throw InputError("particles: particle " + std::to_string(j) + " has a position or velocity that is not finite "
                       "(or a position beyond 1e9 L, where its Fourier phases lose 1e-6): (" + g6(x[j]) + ", " + g6(y[j]) +
                       ", " + g6(z[j]) + "), (" + g6(vx[j]) + ", " + g6(vy[j]) + ", " + g6(vz[j]) + ")");
  }
}

ThermalState thermal_state(const ParticlesView& p) {
  p.validate();
  ThermalState t;
  const auto S = static_cast<std::size_t>(p.s);
  t.N_i.assign(S, 0);
  t.T_i.assign(S, 0.0);
  double M = 0, P[3] = {0, 0, 0};
  for (std::size_t j = 0; j < p.N; ++j) {
    const double m = p.mass[p.species[j]];
    ++t.N_i[static_cast<std::size_t>(p.species[j])];
    M += m;
    P[0] += m * p.vx[j];
    P[1] += m * p.vy[j];
    P[2] += m * p.vz[j];
  }
  for (int a = 0; a < 3; ++a) t.V[static_cast<std::size_t>(a)] = P[a] / M;
  std::vector<double> sum_v2(S, 0.0);
  for (std::size_t j = 0; j < p.N; ++j) {
    const double dx = p.vx[j] - t.V[0], dy = p.vy[j] - t.V[1], dz = p.vz[j] - t.V[2];
    sum_v2[static_cast<std::size_t>(p.species[j])] += dx * dx + dy * dy + dz * dz;
  }
  for (std::size_t i = 0; i < S; ++i) {
    if (t.N_i[i] == 0) continue;
    t.T_i[i] = p.mass[i] * sum_v2[i] / (3.0 * static_cast<double>(t.N_i[i]));
    t.T += static_cast<double>(t.N_i[i]) / static_cast<double>(p.N) * t.T_i[i];
    t.norm += static_cast<double>(t.N_i[i]) * p.mass[i] * t.T_i[i];
  }
  return t;
}

ThermalState thermal_state_from_sums(const std::vector<double>& mass, const std::vector<std::int64_t>& N_i,
                                     const std::vector<double>& mv2, const std::vector<std::array<double, 3>>& mv) {
  const std::size_t S = mass.size();
  if (S == 0 || N_i.size() != S || mv2.size() != S || mv.size() != S)
    throw InputError("thermal_state_from_sums: mass, N_i, mv2 and mv must all have size s >= 1");
  ThermalState t;
  t.N_i = N_i;
  t.T_i.assign(S, 0.0);
  double M = 0, P[3] = {0, 0, 0};
  std::int64_t N = 0;
  for (std::size_t i = 0; i < S; ++i) {
    if (!(mass[i] > 0)) throw InputError("thermal_state_from_sums: mass[" + std::to_string(i) + "] must be > 0");
    N += N_i[i];
    M += static_cast<double>(N_i[i]) * mass[i];
    for (std::size_t a = 0; a < 3; ++a) P[a] += mv[i][a];
  }
  if (N < 1) throw InputError("thermal_state_from_sums: no particle");
  for (std::size_t a = 0; a < 3; ++a) t.V[a] = P[a] / M;
  const double V2 = t.V[0] * t.V[0] + t.V[1] * t.V[1] + t.V[2] * t.V[2];
  for (std::size_t i = 0; i < S; ++i) {
    if (N_i[i] == 0) continue;
    const double Ni = static_cast<double>(N_i[i]);
    // sum_j m |v_j - V|^2 over species i
    const double q = mv2[i] - 2.0 * (t.V[0] * mv[i][0] + t.V[1] * mv[i][1] + t.V[2] * mv[i][2]) + Ni * mass[i] * V2;
    t.T_i[i] = q / (3.0 * Ni);
    t.T += Ni / static_cast<double>(N) * t.T_i[i];
    t.norm += Ni * mass[i] * t.T_i[i];
  }
  return t;
}

std::vector<int> lowest_shells(int count) {
  if (count < 1) throw InputError("shells = " + std::to_string(count) + ", need >= 1");
  std::vector<int> out;
  for (int n2 = 1; static_cast<int>(out.size()) < count; ++n2)
    if (!shell_vectors(n2).empty()) out.push_back(n2);
  return out;
}

std::vector<WaveVector> shell_vectors(int n2) {
  std::vector<WaveVector> out;
  if (n2 < 1) return out;
  const int r = static_cast<int>(std::sqrt(static_cast<double>(n2))) + 1;
  for (int a = -r; a <= r; ++a)
    for (int b = -r; b <= r; ++b)
      for (int c = -r; c <= r; ++c) {
        if (a * a + b * b + c * c != n2) continue;
        const bool upper = a > 0 || (a == 0 && (b > 0 || (b == 0 && c > 0)));
        if (upper) out.push_back({a, b, c});
      }
  return out;
}

std::vector<FourierMode> exact_modes(const ParticlesView& p, const std::vector<WaveVector>& vectors) {
  p.validate();
  const std::size_t nv = vectors.size();
  std::vector<FourierMode> out(nv);
  int P = 0;  // largest |n_a|: highest phase power needed
  for (std::size_t v = 0; v < nv; ++v) {
    const auto& n = vectors[v];
    if (n.n2() == 0) throw InputError("exact_modes: zero wave vector");
    P = std::max({P, std::abs(n.nx), std::abs(n.ny), std::abs(n.nz)});
    out[v].n = n;
    if (p.s >= 2) out[v].density_species.assign(static_cast<std::size_t>(p.s), Complex{});
  }
  if (nv == 0) return out;
  std::vector<std::array<double, 8>> acc(nv);  // px, py, pz, n (re, im)
  std::vector<double> acc_s(p.s >= 2 ? nv * static_cast<std::size_t>(p.s) * 2 : 0, 0.0);
  for (auto& a : acc) a.fill(0.0);

  accumulate_blocks(p, vectors, P, acc, acc_s);
  for (std::size_t v = 0; v < nv; ++v) {
    const auto& A = acc[v];
    out[v].p = {Complex(A[0], A[1]), Complex(A[2], A[3]), Complex(A[4], A[5])};
    out[v].density = Complex(A[6], A[7]);
    if (p.s >= 2) {
      Complex rest = out[v].density;
      for (int sp = 0; sp + 1 < p.s; ++sp) {
        const std::size_t i = (v * static_cast<std::size_t>(p.s) + static_cast<std::size_t>(sp)) * 2;
        out[v].density_species[static_cast<std::size_t>(sp)] = Complex(acc_s[i], acc_s[i + 1]);
        rest -= out[v].density_species[static_cast<std::size_t>(sp)];
      }
      out[v].density_species[static_cast<std::size_t>(p.s - 1)] = rest;
    }
  }
  return out;
}

std::array<double, 3> unit_vector(const WaveVector& n) {
  const double r = std::sqrt(static_cast<double>(n.n2()));
  if (!(r > 0)) throw InputError("unit_vector: zero wave vector");
  return {n.nx / r, n.ny / r, n.nz / r};
}

std::array<std::array<double, 3>, 2> polarisations(const WaveVector& n) {
  const auto k = unit_vector(n);
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(k[static_cast<std::size_t>(a)]) < std::abs(k[static_cast<std::size_t>(axis)])) axis = a;
  std::array<double, 3> e1{0, 0, 0};
  e1[static_cast<std::size_t>(axis)] = 1.0;
  const double d = k[static_cast<std::size_t>(axis)];
  for (int a = 0; a < 3; ++a) e1[static_cast<std::size_t>(a)] -= d * k[static_cast<std::size_t>(a)];
  const double r = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
  for (auto& c : e1) c /= r;
  const std::array<double, 3> e2{k[1] * e1[2] - k[2] * e1[1], k[2] * e1[0] - k[0] * e1[2],
                                 k[0] * e1[1] - k[1] * e1[0]};
  return {e1, e2};
}

Complex longitudinal(const FourierMode& m) {
  const auto k = unit_vector(m.n);
  return m.p[0] * k[0] + m.p[1] * k[1] + m.p[2] * k[2];
}

std::array<Complex, 3> transverse(const FourierMode& m) {
  const auto k = unit_vector(m.n);
  const Complex l = longitudinal(m);
  return {m.p[0] - l * k[0], m.p[1] - l * k[1], m.p[2] - l * k[2]};
}

std::array<Complex, 2> transverse_amplitudes(const FourierMode& m) {
  const auto e = polarisations(m.n);
  std::array<Complex, 2> out;
  for (std::size_t q = 0; q < 2; ++q) out[q] = m.p[0] * e[q][0] + m.p[1] * e[q][1] + m.p[2] * e[q][2];
  return out;
}

ShellSpectrum exact_shell_spectrum(const ParticlesView& p, int shells) {
  ShellSpectrum sp;
  sp.L = p.L;
  sp.thermal = thermal_state(p);
  const auto n2s = lowest_shells(shells);
  std::vector<WaveVector> vecs;
  std::vector<std::size_t> shell_of;
  for (std::size_t i = 0; i < n2s.size(); ++i)
    for (const auto& v : shell_vectors(n2s[i])) {
      vecs.push_back(v);
      shell_of.push_back(i);
    }
  const auto modes = exact_modes(p, vecs);
  const std::size_t ns = n2s.size();
  const auto S = static_cast<std::size_t>(p.s);
  sp.n2 = n2s;
  sp.count.assign(ns, 0);
  sp.k.resize(ns);
  sp.E_perp.assign(ns, 0.0);
  sp.E_par.assign(ns, 0.0);
  sp.E_density.assign(ns, 0.0);
  sp.E_species.assign(S, std::vector<double>(ns, 0.0));
  const double norm = sp.thermal.norm > 0 ? sp.thermal.norm : 1.0;
  for (std::size_t v = 0; v < modes.size(); ++v) {
    const std::size_t i = shell_of[v];
    const Complex l = longitudinal(modes[v]);
    const double p2 = std::norm(modes[v].p[0]) + std::norm(modes[v].p[1]) + std::norm(modes[v].p[2]);
    sp.E_par[i] += std::norm(l) / norm;
    sp.E_perp[i] += (p2 - std::norm(l)) / (2.0 * norm);
    sp.E_density[i] += std::norm(modes[v].density) / static_cast<double>(p.N);
    for (std::size_t s = 0; s < S; ++s) {
      const Complex d = S >= 2 ? modes[v].density_species[s] : modes[v].density;
      if (sp.thermal.N_i[s] > 0) sp.E_species[s][i] += std::norm(d) / static_cast<double>(sp.thermal.N_i[s]);
    }
    sp.count[i] += 2;
  }
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  for (std::size_t i = 0; i < ns; ++i) {
    const double h = 2.0 / sp.count[i];  // mean over the half-space vectors
    sp.E_perp[i] *= h;
    sp.E_par[i] *= h;
    sp.E_density[i] *= h;
    for (auto& e : sp.E_species) e[i] *= h;
    sp.k[i] = kTwoPi * std::sqrt(static_cast<double>(n2s[i])) / p.L;
  }
  return sp;
}

ModeRecorder::ModeRecorder(int shells, double L, std::int64_t N) {
  if (!(L > 0)) throw InputError("ModeRecorder: L = " + std::to_string(L) + ", need > 0");
  if (N < 1) throw InputError("ModeRecorder: N = " + std::to_string(N) + ", need >= 1");
  proto_.L = L;
  proto_.N = N;
  proto_.shells = lowest_shells(shells);
  for (std::size_t i = 0; i < proto_.shells.size(); ++i)
    for (const auto& v : shell_vectors(proto_.shells[i])) {
      proto_.vectors.push_back(v);
      proto_.shell_of_vector.push_back(static_cast<int>(i));
    }
}

ModeSeries ModeRecorder::make_series() const { return proto_; }

ModeRecord ModeRecorder::record(const ParticlesView& p) const {
  if (p.L != proto_.L || static_cast<std::int64_t>(p.N) != proto_.N)
    throw InputError("ModeRecorder: the particles (L = " + std::to_string(p.L) + ", N = " + std::to_string(p.N) +
                     ") differ from the recorder's (L = " + std::to_string(proto_.L) +
                     ", N = " + std::to_string(proto_.N) + ")");
  const ThermalState th = thermal_state(p);
  return record(exact_modes(p, proto_.vectors), th.T, th.norm, p.time, p.cpp, p.tau);
}

ModeRecord ModeRecorder::record(const std::vector<FourierMode>& modes, double T, double norm_in, double time,
                                double cpp, double tau) const {
  if (modes.size() != proto_.vectors.size())
    throw InputError("ModeRecorder: " + std::to_string(modes.size()) + " modes given for " +
                     std::to_string(proto_.vectors.size()) + " wave vectors");
  for (std::size_t v = 0; v < modes.size(); ++v)
    if (!(modes[v].n == proto_.vectors[v]))
      throw InputError("ModeRecorder: mode " + std::to_string(v) + " is not at the recorder's wave vector");
  ModeRecord r;
  r.time = time;
  r.cpp = cpp;
  r.tau = tau;
  r.T = T;
  r.norm = norm_in;
  const std::size_t ns = proto_.shells.size();
  r.E_perp.assign(ns, 0.0);
  r.E_par.assign(ns, 0.0);
  r.E_density.assign(ns, 0.0);
  std::vector<int> cnt(ns, 0);
  r.w_perp.resize(2 * modes.size());
  const double norm = norm_in > 0 ? norm_in : 1.0;
  const double inv_sqrt = 1.0 / std::sqrt(norm);
  for (std::size_t v = 0; v < modes.size(); ++v) {
    const auto i = static_cast<std::size_t>(proto_.shell_of_vector[v]);
    const auto w = transverse_amplitudes(modes[v]);
    const Complex l = longitudinal(modes[v]);
    r.w_perp[2 * v] = w[0] * inv_sqrt;
    r.w_perp[2 * v + 1] = w[1] * inv_sqrt;
    r.E_perp[i] += (std::norm(w[0]) + std::norm(w[1])) / (2.0 * norm);
    r.E_par[i] += std::norm(l) / norm;
    r.E_density[i] += std::norm(modes[v].density) / static_cast<double>(proto_.N);
    ++cnt[i];
  }
  for (std::size_t i = 0; i < ns; ++i) {
    r.E_perp[i] /= cnt[i];
    r.E_par[i] /= cnt[i];
    r.E_density[i] /= cnt[i];
  }
  return r;
}

}  // namespace granmix::analysis
