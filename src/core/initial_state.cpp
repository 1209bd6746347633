/// \file initial_state.cpp
/// Random non-overlapping positions (insertion, then Monte-Carlo inflation when dense) and
/// Maxwellian velocities. Method notes in include/granmix/core/initial_state.hpp.
#include "granmix/core/initial_state.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "granmix/core/error.hpp"
#include "granmix/core/format.hpp"
#include "granmix/core/interrupt.hpp"
#include "granmix/core/rng.hpp"

namespace granmix::core {

namespace {

/// A cell grid for overlap queries. A query for a sphere of diameter d visits the cells within
/// its reach (d + dmax) / 2 (every sphere it can overlap), r = ceil(reach / w) cells each way.
/// Cells are dmax / k wide, k = 1, 2 or 3 (at most dmax / dmin), the k of the least expected
/// work per query over the species (cells read + 2 x spheres met: measured, a sphere costs about
/// two cells' reads). For a size ratio of 3 at x1 = 0.1 that is k = 3: a small sphere's query
/// reads 125 cells holding ~30 spheres instead of 27 holding ~170 (with the minimum image below,
/// 7.9 -> 3.8 s for N = 2000 at phi = 0.45 under the move sizes of that day);
/// for a ratio of 2 with 90 % large spheres, k = 1 (k = 2 ran 1.8x slower). A box of fewer than
/// 2 r + 1 cells per side for the widest reach, or more than ~4 cells per particle (a dilute
/// box: phi = 1e-9 at N = 200 has L = 4700 sigma and would otherwise ask for L^3 cells), takes
/// wider cells down to dmax wide; below 3 of those per side, one cell holds all. Wider cells
/// are still correct, only slower. Which cells a query reads changes only the order in which it
/// meets the spheres, not its answer (a yes/no, a minimum), so the states do not depend on it.
class Grid {
 public:
  /// `diameters` and `counts` per species; n particles in all.
  Grid(double L, const std::vector<double>& diameters, const std::vector<std::int64_t>& counts, std::size_t n)
      : L_(L), smax_(*std::max_element(diameters.begin(), diameters.end())), M_(1) {
    const double smin = *std::min_element(diameters.begin(), diameters.end());
    const double per_side = std::floor(std::cbrt(std::max(27.0, 4.0 * static_cast<double>(n))));
    const int k_max = static_cast<int>(std::min(3.0, std::max(1.0, std::floor(smax_ / smin))));
    const double density = static_cast<double>(n) / (L * L * L);
    double best = std::numeric_limits<double>::infinity();
    for (int k = 1; k <= k_max; ++k) {
      // the widest reach, dmax, in cells: 2 r + 1 of them must fit in the box (no cell twice)
      const int M = static_cast<int>(std::min(std::floor(L * k / smax_), per_side));
      if (M < 3 || M < 2 * reach_cells(smax_, L / M) + 1) continue;
      const double w = L / M;
      double cost = 0;
      for (std::size_t a = 0; a < diameters.size(); ++a) {
        const double cells = std::pow(2.0 * reach_cells(0.5 * (diameters[a] + smax_), w) + 1.0, 3);
        cost += static_cast<double>(counts[a]) * cells * (1.0 + 2.0 * density * w * w * w);
      }
      if (cost < best) {
        best = cost;
        M_ = M;
      }
    }
    w_ = L / M_;
    head_.assign(static_cast<std::size_t>(M_) * M_ * M_, -1);
    next_.assign(n, -1);
    prev_.assign(n, -1);
    cell_.assign(n, -1);
  }
  int cell_of(double x, double y, double z) const {
    auto c = [&](double v) { return std::min(std::max(static_cast<int>(v / w_), 0), M_ - 1); };
    return (c(z) * M_ + c(y)) * M_ + c(x);
  }
  void insert(int i, double x, double y, double z) {
    const int c = cell_of(x, y, z);
    cell_[i] = c;
    prev_[i] = -1;
    next_[i] = head_[c];
    if (head_[c] >= 0) prev_[head_[c]] = i;
    head_[c] = i;
  }
  void remove(int i) {
    if (prev_[i] >= 0) next_[prev_[i]] = next_[i];
    else head_[cell_[i]] = next_[i];
    if (next_[i] >= 0) prev_[next_[i]] = prev_[i];
    cell_[i] = -1;
  }
  /// Calls f(j) for every particle in the cells within reach of a sphere of diameter d at
  /// (x, y, z) (all particles if the grid is one cell).
  template <class F>
  void neighbours(double x, double y, double z, double d, F&& f) const {
    if (M_ == 1) {
      for (int j = head_[0]; j >= 0; j = next_[j]) f(j);
      return;
    }
    const int r = reach_cells(0.5 * (d + smax_), w_);
    auto cell = [this](double v) { return std::min(std::max(static_cast<int>(v / w_), 0), M_ - 1); };
    // the wrapped cell indices along each axis, once per query (not a division per cell)
    int ix[2 * kMaxReach + 1], iy[2 * kMaxReach + 1], iz[2 * kMaxReach + 1];
    const int n = 2 * r + 1, cx = cell(x) - r + M_, cy = cell(y) - r + M_, cz = cell(z) - r + M_;
    for (int q = 0; q < n; ++q) {
      ix[q] = (cx + q) % M_;
      iy[q] = ((cy + q) % M_) * M_;
      iz[q] = ((cz + q) % M_) * M_ * M_;
    }
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        const int* row = head_.data() + iz[a] + iy[b];
        for (int q = 0; q < n; ++q)
          for (int j = row[ix[q]]; j >= 0; j = next_[j]) f(j);
      }
  }
  /// d - L nearbyint(d / L) for |d| < L (positions lie in [0, L)), without the libm call (10 %
  /// of the generator's time): nearbyint rounds halves to even, so +-0.5 goes to 0, as here.
  double min_image(double d) const {
    const double q = d / L_;
    return q > 0.5 ? d - L_ : (q < -0.5 ? d + L_ : d);
  }

