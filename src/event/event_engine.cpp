/// \file event_engine.cpp
/// The event-driven hard-sphere engine (design notes in include/granmix/engine/event.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "granmix/core/error.hpp"
#include "granmix/core/initial_state.hpp"
#include "granmix/engine/event.hpp"
#include "granmix/physics/hard_sphere.hpp"
#include "granmix/theory/enskog.hpp"

namespace granmix::engine {

namespace {
constexpr double kPi = 3.14159265358979323846;
using physics::kNever;

struct HeapEntry {
  double t;
  std::int32_t id;
};

/// Enskog collisions per particle per unit time at T_i = 1 (all species), and chi at contact.
double enskog_cpp_rate_T1(const core::Mixture& m, double n_total, double phi) {
  theory::MixtureParams p;
  p.mass = m.mass;
  p.diameter = m.diameter;
  p.fraction = m.fraction;
  const int s = m.species();
  p.alpha = Eigen::MatrixXd::Ones(s, s);
  p.phi = phi;
  const Eigen::MatrixXd chi = theory::chi_bmcsl(p);
  double rate = 0.0;
  for (int a = 0; a < s; ++a)
    for (int b = 0; b < s; ++b) {
      const double sab = m.sigma_ij(a, b);
      rate += m.fraction[a] * m.fraction[b] * n_total * chi(a, b) * sab * sab *
              std::sqrt(8.0 * kPi * (1.0 / m.mass[a] + 1.0 / m.mass[b]));
    }
  return rate;
}

std::string num(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}
}  // namespace

class EventEngine::Impl {
 public:
  Impl(const core::Mixture& mixture, const core::EngineSettings& es, const core::RunSettings& rs,
       const core::Snapshot& init) {
    mixture.validate();
    s_ = mixture.species();
    if (s_ > 255) throw core::InputError("event engine: at most 255 species");
    N_ = static_cast<std::int32_t>(init.size());
    if (N_ < 2) throw core::InputError("event engine: at least 2 particles are required");
    L_ = init.L;
    if (!(L_ > 0.0)) throw core::InputError("event engine: box side must be > 0, got " + num(L_));
    mass_ = mixture.mass;
    sig_.resize(static_cast<std::size_t>(s_ * s_));
    alpha_ = mixture.alpha;
    double sigma_max = 0.0;
    for (int a = 0; a < s_; ++a) {
      sigma_max = std::max(sigma_max, mixture.diameter[a]);
      for (int b = 0; b < s_; ++b) sig_[a * s_ + b] = mixture.sigma_ij(a, b);
    }
    if (!(L_ > 2.0 * sigma_max))
      throw core::InputError("event engine: box side L = " + num(L_) + " must exceed 2 sigma_max = " +
                             num(2.0 * sigma_max));
    reference_ = es.reference;
    rescale_ = rs.rescale;
    tc_ = es.tc;
    if (!(tc_ >= 0.0) || !std::isfinite(tc_))
      throw core::InputError("engine.tc = " + num(tc_) + " is outside the allowed range [0, inf)");

    // particles
    x_ = init.x; y_ = init.y; z_ = init.z;
    vx_ = init.vx; vy_ = init.vy; vz_ = init.vz;
    if (x_.size() != static_cast<std::size_t>(N_) || vx_.size() != x_.size() || init.species.size() != x_.size())
      throw core::InputError("event engine: inconsistent initial state arrays");
    sp_.resize(N_);
    std::vector<std::int64_t> count(static_cast<std::size_t>(s_), 0);
    for (std::int32_t i = 0; i < N_; ++i) {
      const int a = init.species[i];
      if (a < 0 || a >= s_) throw core::InputError("event engine: species id out of range in the initial state");
      sp_[i] = static_cast<std::uint8_t>(a);
      ++count[a];
      x_[i] -= L_ * std::floor(x_[i] / L_);
      y_[i] -= L_ * std::floor(y_[i] / L_);
      z_[i] -= L_ * std::floor(z_[i] / L_);
    }
    Ni_ = count;
    t_.assign(N_, 0.0);
    counter_.assign(N_, 0);
    coll_time_.assign(N_, kNever);
    partner_.assign(N_, -1);
    partner_count_.assign(N_, 0);
    last_coll_.assign(N_, -std::numeric_limits<double>::infinity());

    // thermodynamic constants
    const double n = static_cast<double>(N_) / (L_ * L_ * L_);
    double vol = 0.0;
    for (int a = 0; a < s_; ++a) vol += static_cast<double>(count[a]) * kPi / 6.0 * std::pow(mixture.diameter[a], 3);
    const double phi = vol / (L_ * L_ * L_);
    if (!(phi < core::kPhiRandomClosePacking))
      throw core::InputError("event engine: initial state has phi = " + num(phi) + " >= 0.64");
    core::Mixture realised = mixture;
    for (int a = 0; a < s_; ++a) realised.fraction[a] = static_cast<double>(count[a]) / N_;
    rate1_ = enskog_cpp_rate_T1(realised, n, phi);
    const double sref = mixture.sigma_ref();
    nuH_coef_ = 16.0 * std::sqrt(kPi) / 5.0 * n * sref * sref / std::sqrt(mixture.mbar());

    if (!reference_) choose_cells(realised, n);
    if (!reference_) build_cells();

    KE_ = exact_kinetic_energy();
    KE_target_ = KE_;
    update_temperature();
    pair_coll_.assign(static_cast<std::size_t>(s_ * s_), 0);
    stall_window_ = 100 * static_cast<std::uint64_t>(N_) + 1000000;

    // overlap check of the initial state, then the first predictions
    const double g = min_gap_over_sigma();
    if (g < -1e-9)
      throw core::InputError("event engine: the initial state overlaps (smallest gap " + num(g) + " sigma_ij)");
    heap_.resize(N_);
    hpos_.resize(N_);
    for (std::int32_t i = 0; i < N_; ++i) {
      predict_collision(i);
      heap_[i] = HeapEntry{event_key(i), i};
      hpos_[i] = i;
    }
    heapify();
  }

