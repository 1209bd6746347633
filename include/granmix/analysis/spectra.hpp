#pragma once
/// \file spectra.hpp
/// Fourier modes of the momentum and number-density fields of a periodic particle system
/// (shared/reference/methods.md §3):
///   p(k) = sum_j m_j v_j exp(-i k.r_j),   n(k) = sum_j exp(-i k.r_j),   n_s(k) (species s only),
/// for k = 2 pi nvec / L with an integer vector nvec.
///
/// Two routes:
///  * exact particle sums for a handful of vectors (the lowest shells): O(N) per vector, no grid, no
///    aliasing; the per-particle phases exp(-2 pi i x/L) are evaluated once per axis and raised to
///    integer powers by multiplication, so each particle costs three sincos whatever the vector count;
///  * whole spectra by cloud-in-cell (CIC) deposition on an M^3 grid and one FFTW r2c transform per field
///    (GridSpectrum: plans made once, reused).
///
/// Normalisation (derived, valid for any mixture). For an uncorrelated gas (positions uniform and
/// independent of velocities, velocities independent between particles, k != 0),
///   < |p_a(k)|^2 > = sum_j m_j^2 <v_{j,a}^2> = sum_j m_j T_{s(j)}      for each Cartesian component a,
/// with T_s = m_s <|v - V|^2>_s / 3 the partial temperature of species s. Every transverse polarisation
/// and the longitudinal component of p(k) are projections of p(k) on a unit vector, so each has the same
/// mean. The spectra are therefore divided by
///   norm = sum_s N_s m_s T_s  = sum_j m_j^2 |v_j - V|^2 / 3,
/// which equals N mbar T for one species; E_perp is per transverse polarisation (|p_perp|^2 / (2 norm)),
/// E_par = |p.k^|^2 / norm, E_density = |n(k)|^2 / N (the static structure factor S(k)) and
/// E_species[s] = |n_s(k)|^2 / N_s: an uncorrelated gas gives 1 for all of them, on average.
/// V is the centre-of-mass velocity of the whole system.
#include <array>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "granmix/core/snapshot.hpp"

namespace granmix::analysis {

using Complex = std::complex<double>;

/// Non-owning view of particle arrays (structure of arrays, as in core::Snapshot), so an engine can
/// hand its host arrays over without building a Snapshot. Positions may lie outside [0, L): they are
/// wrapped (periodic phases); velocities in any units (the spectra are normalised).
struct ParticlesView {
  std::size_t N = 0;
  double L = 0;  ///< cubic box side, > 0
  const double* x = nullptr;
  const double* y = nullptr;
  const double* z = nullptr;
  const double* vx = nullptr;
  const double* vy = nullptr;
  const double* vz = nullptr;
  const int* species = nullptr;   ///< species id per particle, in [0, s)
  const double* mass = nullptr;   ///< mass per species, size s, > 0
  int s = 1;                      ///< number of species, >= 1
  double time = 0, cpp = 0, tau = 0;  ///< clocks copied into records