 private:
  /// The most cells a reach spans: (dmin + dmax) / 2 with cells dmax / 3 wide is at most 3, dmax is
  /// 3 (reach_cells' margin can add one).
  static constexpr int kMaxReach = 4;
  /// Cells of width w spanned by a reach (at least 1: a sphere's own cell's neighbours).
  /// (1 + 1e-9: a reach of exactly 2 cells that rounds to 2.0000000000000004 of them takes 3,
  /// one that rounds below 2 still takes 2 and the margin covers the rounding of the cells' indices)
  static int reach_cells(double reach, double w) {
    return std::max(1, static_cast<int>(std::ceil(reach / w * (1.0 + 1e-9))));
  }
  double L_, smax_, w_;
  int M_;
  std::vector<int> head_, next_, prev_, cell_;
};

struct Packing {
  std::vector<double> x, y, z, d;  // positions and current diameters
  std::vector<double> sigma;       // target diameters
};

double dist2(const Grid& g, const Packing& p, int j, double x, double y, double z) {
  const double dx = g.min_image(x - p.x[j]), dy = g.min_image(y - p.y[j]), dz = g.min_image(z - p.z[j]);
  return dx * dx + dy * dy + dz * dz;
}

/// Is a sphere of diameter di at (x, y, z) free of overlap with the placed particles (except self)?
bool fits(const Grid& g, const Packing& p, int self, double x, double y, double z, double di) {
  bool ok = true;
  g.neighbours(x, y, z, di, [&](int j) {
    if (!ok || j == self) return;
    const double c = 0.5 * (di + p.d[j]);
    if (dist2(g, p, j, x, y, z) < c * c) ok = false;
  });
  return ok;
}

/// Random sequential insertion of every particle in `order` at diameter scale lambda.
bool insert_all(Grid& g, Packing& p, const std::vector<int>& order, double lambda, double L, Rng& rng,
                int max_attempts) {
  std::size_t placed_count = 0;
  for (int i : order) {
    if ((++placed_count & 4095) == 0 && interrupted()) throw_interrupted_while("placing the initial state's particles");
    const double di = lambda * p.sigma[i];
    bool placed = false;
    for (int a = 0; a < max_attempts && !placed; ++a) {
      const double x = rng.uniform() * L, y = rng.uniform() * L, z = rng.uniform() * L;
      if (fits(g, p, -1, x, y, z, di)) {
        p.x[i] = x; p.y[i] = y; p.z[i] = z; p.d[i] = di;
        g.insert(i, x, y, z);
        placed = true;
      }
    }
    if (!placed) return false;
  }
  return true;
}

}  // namespace