  // ---- configuration -----------------------------------------------------------------------
  void choose_cells(const core::Mixture& m, double n) {
    double smax = 0.0;
    for (int a = 0; a < s_; ++a) smax = std::max(smax, m.diameter[a]);
    theory::MixtureParams p;
    p.mass = m.mass; p.diameter = m.diameter; p.fraction = m.fraction;
    p.alpha = Eigen::MatrixXd::Ones(s_, s_);
    double vol = 0.0;
    for (int a = 0; a < s_; ++a) vol += m.fraction[a] * kPi / 6.0 * std::pow(m.diameter[a], 3);
    p.phi = n * vol;
    const Eigen::MatrixXd chi = theory::chi_bmcsl(p);
    double best = std::numeric_limits<double>::infinity();
    int bestM = 0;
    for (int k = 1; k <= 4; ++k) {
      // memory: at most ~2 cells per particle (wider cells than sigma_max / k are still correct)
      const int Mmem = static_cast<int>(std::floor(std::cbrt(std::max(27.0, 2.0 * N_)) + 1e-9));
      const int M = std::min(static_cast<int>(std::floor(L_ / (smax / k * (1.0 + 1e-9)))), Mmem);
      if (M < 3 || M > 32000) continue;
      const double w = L_ / M;
      std::vector<int> r(static_cast<std::size_t>(s_ * s_));
      int rmax = 0;
      for (int a = 0; a < s_; ++a)
        for (int b = 0; b < s_; ++b) {
          r[a * s_ + b] = static_cast<int>(std::ceil(m.sigma_ij(a, b) / w + 1e-9));
          rmax = std::max(rmax, r[a * s_ + b]);
        }
      if (M < 2 * rmax + 1) continue;
      // cost per unit time and particle (units: candidate-pair evaluations)
      double cost = 0.0;
      for (int a = 0; a < s_; ++a) {
        int ra = 0;
        double cand = 0.0, nu = 0.0, layer = 0.0;
        for (int b = 0; b < s_; ++b) ra = std::max(ra, r[a * s_ + b]);
        for (int b = 0; b < s_; ++b) {
          const double e = (2.0 * r[a * s_ + b] + 1.0) * w;
          cand += m.fraction[b] * n * e * e * e;
          const double sab = m.sigma_ij(a, b);
          nu += m.fraction[b] * n * chi(a, b) * sab * sab * std::sqrt(8.0 * kPi * (1.0 / m.mass[a] + 1.0 / m.mass[b]));
        }
        const double cells = std::pow(2.0 * ra + 1.0, 3);
        const double full = cand + 0.5 * cells;
        std::vector<int> distinct;
        for (int b = 0; b < s_; ++b)
          if (std::find(distinct.begin(), distinct.end(), r[a * s_ + b]) == distinct.end()) distinct.push_back(r[a * s_ + b]);
        for (int rr : distinct) layer += (2.0 * rr + 1.0) * (2.0 * rr + 1.0) * (0.5 + n * w * w * w);
        const double cross_rate = 3.0 * std::sqrt(2.0 / (kPi * m.mass[a])) / w;
        cost += m.fraction[a] * (nu * 2.5 * full + cross_rate * (15.0 + layer));
      }
      if (cost < best) {
        best = cost;
        bestM = M;
      }
    }
    if (bestM == 0) {  // box too small for a useful grid: the all-pairs path is exact there
      reference_ = true;
      return;
    }
    M_ = bestM;
    w_ = L_ / M_;
    range_ab_.assign(static_cast<std::size_t>(s_ * s_), 0);
    range_a_.assign(static_cast<std::size_t>(s_), 0);
    layers_.assign(static_cast<std::size_t>(s_), {});
    for (int a = 0; a < s_; ++a)
      for (int b = 0; b < s_; ++b) {
        const int r = static_cast<int>(std::ceil(m.sigma_ij(a, b) / w_ + 1e-9));
        range_ab_[a * s_ + b] = r;
        range_a_[a] = std::max(range_a_[a], r);
        if (std::find(layers_[a].begin(), layers_[a].end(), r) == layers_[a].end()) layers_[a].push_back(r);
      }
  }