  /// View of a Snapshot (which must outlive the view).
  static ParticlesView of(const core::Snapshot& snap);
  /// Throws core::InputError for N = 0, L <= 0, null arrays, s < 1, a mass <= 0 or a species id out of range.
  void validate() const;
};

/// Kinetic state used for the normalisation.
struct ThermalState {
  std::vector<std::int64_t> N_i;  ///< particles per species
  std::vector<double> T_i;        ///< partial temperatures m_i <|v - V|^2>_i / 3 (0 for an empty species)
  double T = 0;                   ///< mixture temperature sum_i x_i T_i
  double norm = 0;                ///< sum_i N_i m_i T_i (energy units x mass); see the file comment
  std::array<double, 3> V{};      ///< centre-of-mass velocity
};
/// Partial temperatures and the spectrum normalisation of a particle set.
ThermalState thermal_state(const ParticlesView& p);
/// The same from per-species sums (as an engine reduces them on its device): for species s, N_i[s]
/// particles, mv2[s] = sum m_s |v|^2 and mv[s] = sum m_s v (3 components); mass[s] > 0. Uses
/// sum m |v - V|^2 = sum m |v|^2 - 2 V.sum m v + N_s m_s |V|^2 (one pass; the cancellation costs about
/// eps |V|^2 / <|v - V|^2> relative, negligible for a gas at rest on average).
/// Throws core::InputError for mismatched sizes, no particle, or a mass <= 0.
ThermalState thermal_state_from_sums(const std::vector<double>& mass, const std::vector<std::int64_t>& N_i,
                                     const std::vector<double>& mv2, const std::vector<std::array<double, 3>>& mv);

/// An integer wave vector nvec; k = 2 pi nvec / L.
struct WaveVector {
  int nx = 0, ny = 0, nz = 0;
  int n2() const { return nx * nx + ny * ny + nz * nz; }
  bool operator==(const WaveVector& o) const { return nx == o.nx && ny == o.ny && nz == o.nz; }
};

/// The `count` lowest non-empty values of |n|^2 >= 1 (1, 2, 3, 4, 5, 6, 8, 9, ...; 7 is never a sum of
/// three squares). count >= 1.
std::vector<int> lowest_shells(int count);
/// The vectors with |n|^2 == n2, one of each +-pair (the first non-zero component positive), in a fixed
/// order. p(-k) = conj(p(k)) for real fields, so shell means over this half equal the means over all vectors.
std::vector<WaveVector> shell_vectors(int n2);

/// Complex Fourier amplitudes at one wave vector (exp(-i k.r) convention).
struct FourierMode {
  WaveVector n;
  std::array<Complex, 3> p{};          ///< momentum sum_j m_j v_j exp(-i k.r_j), per Cartesian component
  Complex density{};                   ///< sum_j exp(-i k.r_j)
  std::vector<Complex> density_species;  ///< per species, size s (empty for s = 1: equal to density)
};

/// Exact particle sums at the given vectors (no grid). Cost about (3 sincos + 30 flop x vectors) per particle.
/// Throws core::InputError for an invalid view or a zero vector.
std::vector<FourierMode> exact_modes(const ParticlesView& p, const std::vector<WaveVector>& vectors);

/// Unit vector k^ of a non-zero integer vector.
std::array<double, 3> unit_vector(const WaveVector& n);
/// Two orthonormal transverse polarisations e1, e2 of k^ (e1, e2, k^ right-handed): e1 is the coordinate
/// axis least aligned with k^ (lowest index on ties) with its k^ part removed, e2 = k^ x e1. For
/// k ∝ (0, 1, 0): e1 = x, e2 = -z; for (1, 0, 0): e1 = y, e2 = z; for (0, 0, 1): e1 = x, e2 = y.
std::array<std::array<double, 3>, 2> polarisations(const WaveVector& n);
/// Longitudinal amplitude p.k^.
Complex longitudinal(const FourierMode& m);
/// Transverse part p - (p.k^) k^ (Cartesian components).
std::array<Complex, 3> transverse(const FourierMode& m);
/// Transverse amplitudes on the two polarisations (p.e1, p.e2).
std::array<Complex, 2> transverse_amplitudes(const FourierMode& m);

/// Shell spectra: one entry per non-empty shell |n|^2, normalised as in the file comment.
struct ShellSpectrum {
  double L = 0;
  std::vector<int> n2;                    ///< shell |n|^2, increasing
  std::vector<int> count;                 ///< vectors in the shell, both signs counted
  std::vector<double> k;                  ///< |k| = 2 pi sqrt(n2) / L, 1/length
  std::vector<double> E_perp;             ///< <|p_perp|^2> / (2 norm): per transverse polarisation
  std::vector<double> E_par;              ///< <|p.k^|^2> / norm
  std::vector<double> E_density;          ///< <|n(k)|^2> / N
  std::vector<std::vector<double>> E_species;  ///< [s][shell] <|n_s(k)|^2> / N_s (species with N_s > 0; else 0)
  ThermalState thermal;                   ///< the normalisation used
};

/// Exact shell spectra of the `shells` lowest non-empty shells (lowest_shells(shells)).
ShellSpectrum exact_shell_spectrum(const ParticlesView& p, int shells);

/// How the CIC window is removed from a gridded spectrum.
enum class Deconvolution {
  none,    ///< raw grid transform
  window,  ///< F(n) / W(n), W(n) = prod_a sinc^2(pi n_a / M) (sinc x = sin x / x): unbiased for smooth fields
  /// power divided by prod_a (1 - (2/3) sin^2(pi n_a / M)) = sum over aliases of W^2: exact expectation
  /// for an uncorrelated gas (shot noise), so a random gas gives 1 at every shell. Mode amplitudes as `window`.
  shot_noise,
};

/// Whole spectra by CIC deposition on an M^3 grid (nodes at r = i L / M, i = 0..M-1) and FFTW r2c
/// transforms. The FFTW plan is made once in the constructor and reused for every field and call.
/// Fields transformed: m v_x, m v_y, m v_z, number, and the number of each species when s >= 2.
/// Shells reported: n2 = 1 .. (M/2 - 1)^2 (complete spheres inside the grid's Nyquist cube). Aliasing is
/// not removed by `window`: trust the deconvolved amplitudes for |n_a| << M/2 (relative error of one
/// particle's phase after deconvolution at most about sum_a theta_a^2 / 12, theta_a = 2 pi n_a / M).
/// Memory: about (M^3 + (3 + s) M^2 (M/2 + 1) x 2) doubles. FFTW's planner is not thread-safe: construct
/// GridSpectrum objects from one thread at a time (compute() may run concurrently on distinct objects).
class GridSpectrum {
 public:
  /// M even, kMinGrid <= M <= kMaxGrid (valid_grid()); else core::InputError. measure = true uses
  /// FFTW_MEASURE (slow to plan, faster transforms).
  explicit GridSpectrum(int M, bool measure = false);
  static constexpr int kMinGrid = 4, kMaxGrid = 1024;
  static bool valid_grid(long M) { return M >= kMinGrid && M <= kMaxGrid && M % 2 == 0; }
  /// Bytes of the grids and transforms of compute() for s species: the M^3 real grid and one
  /// half-spectrum of M^2 (M/2 + 1) complex values per field (M = 1024, s = 2: 60 GB; 256: 0.9 GB).
  static double bytes(int M, int s) {
    const double m = M, fields = 4.0 + (s >= 2 ? s : 0);
    return 8.0 * m * m * m + fields * 16.0 * m * m * (m / 2 + 1);
  }
  ~GridSpectrum();
  GridSpectrum(const GridSpectrum&) = delete;
  GridSpectrum& operator=(const GridSpectrum&) = delete;
  GridSpectrum(GridSpectrum&&) noexcept;
  GridSpectrum& operator=(GridSpectrum&&) noexcept;