void random_positions(const Mixture& m, const BoxCount& box, std::uint64_t seed, Snapshot& out, int* sweeps) {
  if (sweeps) *sweeps = 0;
  m.validate();
  const int s = m.species();
  if (static_cast<int>(box.N_i.size()) != s) throw InputError("initial state: box.N_i does not match the mixture");
  // (a relative 1e-12 for round-off: mixture.phi = 0.55 is realised as 0.55000000000000004, and
  // was refused as "phi = 0.55 is outside the allowed range (0, 0.55]")
  if (!(box.phi_realised <= kPhiMaxInitial * (1.0 + 1e-12))) {
    std::ostringstream msg;
    msg << std::setprecision(12) << "initial state: mixture.phi = " << m.phi
        << " (realised with integer particle numbers: " << box.phi_realised
        << ") is outside the range the initial-state generator reaches, (0, " << kPhiMaxInitial << "]";
    throw InputError(msg.str());
  }
  const double L = box.L;
  const double smax = *std::max_element(m.diameter.begin(), m.diameter.end());
  if (!(L > 2.0 * smax))
    throw InputError("initial state: box side " + format_number(L) + " must exceed twice the largest diameter " + format_number(smax) +
                     "; raise the box (box.N, box.L_over_sigma12 or box.L_over_L_vortex)");
  const std::size_t N = static_cast<std::size_t>(box.N);
  out.L = L;
  out.species.resize(N);
  out.mass = m.mass;
  out.diameter = m.diameter;
  Packing p;
  p.x.assign(N, 0.0); p.y.assign(N, 0.0); p.z.assign(N, 0.0); p.d.assign(N, 0.0);
  p.sigma.resize(N);
  {
    std::size_t k = 0;
    for (int a = 0; a < s; ++a)
      for (std::int64_t c = 0; c < box.N_i[a]; ++c, ++k) {
        out.species[k] = a;
        p.sigma[k] = m.diameter[a];
      }
    if (k != N) throw InputError("initial state: box.N_i does not sum to box.N");
  }
  // large species first
  std::vector<int> order(N);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return p.sigma[a] > p.sigma[b]; });

  Rng rng(seed);
  bool done = false;
  if (box.phi_realised <= 0.30) {
    Grid g(L, m.diameter, box.N_i, N);
    if (insert_all(g, p, order, 1.0, L, rng, 1000)) done = true;
  }
  if (!done) {
    // reduced-size insertion at phi_0 = min(phi, 0.25), then MC inflation to the full sizes
    const double lambda = std::min(1.0, std::cbrt(0.25 / box.phi_realised));
    Grid g(L, m.diameter, box.N_i, N);
    std::fill(p.d.begin(), p.d.end(), 0.0);
    if (!insert_all(g, p, order, lambda, L, rng, 100000))
      throw RunError("initial state: insertion at reduced diameters failed (phi = " + format_number(box.phi_realised) + ")");
    std::vector<double> step(N);
    for (std::size_t i = 0; i < N; ++i) step[i] = 0.1 * p.sigma[i];
    // One hard-sphere Monte-Carlo move of a random sphere, its step adapted. x 0.99 per rejection:
    // each step settles where ~17 % of its moves are accepted (1.05^p 0.99^(1-p) = 1). With x 0.95
    // that was 50 %, which a sphere touching a neighbour (half of all directions blocked at any
    // step) cannot reach: its step shrank to the floor, its cage stopped relaxing, and the last
    // few spheres took thousands of sweeps to reach full size (phi = 0.5, N = 32 000: 7149 sweeps).
    auto move = [&]() {
      const int i = static_cast<int>(rng.below(N));
      double x = p.x[i] + step[i] * (2.0 * rng.uniform() - 1.0);
      double y = p.y[i] + step[i] * (2.0 * rng.uniform() - 1.0);
      double z = p.z[i] + step[i] * (2.0 * rng.uniform() - 1.0);
      x -= L * std::floor(x / L); y -= L * std::floor(y / L); z -= L * std::floor(z / L);
      if (x >= L) x = 0.0;
      if (y >= L) y = 0.0;
      if (z >= L) z = 0.0;
      if (fits(g, p, i, x, y, z, p.d[i])) {
        g.remove(i);
        p.x[i] = x; p.y[i] = y; p.z[i] = z;
        g.insert(i, x, y, z);
        step[i] = std::min(step[i] * 1.05, 0.5 * p.sigma[i]);
      } else {
        step[i] = std::max(step[i] * 0.99, 1e-4 * p.sigma[i]);
      }
      return i;
    };
    const int max_sweeps = 20000;
    int sweep = 0;
    // SIGINT / SIGTERM between sweeps: a dense state takes up to minutes (phi = 0.55, N = 32 000:
    // ~40 s), in which a Ctrl-C took effect only when it was done (a helper's probe: 42.9 s)
    for (; sweep < max_sweeps; ++sweep) {
      if (interrupted()) throw_interrupted_while("growing the initial state (Monte-Carlo sweep " + std::to_string(sweep) + ")");
      bool all_full = true;
      for (std::size_t n = 0; n < N; ++n) {
        const int i = move();
        if (p.d[i] < p.sigma[i]) {
          // grow by half the free room to the nearest neighbour (to full size if it fits)
          double room = std::numeric_limits<double>::infinity();
          // (reach from the target diameter: every sphere that keeps i below it)
          g.neighbours(p.x[i], p.y[i], p.z[i], p.sigma[i], [&](int j) {
            if (j == i) return;
            room = std::min(room, 2.0 * std::sqrt(dist2(g, p, j, p.x[i], p.y[i], p.z[i])) - p.d[j]);
          });
          if (room >= p.sigma[i]) p.d[i] = p.sigma[i];
          else p.d[i] = std::max(p.d[i], p.d[i] + 0.5 * (room - p.d[i]));
        }
      }
      for (std::size_t i = 0; i < N && all_full; ++i) all_full = p.d[i] >= p.sigma[i];
      if (all_full) break;
    }
    if (sweep >= max_sweeps)
      throw RunError("initial state: Monte-Carlo inflation did not reach phi = " + format_number(box.phi_realised) + " in " +
                     std::to_string(max_sweeps) + " sweeps");
    // Then as many sweeps again at the full sizes: the spheres that grew until they touched
    // leave an excess of near contacts. Measured as the elastic collision rate over the first
    // 2 cpp over Enskog's (`granmix run scenes/default.toml --set mixture.phi=P --set box.N=8000
    // --set mixture.alpha=1 --set run.cpp=2 --set run.skip_cpp=0 --json`), this generator with
    // these sweeps / without them / the one before 2026-12-22 (x 0.95, no relaxation): phi = 0.45
    // 0.992 / 1.065 / 1.059, 0.5 1.046 / 1.236 / 1.067, 0.55 1.169 / - / 1.164 (8.9 s against
    // 68 s). Test InitialState.DenseStateHasNoExcessOfContacts.
    const int inflation = sweep + 1;
    for (int r = 0; r < inflation; ++r) {
      if (interrupted()) throw_interrupted_while("relaxing the initial state (Monte-Carlo sweep " + std::to_string(r) + ")");
      for (std::size_t n = 0; n < N; ++n) move();
    }
    if (sweeps) *sweeps = 2 * inflation;
  }
  out.x = std::move(p.x);
  out.y = std::move(p.y);
  out.z = std::move(p.z);
}