  void build_cells() {
    head_.assign(static_cast<std::size_t>(M_) * M_ * M_, -1);
    next_.assign(N_, -1);
    prev_.assign(N_, -1);
    lc_.assign(static_cast<std::size_t>(3) * N_, 0);
    img_.assign(static_cast<std::size_t>(3) * N_, 0);
    for (std::int32_t i = 0; i < N_; ++i) {
      const double p[3] = {x_[i], y_[i], z_[i]};
      for (int d = 0; d < 3; ++d) {
        int c = static_cast<int>(std::floor(p[d] / w_));
        c = std::min(std::max(c, 0), M_ - 1);
        lc_[3 * i + d] = static_cast<std::int16_t>(c);
      }
      list_insert(i);
    }
  }

  int cell_of(std::int32_t i) const {
    return (lc_[3 * i + 2] * M_ + lc_[3 * i + 1]) * M_ + lc_[3 * i];
  }
  void list_insert(std::int32_t i) {
    const int c = cell_of(i);
    prev_[i] = -1;
    next_[i] = head_[c];
    if (head_[c] >= 0) prev_[head_[c]] = i;
    head_[c] = i;
  }
  void list_remove(std::int32_t i) {
    if (prev_[i] >= 0) next_[prev_[i]] = next_[i];
    else head_[cell_of(i)] = next_[i];
    if (next_[i] >= 0) prev_[next_[i]] = prev_[i];
  }

  // ---- pair mathematics --------------------------------------------------------------------
  /// Absolute collision time of i with j's image shifted by (kx, ky, kz) L, from the pair state
  /// at t_ref = max(t_i, t_j) only (bitwise reproducible whoever asks and whenever).
  double pair_time(std::int32_t i, std::int32_t j, int kx, int ky, int kz) const {
    const double tr = std::max(t_[i], t_[j]);
    const double di = tr - t_[i], dj = tr - t_[j];
    const double rx = ((x_[i] + vx_[i] * di) - (x_[j] + vx_[j] * dj)) - static_cast<double>(kx) * L_;
    const double ry = ((y_[i] + vy_[i] * di) - (y_[j] + vy_[j] * dj)) - static_cast<double>(ky) * L_;
    const double rz = ((z_[i] + vz_[i] * di) - (z_[j] + vz_[j] * dj)) - static_cast<double>(kz) * L_;
    const double dt = physics::collision_delay(rx, ry, rz, vx_[i] - vx_[j], vy_[i] - vy_[j], vz_[i] - vz_[j],
                                               sig_[sp_[i] * s_ + sp_[j]]);
    return dt >= kNever ? kNever : tr + dt;
  }

  /// Image offsets of the neighbour cell at list coordinate lc_i + d relative to particle j.
  int image_of(std::int32_t i, int dim, int d, std::int32_t j) const {
    const int c = lc_[3 * i + dim] + d;
    const int wrap = c < 0 ? -1 : (c >= M_ ? 1 : 0);
    return img_[3 * i + dim] + wrap - img_[3 * j + dim];
  }

  /// Loops over the candidates j of particle i in the cells at offsets [lo_d, hi_d] per dimension.
  template <class F>
  void for_cells(std::int32_t i, const int lo[3], const int hi[3], F&& f) const {
    const int ci[3] = {lc_[3 * i], lc_[3 * i + 1], lc_[3 * i + 2]};
    for (int dz = lo[2]; dz <= hi[2]; ++dz) {
      int cz = ci[2] + dz, wz = 0;
      if (cz < 0) { cz += M_; wz = -1; } else if (cz >= M_) { cz -= M_; wz = 1; }
      for (int dy = lo[1]; dy <= hi[1]; ++dy) {
        int cy = ci[1] + dy, wy = 0;
        if (cy < 0) { cy += M_; wy = -1; } else if (cy >= M_) { cy -= M_; wy = 1; }
        const int row = (cz * M_ + cy) * M_;
        for (int dx = lo[0]; dx <= hi[0]; ++dx) {
          int cx = ci[0] + dx, wx = 0;
          if (cx < 0) { cx += M_; wx = -1; } else if (cx >= M_) { cx -= M_; wx = 1; }
          for (std::int32_t j = head_[row + cx]; j >= 0; j = next_[j]) {
            if (j == i) continue;
            f(j, img_[3 * i] + wx - img_[3 * j], img_[3 * i + 1] + wy - img_[3 * j + 1],
              img_[3 * i + 2] + wz - img_[3 * j + 2]);
          }
        }
      }
    }
  }