  int grid() const;
  /// Deposit, transform, and return the shell spectra (one per non-empty shell up to (M/2-1)^2).
  ShellSpectrum compute(const ParticlesView& p, Deconvolution d = Deconvolution::window);
  /// Deconvolved (F / W) modes of the last compute() at an integer vector with |n_a| < M/2.
  /// Throws core::InputError before any compute() or out of range.
  FourierMode mode(const WaveVector& n) const;
  /// Parseval check of the last compute(), per field (0..2: m v_a, 3: number, 4..: species):
  /// sum over grid nodes of g^2, and (1/M^3) sum over all M^3 wave vectors of |G|^2 (raw transform).
  const std::vector<double>& parseval_real() const;
  const std::vector<double>& parseval_fourier() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One record of the lowest-shell modes: what an engine emits on the fly (no snapshot stored).
struct ModeRecord {
  double time = 0, cpp = 0, tau = 0;  ///< clocks of the particle state
  double T = 0;                       ///< mixture temperature sum_i x_i T_i
  double norm = 0;                    ///< sum_i N_i m_i T_i (the normalisation)
  std::vector<double> E_perp, E_par, E_density;  ///< per shell of the series, as in ShellSpectrum
  /// Scaled transverse amplitudes w = (p.e_pol) / sqrt(norm), index 2 * v + pol over the series' vectors
  /// (uncorrelated gas: <|w|^2> = 1).
  std::vector<Complex> w_perp;
};

/// A time series of ModeRecords with the vectors they refer to.
struct ModeSeries {
  double L = 0;                        ///< box side, length units
  std::int64_t N = 0;                  ///< particles
  std::vector<int> shells;             ///< n2 of each shell, increasing
  std::vector<WaveVector> vectors;     ///< half-space vectors of all shells, shell by shell
  std::vector<int> shell_of_vector;    ///< index into `shells` per vector
  std::vector<ModeRecord> records;     ///< in increasing time
};

/// Produces ModeRecords of the `shells` lowest shells; holds the vector list (no other state).
class ModeRecorder {
 public:
  /// shells >= 1 (core::AnalysisSettings::shells); L > 0 and N >= 1 describe the system.
  ModeRecorder(int shells, double L, std::int64_t N);
  /// An empty series with this recorder's shells and vectors.
  ModeSeries make_series() const;
  /// The record of one particle state (clocks from the view). Throws core::InputError when the view's
  /// L or N differs from the recorder's.
  ModeRecord record(const ParticlesView& p) const;
  ModeRecord record(const core::Snapshot& s) const { return record(ParticlesView::of(s)); }
  /// The record from modes computed elsewhere (an engine's on-device sums): `modes` at this recorder's
  /// vectors(), in that order (exact_modes(p, vectors()) on the host route); T and norm as in ThermalState;
  /// clocks copied into the record. The post-processing is the one record(ParticlesView) uses.
  /// Throws core::InputError when `modes` does not match vectors().
  ModeRecord record(const std::vector<FourierMode>& modes, double T, double norm, double time, double cpp,
                    double tau) const;
  /// The half-space wave vectors of all shells, shell by shell (as in make_series()).
  const std::vector<WaveVector>& vectors() const { return proto_.vectors; }
  double L() const { return proto_.L; }
  std::int64_t N() const { return proto_.N; }

 private:
  ModeSeries proto_;
};

}  // namespace granmix::analysis