void maxwellian_velocities(std::uint64_t seed, double T, Snapshot& out) {
  if (!(T > 0.0)) throw InputError("initial state: temperature must be > 0, got " + format_number(T));
  const std::size_t N = out.species.size();
  const int s = static_cast<int>(out.mass.size());
  Rng rng(seed);
  out.vx.resize(N); out.vy.resize(N); out.vz.resize(N);
  std::vector<std::int64_t> count(static_cast<std::size_t>(s), 0);
  for (std::size_t i = 0; i < N; ++i) {
    const double sd = std::sqrt(T / out.mass[out.species[i]]);
    out.vx[i] = sd * rng.normal();
    out.vy[i] = sd * rng.normal();
    out.vz[i] = sd * rng.normal();
    ++count[out.species[i]];
  }
  const bool per_species = *std::min_element(count.begin(), count.end()) >= 2;
  // zero momentum: per species when possible (then each species can be set to T_i = T exactly)
  std::vector<double> P(static_cast<std::size_t>(3 * s), 0.0), Ms(static_cast<std::size_t>(s), 0.0);
  for (std::size_t i = 0; i < N; ++i) {
    const int a = per_species ? out.species[i] : 0;
    const double m = out.mass[out.species[i]];
    P[3 * a] += m * out.vx[i]; P[3 * a + 1] += m * out.vy[i]; P[3 * a + 2] += m * out.vz[i];
    Ms[a] += m;
  }
  std::vector<double> ke(static_cast<std::size_t>(s), 0.0);
  for (std::size_t i = 0; i < N; ++i) {
    const int a = per_species ? out.species[i] : 0;
    out.vx[i] -= P[3 * a] / Ms[a]; out.vy[i] -= P[3 * a + 1] / Ms[a]; out.vz[i] -= P[3 * a + 2] / Ms[a];
    ke[a] += out.mass[out.species[i]] *
             (out.vx[i] * out.vx[i] + out.vy[i] * out.vy[i] + out.vz[i] * out.vz[i]);
  }
  std::vector<double> f(static_cast<std::size_t>(s), 1.0);
  if (per_species) {
    for (int a = 0; a < s; ++a) f[a] = std::sqrt(3.0 * T * static_cast<double>(count[a]) / ke[a]);
  } else {
    f[0] = std::sqrt(3.0 * T * static_cast<double>(N) / ke[0]);
  }
  for (std::size_t i = 0; i < N; ++i) {
    const double g = f[per_species ? out.species[i] : 0];
    out.vx[i] *= g; out.vy[i] *= g; out.vz[i] *= g;
  }
}

Snapshot make_initial_state(const Mixture& m, const BoxCount& box, std::uint64_t seed) {
  Snapshot s;
  random_positions(m, box, seed, s);
  maxwellian_velocities(seed ^ 0x5bd1e9955bd1e995ULL, 1.0, s);
  return s;
}

}  // namespace granmix::core