  /// Full prediction of i's best collision (all candidates).
  void predict_collision(std::int32_t i) {
    double best = kNever;
    std::int32_t bp = -1;
    if (reference_) {
      for (std::int32_t j = 0; j < N_; ++j) {
        if (j == i) continue;
        const double tr = std::max(t_[i], t_[j]);
        const double di = tr - t_[i], dj = tr - t_[j];
        const int k0x = static_cast<int>(std::nearbyint(((x_[i] + vx_[i] * di) - (x_[j] + vx_[j] * dj)) / L_));
        const int k0y = static_cast<int>(std::nearbyint(((y_[i] + vy_[i] * di) - (y_[j] + vy_[j] * dj)) / L_));
        const int k0z = static_cast<int>(std::nearbyint(((z_[i] + vz_[i] * di) - (z_[j] + vz_[j] * dj)) / L_));
        for (int kz = k0z - 1; kz <= k0z + 1; ++kz)
          for (int ky = k0y - 1; ky <= k0y + 1; ++ky)
            for (int kx = k0x - 1; kx <= k0x + 1; ++kx) {
              const double t = pair_time(i, j, kx, ky, kz);
              if (t < best) { best = t; bp = j; }
            }
      }
    } else {
      const int r = range_a_[sp_[i]];
      const int lo[3] = {-r, -r, -r}, hi[3] = {r, r, r};
      for_cells(i, lo, hi, [&](std::int32_t j, int kx, int ky, int kz) {
        const double t = pair_time(i, j, kx, ky, kz);
        if (t < best) { best = t; bp = j; }
      });
    }
    set_collision(i, best, bp);
  }

  void set_collision(std::int32_t i, double t, std::int32_t j) {
    if (j >= 0 && t < now_) t = now_;  // never in the past (round-off)
    coll_time_[i] = j >= 0 ? t : kNever;
    partner_[i] = j;
    partner_count_[i] = j >= 0 ? counter_[j] : 0;
  }

  /// Next cell crossing of i: time (not clamped), dimension and direction.
  double crossing(std::int32_t i, int& dim, int& dir) const {
    double best = kNever;
    dim = -1;
    dir = 0;
    const double p[3] = {x_[i], y_[i], z_[i]};
    const double v[3] = {vx_[i], vy_[i], vz_[i]};
    for (int d = 0; d < 3; ++d) {
      const double lo = static_cast<double>(lc_[3 * i + d] + M_ * img_[3 * i + d]) * w_;
      const double dl = physics::slab_exit_delay(p[d], v[d], lo, lo + w_);
      if (dl < kNever && t_[i] + dl < best) {
        best = t_[i] + dl;
        dim = d;
        dir = v[d] > 0.0 ? 1 : -1;
      }
    }
    return best;
  }

  double event_key(std::int32_t i) const {
    double t = coll_time_[i];
    if (!reference_) {
      int d, dir;
      const double tx = std::max(crossing(i, d, dir), now_);
      if (tx < t) t = tx;
    }
    return t;
  }

  // ---- heap --------------------------------------------------------------------------------
  void heap_swap_place(std::size_t k, const HeapEntry& e) {
    heap_[k] = e;
    hpos_[e.id] = static_cast<std::int32_t>(k);
  }
  void sift_up(std::size_t k) {
    const HeapEntry e = heap_[k];
    while (k > 0) {
      const std::size_t p = (k - 1) / 2;
      if (!(e.t < heap_[p].t)) break;
      heap_swap_place(k, heap_[p]);
      k = p;
    }
    heap_swap_place(k, e);
  }
  void sift_down(std::size_t k) {
    const HeapEntry e = heap_[k];
    const std::size_t n = heap_.size();
    for (;;) {
      std::size_t c = 2 * k + 1;
      if (c >= n) break;
      if (c + 1 < n && heap_[c + 1].t < heap_[c].t) ++c;
      if (!(heap_[c].t < e.t)) break;
      heap_swap_place(k, heap_[c]);
      k = c;
    }
    heap_swap_place(k, e);
  }
  void heap_update(std::int32_t i, double t) {
    const std::size_t k = static_cast<std::size_t>(hpos_[i]);
    const double old = heap_[k].t;
    heap_[k].t = t;
    if (t < old) sift_up(k);
    else sift_down(k);
  }
  void heapify() {
    for (std::size_t k = heap_.size() / 2; k-- > 0;) sift_down(k);
  }

  // ---- dynamics ----------------------------------------------------------------------------
  void advance_particle(std::int32_t i) {
    const double dt = now_ - t_[i];
    x_[i] += vx_[i] * dt;
    y_[i] += vy_[i] * dt;
    z_[i] += vz_[i] * dt;
    t_[i] = now_;
  }

  void step() {
    const HeapEntry top = heap_[0];
    const std::int32_t i = top.id;
    now_ = top.t;
    ++events_;
    if (events_ - stall_events_ >= stall_window_) check_stall();
    if (partner_[i] >= 0 && coll_time_[i] <= top.t) {
      const std::int32_t j = partner_[i];
      if (partner_count_[i] != counter_[j]) {  // stale: the partner has collided since
        predict_collision(i);
        heap_update(i, event_key(i));
        return;
      }
      execute_collision(i, j);
      return;
    }
    if (reference_) {  // nothing left for i (cannot happen with >= 2 moving particles)
      heap_update(i, kNever);
      return;
    }
    cell_crossing(i);
  }

  void cell_crossing(std::int32_t i) {
    int dim, dir;
    crossing(i, dim, dir);
    if (dim < 0) {  // at rest: no crossing, no collision predicted
      heap_update(i, coll_time_[i]);
      return;
    }
    list_remove(i);
    int c = lc_[3 * i + dim] + dir;
    if (c >= M_) { c = 0; ++img_[3 * i + dim]; }
    else if (c < 0) { c = M_ - 1; --img_[3 * i + dim]; }
    lc_[3 * i + dim] = static_cast<std::int16_t>(c);
    list_insert(i);
    // new neighbours: the face layer at distance r for each distinct pair range r of i's species
    double best = coll_time_[i];
    std::int32_t bp = partner_[i];
    bool changed = false;
    for (int r : layers_[sp_[i]]) {
      int lo[3] = {-r, -r, -r}, hi[3] = {r, r, r};
      lo[dim] = hi[dim] = dir * r;
      for_cells(i, lo, hi, [&](std::int32_t j, int kx, int ky, int kz) {
        const double t = pair_time(i, j, kx, ky, kz);
        if (t < best) { best = t; bp = j; changed = true; }
      });
    }
    if (changed) set_collision(i, best, bp);
    heap_update(i, event_key(i));
  }

  void execute_collision(std::int32_t i, std::int32_t j) {
    tau_ += 0.5 * nuH_coef_ * sqrtT_ * (now_ - t_tau_);
    t_tau_ = now_;
    advance_particle(i);
    advance_particle(j);
    double rx = x_[i] - x_[j], ry = y_[i] - y_[j], rz = z_[i] - z_[j];
    rx -= L_ * std::nearbyint(rx / L_);
    ry -= L_ * std::nearbyint(ry / L_);
    rz -= L_ * std::nearbyint(rz / L_);
    const int a = sp_[i], b = sp_[j];
    double alpha = force_elastic_ ? 1.0 : alpha_[a * s_ + b];
    if (tc_abs_ > 0.0 && (now_ - last_coll_[i] < tc_abs_ || now_ - last_coll_[j] < tc_abs_)) {
      if (alpha < 1.0) ++tc_elastic_;
      alpha = 1.0;
    }
    const physics::CollisionResult res =
        physics::collide(rx, ry, rz, vx_[i] - vx_[j], vy_[i] - vy_[j], vz_[i] - vz_[j], mass_[a], mass_[b], alpha);
    vx_[i] += res.dvix; vy_[i] += res.dviy; vz_[i] += res.dviz;
    vx_[j] += res.dvjx; vy_[j] += res.dvjy; vz_[j] += res.dvjz;
    KE_ -= res.dissipated;
    virial_ += sig_[a * s_ + b] * res.impulse;
    last_coll_[i] = last_coll_[j] = now_;
    ++counter_[i];
    ++counter_[j];
    ++ncoll_;
    ++pair_coll_[std::min(a, b) * s_ + std::max(a, b)];
    if (log_on_) log_.push_back(CollisionRecord{std::min(i, j), std::max(i, j), now_});
    predict_collision(i);
    heap_update(i, event_key(i));
    predict_collision(j);
    heap_update(j, event_key(j));
    update_temperature();
    if (rescale_ && KE_ < 0.5 * KE_target_) rescale_velocities();
  }

  void update_temperature() {
    sqrtT_ = std::sqrt(std::max(KE_, 0.0) * 2.0 / (3.0 * N_));
    tc_abs_ = (tc_ > 0.0 && sqrtT_ > 0.0) ? tc_ / (rate1_ * sqrtT_) : 0.0;
  }

  double exact_kinetic_energy() const {
    double ke = 0.0;
    for (std::int32_t i = 0; i < N_; ++i)
      ke += 0.5 * mass_[sp_[i]] * (vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i]);
    return ke;
  }

  /// Synchronise all particles to now and wrap them into the box.
  void synchronise() {
    for (std::int32_t i = 0; i < N_; ++i) {
      advance_particle(i);
      const double kx = std::floor(x_[i] / L_), ky = std::floor(y_[i] / L_), kz = std::floor(z_[i] / L_);
      x_[i] -= kx * L_;
      y_[i] -= ky * L_;
      z_[i] -= kz * L_;
      if (!reference_) {
        img_[3 * i] = static_cast<std::int16_t>(img_[3 * i] - static_cast<int>(kx));
        img_[3 * i + 1] = static_cast<std::int16_t>(img_[3 * i + 1] - static_cast<int>(ky));
        img_[3 * i + 2] = static_cast<std::int16_t>(img_[3 * i + 2] - static_cast<int>(kz));
      }
    }
  }

  void rescale_velocities() {
    tau_ += 0.5 * nuH_coef_ * sqrtT_ * (now_ - t_tau_);
    t_tau_ = now_;
    t_unscaled_acc_ += std::exp(ln_scale_) * (now_ - t_at_scale_);
    t_at_scale_ = now_;
    synchronise();
    const double ke = exact_kinetic_energy();
    if (!(ke > 0.0)) throw core::RunError("event engine: kinetic energy is zero, cannot rescale");
    const double f = std::sqrt(KE_target_ / ke);
    for (std::int32_t i = 0; i < N_; ++i) {
      vx_[i] *= f;
      vy_[i] *= f;
      vz_[i] *= f;
    }
    KE_ = exact_kinetic_energy();
    ln_scale_ += std::log(f);
    for (std::int32_t i = 0; i < N_; ++i) {
      if (coll_time_[i] < kNever) coll_time_[i] = now_ + (coll_time_[i] - now_) / f;
      if (std::isfinite(last_coll_[i])) last_coll_[i] = now_ - (now_ - last_coll_[i]) / f;
    }
    for (std::size_t k = 0; k < heap_.size(); ++k) heap_[k].t = event_key(heap_[k].id);
    heapify();
    update_temperature();
  }

  void check_stall() {
    const double mft = sqrtT_ > 0.0 ? 1.0 / (rate1_ * sqrtT_) : kNever;
    if (now_ - stall_time_ < 1e-9 * mft)
      throw core::RunError("event engine: the run stalls (" + std::to_string(events_ - stall_events_) +
                           " events while the clock advanced " + num(now_ - stall_time_) +
                           ", less than 1e-9 mean free times): inelastic collapse? Enable or raise engine.tc");
    stall_events_ = events_;
    stall_time_ = now_;
  }

  void advance_collisions(std::uint64_t n) {
    const std::uint64_t target = ncoll_ + n;
    while (ncoll_ < target) step();
  }
  void advance_to_cpp(double cpp) {
    const double target = std::ceil(cpp * 0.5 * N_ - 1e-9);
    if (target > static_cast<double>(ncoll_)) advance_collisions(static_cast<std::uint64_t>(target) - ncoll_);
  }

  /// Elastic equilibration, then all cooling clocks and counters start at zero.
  void equilibrate(double cpp) {
    if (cpp > 0.0) {
      force_elastic_ = true;
      advance_to_cpp(cpp);
      force_elastic_ = false;
    }
    ncoll_ = 0;
    events_ = 0;
    stall_events_ = 0;
    stall_time_ = now_;
    tc_elastic_ = 0;
    virial_ = 0.0;
    std::fill(pair_coll_.begin(), pair_coll_.end(), 0);
    tau_ = 0.0;
    t_tau_ = now_;
    t_unscaled_acc_ = 0.0;
    t_at_scale_ = now_;
    ln_scale_ = 0.0;
    KE_ = exact_kinetic_energy();
    KE_target_ = KE_;
    update_temperature();
  }

  // ---- observation -------------------------------------------------------------------------
  double pos(const std::vector<double>& x, const std::vector<double>& v, std::int32_t i) const {
    return x[i] + v[i] * (now_ - t_[i]);
  }

  double min_gap_impl(bool relative) const {
    double g = std::numeric_limits<double>::infinity();
    auto gap = [&](std::int32_t i, std::int32_t j, int kx, int ky, int kz) {
      const double rx = (pos(x_, vx_, i) - pos(x_, vx_, j)) - kx * L_;
      const double ry = (pos(y_, vy_, i) - pos(y_, vy_, j)) - ky * L_;
      const double rz = (pos(z_, vz_, i) - pos(z_, vz_, j)) - kz * L_;
      const double sab = sig_[sp_[i] * s_ + sp_[j]];
      const double d = std::sqrt(rx * rx + ry * ry + rz * rz) - sab;
      g = std::min(g, relative ? d / sab : d);
    };
    if (reference_) {
      for (std::int32_t i = 0; i < N_; ++i)
        for (std::int32_t j = i + 1; j < N_; ++j) {
          const double dx = pos(x_, vx_, i) - pos(x_, vx_, j), dy = pos(y_, vy_, i) - pos(y_, vy_, j),
                       dz = pos(z_, vz_, i) - pos(z_, vz_, j);
          gap(i, j, static_cast<int>(std::nearbyint(dx / L_)), static_cast<int>(std::nearbyint(dy / L_)),
              static_cast<int>(std::nearbyint(dz / L_)));
        }
    } else {
      for (std::int32_t i = 0; i < N_; ++i) {
        const int r = range_a_[sp_[i]];
        const int lo[3] = {-r, -r, -r}, hi[3] = {r, r, r};
        for_cells(i, lo, hi, [&](std::int32_t j, int kx, int ky, int kz) {
          if (j > i) gap(i, j, kx, ky, kz);
        });
      }
    }
    return g;
  }
  double min_gap_over_sigma() const { return min_gap_impl(true); }

  Observables observe() const {
    Observables o;
    const double S = std::exp(ln_scale_);
    o.time = t_unscaled_acc_ + S * (now_ - t_at_scale_);
    o.cpp = 2.0 * static_cast<double>(ncoll_) / N_;
    o.tau = tau_ + 0.5 * nuH_coef_ * sqrtT_ * (now_ - t_tau_);
    double P[3] = {0, 0, 0}, M = 0;
    for (std::int32_t i = 0; i < N_; ++i) {
      const double m = mass_[sp_[i]];
      P[0] += m * vx_[i]; P[1] += m * vy_[i]; P[2] += m * vz_[i];
      M += m;
    }
    const double V[3] = {P[0] / M, P[1] / M, P[2] / M};
    std::vector<double> sum(static_cast<std::size_t>(s_), 0.0);
    for (std::int32_t i = 0; i < N_; ++i) {
      const double ux = vx_[i] - V[0], uy = vy_[i] - V[1], uz = vz_[i] - V[2];
      sum[sp_[i]] += mass_[sp_[i]] * (ux * ux + uy * uy + uz * uz);
    }
    o.T_i.resize(static_cast<std::size_t>(s_));
    o.T = 0.0;
    for (int a = 0; a < s_; ++a) {
      o.T_i[a] = Ni_[a] > 0 ? sum[a] / (3.0 * static_cast<double>(Ni_[a])) : 0.0;
      o.T += static_cast<double>(Ni_[a]) / N_ * o.T_i[a];
    }
    o.lnT_unscaled = std::log(o.T) - 2.0 * ln_scale_;
    o.T_unscaled = std::exp(o.lnT_unscaled);
    o.collisions.assign(static_cast<std::size_t>(s_ * s_), 0);
    for (int a = 0; a < s_; ++a)
      for (int b = a; b < s_; ++b) o.collisions[a * s_ + b] = o.collisions[b * s_ + a] = pair_coll_[a * s_ + b];
    o.events = events_;
    o.tc_elastic = tc_elastic_;
    o.virial = virial_;
    o.min_gap = min_gap_impl(false);
    return o;
  }

  core::Snapshot snapshot() const {
    core::Snapshot sn;
    sn.L = L_;
    sn.time = now_;
    sn.cpp = 2.0 * static_cast<double>(ncoll_) / N_;
    sn.tau = tau_ + 0.5 * nuH_coef_ * sqrtT_ * (now_ - t_tau_);
    sn.x.resize(N_); sn.y.resize(N_); sn.z.resize(N_);
    sn.vx = vx_; sn.vy = vy_; sn.vz = vz_;
    sn.species.resize(N_);
    auto wrap = [&](double v) {
      double w = v - L_ * std::floor(v / L_);
      return w >= L_ ? 0.0 : w;
    };
    for (std::int32_t i = 0; i < N_; ++i) {
      sn.x[i] = wrap(pos(x_, vx_, i));
      sn.y[i] = wrap(pos(y_, vy_, i));
      sn.z[i] = wrap(pos(z_, vz_, i));
      sn.species[i] = sp_[i];
    }
    sn.mass = mass_;
    sn.diameter.resize(static_cast<std::size_t>(s_));
    for (int a = 0; a < s_; ++a) sn.diameter[a] = sig_[a * s_ + a];
    return sn;
  }

  std::size_t memory_bytes() const {
    auto b = [](const auto& v) { return v.capacity() * sizeof(typename std::decay_t<decltype(v)>::value_type); };
    return b(x_) + b(y_) + b(z_) + b(vx_) + b(vy_) + b(vz_) + b(t_) + b(sp_) + b(lc_) + b(img_) + b(next_) +
           b(prev_) + b(head_) + b(counter_) + b(coll_time_) + b(partner_) + b(partner_count_) + b(last_coll_) +
           b(heap_) + b(hpos_);
  }

  // configuration
  int s_ = 1;
  std::int32_t N_ = 0;
  double L_ = 0;
  std::vector<double> mass_, sig_, alpha_;
  std::vector<std::int64_t> Ni_;
  bool reference_ = false, rescale_ = true, force_elastic_ = false;
  double tc_ = 0, tc_abs_ = 0, rate1_ = 0, nuH_coef_ = 0;
  // cells
  int M_ = 0;
  double w_ = 0;
  std::vector<int> range_ab_, range_a_;
  std::vector<std::vector<int>> layers_;
  std::vector<std::int32_t> head_, next_, prev_;
  std::vector<std::int16_t> lc_, img_;
  // particles
  std::vector<double> x_, y_, z_, vx_, vy_, vz_, t_;
  std::vector<std::uint8_t> sp_;
  std::vector<std::uint32_t> counter_, partner_count_;
  std::vector<double> coll_time_, last_coll_;
  std::vector<std::int32_t> partner_;
  std::vector<HeapEntry> heap_;
  std::vector<std::int32_t> hpos_;
  // clocks and energy
  double now_ = 0, KE_ = 0, KE_target_ = 0, sqrtT_ = 0;
  double ln_scale_ = 0, t_unscaled_acc_ = 0, t_at_scale_ = 0, tau_ = 0, t_tau_ = 0;
  // counters
  std::uint64_t ncoll_ = 0, events_ = 0, tc_elastic_ = 0;
  std::vector<std::uint64_t> pair_coll_;
  double virial_ = 0;
  std::uint64_t stall_window_ = 0, stall_events_ = 0;
  double stall_time_ = 0;
  bool log_on_ = false;
  std::vector<CollisionRecord> log_;
};

EventEngine::EventEngine(const core::Mixture& mixture, const core::EngineSettings& engine,
                         const core::RunSettings& run, const core::Snapshot& initial)
    : impl_(std::make_unique<Impl>(mixture, engine, run, initial)) {
  impl_->equilibrate(0.0);
}

EventEngine::EventEngine(const core::Scene& scene, const core::BoxCount& box, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(scene.mixture, scene.engine, scene.run,
                                   core::make_initial_state(scene.mixture, box, seed))) {
  if (!(scene.run.equilibrate_cpp >= 0.0))
    throw core::InputError("run.equilibrate_cpp = " + num(scene.run.equilibrate_cpp) + " must be >= 0");
  impl_->equilibrate(scene.run.equilibrate_cpp);
}

EventEngine::~EventEngine() = default;

void EventEngine::advance_to_cpp(double cpp) { impl_->advance_to_cpp(cpp); }
Observables EventEngine::observe() const { return impl_->observe(); }
core::Snapshot EventEngine::snapshot() const { return impl_->snapshot(); }
void EventEngine::advance_collisions(std::uint64_t n) { impl_->advance_collisions(n); }
void EventEngine::record_collisions(bool on) { impl_->log_on_ = on; }
const std::vector<CollisionRecord>& EventEngine::collision_log() const { return impl_->log_; }
double EventEngine::min_gap() const { return impl_->min_gap_impl(false); }
double EventEngine::kinetic_energy() const { return impl_->exact_kinetic_energy(); }
void EventEngine::momentum(double p[3]) const {
  p[0] = p[1] = p[2] = 0.0;
  for (std::int32_t i = 0; i < impl_->N_; ++i) {
    const double m = impl_->mass_[impl_->sp_[i]];
    p[0] += m * impl_->vx_[i];
    p[1] += m * impl_->vy_[i];
    p[2] += m * impl_->vz_[i];
  }
}
std::uint64_t EventEngine::collisions() const { return impl_->ncoll_; }
std::uint64_t EventEngine::events() const { return impl_->events_; }
double EventEngine::time() const { return impl_->now_; }
int EventEngine::cells_per_side() const { return impl_->reference_ ? 0 : impl_->M_; }
std::size_t EventEngine::memory_bytes() const { return impl_->memory_bytes(); }

}  // namespace granmix::engine
