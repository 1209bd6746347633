// Many-body checks of the event engine: conservation laws, no overlap, fast path against the
// all-pairs reference, initial states, TC model and stall guard, driver and replicates.
#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "granmix/core/error.hpp"
#include "granmix/core/initial_state.hpp"
#include "granmix/core/interrupt.hpp"
#include "granmix/engine/event.hpp"
#include "granmix/engine/run.hpp"
#include "granmix/theory/enskog.hpp"

using granmix::core::BoxCount;
using granmix::core::Mixture;
using granmix::core::Scene;
using granmix::engine::EventEngine;

namespace {
bool full() {
  const char* f = std::getenv("GRANMIX_FULL");
  return f && std::string(f) == "1";
}
#define SKIP_UNLESS_FULL() \
  if (!full()) GTEST_SKIP() << "full-size variant: set GRANMIX_FULL=1"

/// The pair-time loops (engine.simd) this CPU runs: "sse2" always, "avx512" where it has it.
std::vector<std::string> simd_paths() {
  std::vector<std::string> p{"sse2"};
  if (granmix::engine::resolve_event_simd("auto") == "avx512") p.push_back("avx512");
  return p;
}

/// Index of the first collision where the logs differ in the pair or in the time by more than
/// rel_tol x max(1, time) (0: any difference); a.size() when none does (the sizes must match).
std::size_t first_differing_collision(const std::vector<granmix::engine::CollisionRecord>& a,
                                      const std::vector<granmix::engine::CollisionRecord>& b, double rel_tol) {
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k].i != b[k].i || a[k].j != b[k].j || std::abs(a[k].time - b[k].time) > rel_tol * std::max(1.0, b[k].time))
      return k;
  return a.size();
}

/// Runs e for n collisions with its collision log on; returns the log.
const std::vector<granmix::engine::CollisionRecord>& logged_run(EventEngine& e, std::uint64_t n) {
  e.record_collisions(true);
  e.advance_collisions(n);
  return e.collision_log();
}

Scene scene_for(const Mixture& m) {
  Scene s;
  s.mixture = m;
  return s;
}

/// Largest |total momentum| relative to sum_i m_i |v_i|.
double momentum_error(const EventEngine& e) {
  double p[3];
  e.momentum(p);
  const auto sn = e.snapshot();
  double scale = 0.0;
  for (std::size_t i = 0; i < sn.size(); ++i)
    scale += sn.mass[sn.species[i]] * std::sqrt(sn.vx[i] * sn.vx[i] + sn.vy[i] * sn.vy[i] + sn.vz[i] * sn.vz[i]);
  return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / scale;
}

/// Smallest gap in units of the pair's sigma_ij, from the snapshot by brute force (independent of the cells).
double min_gap_over_sigma_brute(const granmix::core::Snapshot& s) {
  double g = 1e300;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      auto mi = [&](double d) { return d - s.L * std::nearbyint(d / s.L); };
      const double dx = mi(s.x[i] - s.x[j]), dy = mi(s.y[i] - s.y[j]), dz = mi(s.z[i] - s.z[j]);
      const double sij = 0.5 * (s.diameter[s.species[i]] + s.diameter[s.species[j]]);
      g = std::min(g, (std::sqrt(dx * dx + dy * dy + dz * dz) - sij) / sij);
    }
  return g;
}

// Every run is checked against overlap at its end: no pair closer than sigma_ij (1 - 1e-9).
// 1e-9 is ~1e7 ulps of O(1) positions: far above round-off, far below any missed collision.
constexpr double kOverlapTol = 1e-9;
}  // namespace

TEST(InitialState, NonOverlappingMaxwellianAtAllDensities) {
  // phi = 0.1 (insertion) and 0.5 (inflation), binary size ratio 3: no overlap at all (gap >= 0
  // exactly up to the brute-force sqrt round-off, 1e-12), zero momentum (1e-12 relative), T_i = 1
  // (exact by construction, 1e-12).
  for (double phi : {0.1, 0.5}) {
    const auto m = Mixture::binary(0.5, 2.0, 3.0, phi, 1, 1, 1);
    const BoxCount box = granmix::core::box_for_count(m, 2000);
    const auto t0 = std::chrono::steady_clock::now();
    const auto s = granmix::core::make_initial_state(m, box, 7);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("initial state phi=%.2f N=%lld: %.3f s\n", phi, static_cast<long long>(box.N), secs);
    EXPECT_GE(min_gap_over_sigma_brute(s), -1e-12);
    double p[3] = {0, 0, 0}, ke[2] = {0, 0}, n[2] = {0, 0}, scale = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double mm = s.mass[s.species[i]];
      p[0] += mm * s.vx[i]; p[1] += mm * s.vy[i]; p[2] += mm * s.vz[i];
      scale += mm * std::abs(s.vx[i]);
      ke[s.species[i]] += mm * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i]);
      n[s.species[i]] += 1;
      EXPECT_TRUE(s.x[i] >= 0 && s.x[i] < s.L);
    }
    for (int d = 0; d < 3; ++d) EXPECT_LT(std::abs(p[d]) / scale, 1e-12) << "momentum component " << d;
    EXPECT_NEAR(ke[0] / (3 * n[0]), 1.0, 1e-12);
    EXPECT_NEAR(ke[1] / (3 * n[1]), 1.0, 1e-12);
  }
}

// A mixture with mostly small spheres (size ratio 3, x1 = 0.1: 10 % large) takes cells a third
// of the large diameter wide (see Grid in initial_state.cpp): each query reads the cells within its
// own reach, (d + dmax) / 2, so a reach cut short would leave overlaps, which this checks by brute
// force (gap >= -1e-12 sigma as above; the overlap test's reach taken as dmax / 2 fails it at ratio
// 3, where the test above, whose mixture takes cells dmax wide, still passes). Also ratio 1/3 (90 %
// large, cells dmax wide) and 2.
TEST(InitialState, NonOverlappingWithCellsSizedForTheSmallSpheres) {
  for (const double ratio : {3.0, 1.0 / 3.0, 2.0}) {
    const auto m = Mixture::binary(0.1, 4.0, ratio, 0.42, 1, 1, 1);
    const BoxCount box = granmix::core::box_for_count(m, 1000);
    const auto s = granmix::core::make_initial_state(m, box, 11);
    EXPECT_GE(min_gap_over_sigma_brute(s), -1e-12) << "size ratio " << ratio;
  }
}

// The generator's sweeps (deterministic for a seed): each sphere's move size adapts to ~17 %
// accepted moves. It adapted to 50 %, which a sphere touching a neighbour cannot reach, so caged
// spheres' moves shrank to nothing and the last few took thousands of sweeps: seed 1, N = 2000,
// phi = 0.5: 5659 inflation sweeps before, 411 now; phi = 0.55: 16256 before, 1533 now (seeds
// 1-3: 392-431 and 1440-1533). Reported with the relaxation sweeps after them (as many again):
// 822 and 3066. Bounds at ~1/4 and ~1/3 of the old counts, 1.6-1.8x the new ones.
TEST(InitialState, InflationSweepsStayFewWhenDense) {
  for (const auto& [phi, most] : {std::pair<double, int>{0.5, 1500}, std::pair<double, int>{0.55, 5000}}) {
    const auto m = Mixture::binary(0.1, 4.0, 1.0, phi, 1, 1, 1);
    const BoxCount box = granmix::core::box_for_count(m, 2000);
    granmix::core::Snapshot s;
    int sweeps = 0;
    granmix::core::random_positions(m, box, 1, s, &sweeps);
    std::printf("phi %.2f: %d sweeps\n", phi, sweeps);
    EXPECT_GT(sweeps, 0) << "phi " << phi;  // the inflation ran
    EXPECT_LT(sweeps, most) << "phi " << phi;
  }
}

// SIGINT / SIGTERM stop the generator between its sweeps (the flag set here as the handler sets
// it): a dense state takes up to a minute (phi = 0.55, N = 32 000), which a Ctrl-C waited out
// before 2026-12-22 (a helper's probe: 42.9 s). The run driver then writes what it has.
TEST(InitialState, InterruptStopsTheDenseGenerator) {
  const auto m = Mixture::binary(0.1, 4.0, 1.0, 0.5, 1, 1, 1);
  const BoxCount box = granmix::core::box_for_count(m, 2000);
  granmix::core::Snapshot s;
  granmix::core::request_interrupt(SIGINT);
  try {
    granmix::core::random_positions(m, box, 1, s);
    ADD_FAILURE() << "the generator ran to the end";
  } catch (const granmix::core::RunError& e) {
    EXPECT_NE(std::string(e.what()).find("interrupted by SIGINT while growing the initial state"), std::string::npos)
        << e.what();
  }
  granmix::core::request_interrupt(0);
  EXPECT_NO_THROW(granmix::core::random_positions(m, box, 1, s));  // and runs when not asked to stop
}

// The spheres of the inflation grow until they nearly touch, which leaves an excess of near
// contacts; the sweeps at full size after it relax that. Monodisperse, phi = 0.5, N = 2000, seed 1:
// pairs with gap below 0.01 sigma per particle against the equilibrium estimate to first order in
// the gap, (1/2) n 4 pi sigma^2 g_CS(sigma) 0.01 sigma (g_CS = 6: 0.364 per particle; g(r) falls
// over the shell, so equilibrium itself reads a few per cent below it). Measured: 0.943 of it with
// the relaxation (679 pairs), 1.169 without (842; seeds 2-3 alike); 3.8 % Poisson error. Bound
// 1.08: 2 errors above the estimate, and the unrelaxed state fails it by 2.4 more.
TEST(InitialState, DenseStateHasNoExcessOfContacts) {
  const double phi = 0.5, eps = 0.01;
  const auto m = Mixture::monodisperse(phi, 1.0);
  const BoxCount box = granmix::core::box_for_count(m, 2000);
  const auto s = granmix::core::make_initial_state(m, box, 1);
  std::size_t near = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      auto mi = [&](double d) { return d - s.L * std::nearbyint(d / s.L); };
      const double dx = mi(s.x[i] - s.x[j]), dy = mi(s.y[i] - s.y[j]), dz = mi(s.z[i] - s.z[j]);
      if (std::sqrt(dx * dx + dy * dy + dz * dz) < 1.0 + eps) ++near;
    }
  const double g = (1 - phi / 2) / std::pow(1 - phi, 3);
  const double expect = 0.5 * (6 * phi / M_PI) * 4 * M_PI * g * eps * static_cast<double>(s.size());
  std::printf("near pairs %zu, first-order equilibrium %.1f, ratio %.3f\n", near, expect, near / expect);
  EXPECT_LT(static_cast<double>(near) / expect, 1.08);
}

// The generator's documented limit, phi = 0.55, is reached: mixture.phi = 0.55 is realised as
// 0.55000000000000027 here (the box side from a cube root), which was refused as "phi = 0.55 is
// outside the allowed range (0, 0.55]"; the check now allows a relative 1e-12 for round-off. A
// phi above the limit is still refused, naming mixture.phi.
TEST(InitialState, ReachesItsLimitPhiOfPoint55) {
  const auto m = Mixture::binary(0.1, 4.0, 1.0, 0.55, 1, 1, 1);
  const BoxCount box = granmix::core::box_for_count(m, 200);
  const auto s = granmix::core::make_initial_state(m, box, 5);
  ASSERT_EQ(s.size(), 200u);
  EXPECT_GE(min_gap_over_sigma_brute(s), -1e-12);  // as above: brute-force sqrt round-off
  const auto over = Mixture::binary(0.1, 4.0, 1.0, 0.56, 1, 1, 1);
  try {
    granmix::core::make_initial_state(over, granmix::core::box_for_count(over, 200), 5);
    ADD_FAILURE() << "phi = 0.56 accepted";
  } catch (const granmix::core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mixture.phi = 0.56"), std::string::npos) << e.what();
  }
}

TEST(InitialState, DiluteBoxDoesNotAskForACellPerSigma) {
  // phi = 1e-9, N = 200: L = 4700 sigma. The insertion grid used to take cells one diameter wide,
  // 1e11 of them (std::bad_alloc, "internal error"); it now has at most ~4 per particle.
  const auto m = Mixture::binary(0.5, 2.0, 1.0, 1e-9, 1, 1, 1);
  const BoxCount box = granmix::core::box_for_count(m, 200);
  EXPECT_GT(box.L, 4000.0);
  const auto s = granmix::core::make_initial_state(m, box, 3);
  ASSERT_EQ(s.size(), 200u);
  EXPECT_GE(min_gap_over_sigma_brute(s), 0.0);  // at this dilution no pair comes near contact
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_TRUE(s.x[i] >= 0 && s.x[i] < s.L);
}

TEST(InitialState, ReplicatesDifferOnlyInSeed) {
  const auto m = Mixture::monodisperse(0.2, 1.0);
  const BoxCount box = granmix::core::box_for_count(m, 100);
  const auto a = granmix::core::make_initial_state(m, box, 3), b = granmix::core::make_initial_state(m, box, 3),
             c = granmix::core::make_initial_state(m, box, 4);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.vx, b.vx);
  EXPECT_NE(a.x, c.x);
}

TEST(EventEngine, MomentumConservedAndNoOverlapBinaryRatio3) {
  // Inelastic (alpha = 0.8), size ratio 3, mass ratio 2, phi = 0.2, with rescaling: 50 cpp.
  // Momentum: each collision adds O(1e-16) relative round-off; 1e-12 relative over ~1.5e4
  // collisions leaves a factor ~10 margin over a random-walk accumulation.
  auto sc = scene_for(Mixture::binary(0.5, 2.0, 3.0, 0.2, 0.8, 0.8, 0.8));
  const BoxCount box = granmix::core::box_for_count(sc.mixture, 600);
  EventEngine e(sc, box, 11);
  EXPECT_GT(e.cells_per_side(), 0);
  e.advance_to_cpp(50);
  EXPECT_LT(momentum_error(e), 1e-12);
  EXPECT_GE(e.min_gap(), -kOverlapTol);
  EXPECT_GE(min_gap_over_sigma_brute(e.snapshot()), -kOverlapTol);
  const auto o = e.observe();
  EXPECT_NEAR(o.cpp, 50.0, 2.0 / 600);
  // rescaled whenever T falls below 1/16 of the initial T (event.hpp), back to it: T stays in [1/16, 1]
  EXPECT_GE(o.T, 1.0 / 16.0 - 1e-9);
  EXPECT_LE(o.T, 1.0 + 1e-9);
  EXPECT_LT(o.lnT_unscaled, -5.0);  // cooled by ~ exp(-50 * 0.12) unscaled
}

// The engine's smallest gap (over the pairs of its cell stencils, each pair once) equals the
// brute-force smallest gap over all pairs of the snapshot, at 40 times of a run: size ratio 3 (two
// cell ranges) and equal sizes, phi = 0.3. Tolerance 1e-12 sigma: the snapshot's positions are
// advanced and wrapped separately (round-off ~1e-15 of L ~ 10 sigma), far below any gap a missed
// pair would leave (the smallest gap at a random time is a pair about to collide, ~1e-3 sigma).
TEST(EventEngine, SmallestGapEqualsBruteForce) {
  for (const double ratio : {3.0, 1.0}) {
    auto sc = scene_for(Mixture::binary(0.5, 2.0, ratio, 0.3, 0.9, 0.9, 0.9));
    const BoxCount box = granmix::core::box_for_count(sc.mixture, 400);
    EventEngine e(sc, box, 4);
    ASSERT_GT(e.cells_per_side(), 0);
    double smallest = 1e300;
    for (int k = 1; k <= 40; ++k) {
      e.advance_to_cpp(0.37 * k);
      const auto s = e.snapshot();
      const double brute = min_gap_over_sigma_brute(s);
      EXPECT_NEAR(e.min_gap_over_sigma(), brute, 1e-12) << "ratio " << ratio << ", record " << k;
      // the absolute gap (what every sample records), brute force over all pairs likewise
      double abs_gap = 1e300;
      for (std::size_t i = 0; i < s.size(); ++i)
        for (std::size_t j = i + 1; j < s.size(); ++j) {
          auto mi = [&](double d) { return d - s.L * std::nearbyint(d / s.L); };
          const double dx = mi(s.x[i] - s.x[j]), dy = mi(s.y[i] - s.y[j]), dz = mi(s.z[i] - s.z[j]);
          abs_gap = std::min(abs_gap, std::sqrt(dx * dx + dy * dy + dz * dz) -
                                          0.5 * (s.diameter[s.species[i]] + s.diameter[s.species[j]]));
        }
      EXPECT_NEAR(e.min_gap(), abs_gap, 1e-12) << "ratio " << ratio << ", record " << k;
      smallest = std::min(smallest, brute);
    }
    EXPECT_GE(smallest, -kOverlapTol);
  }
}

namespace {
void elastic_energy(std::uint64_t collisions) {
  // Elastic binary at phi = 0.2: energy to 1e-10 relative (round-off per collision ~1e-16,
  // random walk over 1e6 collisions ~1e-13; 1e-10 is the bound).
  auto sc = scene_for(Mixture::binary(0.5, 2.0, 3.0, 0.2, 1, 1, 1));
  sc.run.rescale = false;
  const BoxCount box = granmix::core::box_for_count(sc.mixture, 1000);
  EventEngine e(sc, box, 5);
  const double E0 = e.kinetic_energy();
  e.advance_collisions(collisions);
  EXPECT_LT(std::abs(e.kinetic_energy() / E0 - 1.0), 1e-10);
  EXPECT_LT(momentum_error(e), 1e-12);
  EXPECT_GE(e.min_gap(), -kOverlapTol);
}
}  // namespace

TEST(EventEngine, ElasticEnergyConserved) { elastic_energy(200000); }
TEST(EventEngine, ElasticEnergyConserved_Full) {
  SKIP_UNLESS_FULL();
  elastic_energy(1000000);
}

namespace {
void fast_matches_reference(bool rescale, const Mixture& mixture, std::int64_t N, std::uint64_t collisions);
void fast_matches_reference(bool rescale) {
  fast_matches_reference(rescale, Mixture::binary(0.5, 2.0, 3.0, 0.3, 0.9, 0.9, 0.9), 200, 10000);
}
void fast_matches_reference(bool rescale, const Mixture& mixture, std::int64_t N, std::uint64_t collisions) {
  // 200 particles, binary, size ratio 3, phi = 0.3, alpha = 0.9: the first 10^4 collisions (pairs
  // and times) must agree. Collision times are computed from the pair state at max(t_i, t_j)
  // only, so both modes do the same arithmetic and agree bitwise in practice; 1e-9 (relative to
  // the time) is the bound, far above round-off. With rescaling (2 rescales in 100 cpp)
  // the rescaling factor is summed in the caller's id order, so the fast path's periodic re-sort
  // into cell order (every 10 cpp) does not change it either.
  // Every pair-time loop this CPU runs (engine.simd) is checked against the one reference.
  auto sc = scene_for(mixture);
  sc.run.rescale = rescale;
  const BoxCount box = granmix::core::box_for_count(sc.mixture, N);
  const auto init = granmix::core::make_initial_state(sc.mixture, box, 21);
  auto es_ref = sc.engine;
  es_ref.reference = true;
  EventEngine ref(sc.mixture, es_ref, sc.run, init);
  ASSERT_EQ(ref.cells_per_side(), 0);
  const auto& b = logged_run(ref, collisions);
  EXPECT_GE(ref.min_gap(), -kOverlapTol);
  for (const std::string& simd : simd_paths()) {
    SCOPED_TRACE("engine.simd = " + simd);
    auto es = sc.engine;
    es.simd = simd;
    EventEngine fast(sc.mixture, es, sc.run, init);
    ASSERT_GT(fast.cells_per_side(), 0);
    const auto& a = logged_run(fast, collisions);
    ASSERT_EQ(a.size(), b.size());
    const std::size_t first_diff = first_differing_collision(a, b, 1e-9);
    EXPECT_EQ(first_diff, a.size()) << "first differing collision " << first_diff;
    EXPECT_GT(fast.events(), fast.collisions());  // the fast path also processed cell crossings
    EXPECT_GE(fast.min_gap(), -kOverlapTol);
  }
}
}  // namespace

TEST(EventEngine, FastPathMatchesReference) { fast_matches_reference(false); }
TEST(EventEngine, FastPathMatchesReferenceWithRescaling) { fast_matches_reference(true); }
TEST(EventEngine, FastPathMatchesReferenceWithFineCells) {
  // A few large spheres among many small ones (1 % of size ratio 4): the cost model takes cells narrower
  // than sigma_max / 2, so the large-large pairs search a range of 3 or more cells, the path without
  // neighbour-cell tables (ranges <= 2 have them); the large spheres use it in every prediction. Same bitwise
  // agreement as above over the first 5000 collisions.
  const Mixture m = Mixture::binary(0.01, 8.0, 4.0, 0.2, 0.9, 0.9, 0.9);
  const BoxCount box = granmix::core::box_for_count(m, 2000);
  EventEngine probe(scene_for(m), box, 1);
  ASSERT_GT(probe.cells_per_side(), 0);
  const double w = box.L / probe.cells_per_side();
  std::printf("fine cells: N = %lld, L = %.3f, %d cells per side, w = %.3f, large-large range %d\n",
              static_cast<long long>(box.N), box.L, probe.cells_per_side(), w,
              static_cast<int>(std::ceil(m.sigma_ij(0, 0) / w - 1e-9)));
  ASSERT_GT(m.sigma_ij(0, 0) / w, 2.0) << "the cost model no longer picks fine cells here: choose another mixture";
  fast_matches_reference(true, m, 2000, 5000);  // 5000: the all-pairs reference is O(N) per prediction
}

TEST(EventEngine, FastPathMatchesReferenceWithTwoEntryGather) {
  // Equal sizes, N = 500, phi = 0.2: about 0.4 particles per cell, where the cell gather reads
  // two list entries per cell in its passes instead of three (EventEngine::gather_entries; the
  // tests above run the three-entry form). Same bitwise agreement over the first 10^4 collisions.
  const Mixture m = Mixture::binary(0.5, 2.0, 1.0, 0.2, 0.9, 0.9, 0.9);
  const BoxCount box = granmix::core::box_for_count(m, 500);
  EventEngine probe(scene_for(m), box, 1);
  ASSERT_EQ(probe.gather_entries(), 2) << "this system no longer takes the two-entry gather: choose another";
  fast_matches_reference(true, m, 500, 10000);
}

TEST(EventEngine, GatherEntriesFollowSizeAndFill) {
  // The three-entry gather where a cell often holds more (size ratio 3) or the arrays leave the
  // cache (N above 8192); the reference mode gathers nothing.
  const Mixture r3 = Mixture::binary(0.5, 2.0, 3.0, 0.2, 0.9, 0.9, 0.9);
  EXPECT_EQ(EventEngine(scene_for(r3), granmix::core::box_for_count(r3, 2000), 1).gather_entries(), 3);
  const Mixture eq = Mixture::binary(0.5, 2.0, 1.0, 0.2, 0.9, 0.9, 0.9);
  EXPECT_EQ(EventEngine(scene_for(eq), granmix::core::box_for_count(eq, 2000), 1).gather_entries(), 2);
  EXPECT_EQ(EventEngine(scene_for(eq), granmix::core::box_for_count(eq, 16000), 1).gather_entries(), 3);
  auto sc = scene_for(eq);
  sc.engine.reference = true;
  EXPECT_EQ(EventEngine(sc, granmix::core::box_for_count(eq, 200), 1).gather_entries(), 0);
}

TEST(EventEngine, SimdPathsGiveBitwiseTheSameRun) {
  // engine.simd only changes how many pair times are computed at once: each lane does the IEEE
  // operations of the scalar pair time in its order (no FMA contraction: -ffp-contract=off on the
  // engine's source), so 2 x 10^5 collisions of 6000 particles (binary, size ratio 3, phi = 0.2,
  // with rescaling and the re-sorts into cell order) must give the same log to the last bit.
  // Where the CPU has only SSE2 there is one path and nothing to compare. (6000: above the size
  // up to which step() leaves out its look-ahead prefetches, so a test runs them too.)
  const auto paths = simd_paths();
  if (paths.size() < 2) GTEST_SKIP() << "this CPU runs only the SSE2 loop";
  const Mixture m = Mixture::binary(0.5, 2.0, 3.0, 0.2, 0.9, 0.9, 0.9);
  const BoxCount box = granmix::core::box_for_count(m, 6000);
  const auto init = granmix::core::make_initial_state(m, box, 5);
  Scene sc = scene_for(m);
  std::vector<std::vector<granmix::engine::CollisionRecord>> logs;
  for (const std::string& simd : paths) {
    auto es = sc.engine;
    es.simd = simd;
    EventEngine e(m, es, sc.run, init);
    logs.push_back(logged_run(e, 200000));
  }
  ASSERT_EQ(logs[0].size(), logs[1].size());
  const std::size_t first_diff = first_differing_collision(logs[0], logs[1], 0.0);  // to the last bit
  EXPECT_EQ(first_diff, logs[0].size()) << "first differing collision " << first_diff;
}

TEST(EventEngine, SimdSettingIsChecked) {
  EXPECT_NO_THROW(granmix::engine::resolve_event_simd("sse2"));
  EXPECT_THROW(granmix::engine::resolve_event_simd("avx2"), granmix::core::InputError);
  if (granmix::engine::resolve_event_simd("auto") != "avx512") {
    try {
      granmix::engine::resolve_event_simd("avx512");
      ADD_FAILURE() << "avx512 accepted on a CPU without it";
    } catch (const granmix::core::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("allowed here"), std::string::npos) << e.what();
    }
  }
}

TEST(EventEngine, RefusesAGasTooDiluteToRun) {
  // phi = 1e-30, N = 20: a particle would cross ~1e19 cells per collision. Refused at start-up
  // (InputError naming mixture.phi) instead of stalling after 10^6 crossings (a minute, and the
  // message said "inelastic collapse?"). phi = 1e-10 (~1e6 events per collision) still runs.
  const auto m = Mixture::binary(0.1, 4.0, 1.0, 1e-30, 1, 1, 1);
  try {
    EventEngine e(scene_for(m), granmix::core::box_for_count(m, 20), 1);
    ADD_FAILURE() << "a gas at phi = 1e-30 was accepted";
  } catch (const granmix::core::InputError& err) {
    const std::string msg = err.what();
    EXPECT_NE(msg.find("mixture.phi = 1e-30 is too dilute"), std::string::npos) << msg;
    EXPECT_NE(msg.find("raise mixture.phi"), std::string::npos) << msg;
  }
  const auto ok = Mixture::binary(0.1, 4.0, 1.0, 1e-10, 1, 1, 1);
  EXPECT_NO_THROW(EventEngine(scene_for(ok), granmix::core::box_for_count(ok, 20), 1));
}

TEST(EventEngine, StallStopsWithRunError) {
  // Three spheres on a line with alpha = 0.05 < 7 - 4 sqrt(3): 1D inelastic collapse, infinitely
  // many collisions in finite time. With the TC model off the run must stop with RunError.
  const auto m = Mixture::monodisperse(0.1, 0.05);
  granmix::core::Snapshot s;
  s.L = 20;
  s.x = {5.0, 6.5, 8.0};
  s.y = {5, 5, 5};
  s.z = {5, 5, 5};
  s.vx = {1, 0, -1};
  s.vy = {0, 0, 0};
  s.vz = {0, 0, 0};
  s.species = {0, 0, 0};
  granmix::core::EngineSettings es;
  es.tc = 0;
  granmix::core::RunSettings rs;
  rs.rescale = false;
  EventEngine e(m, es, rs, s);
  EXPECT_THROW(e.advance_collisions(5000000), granmix::core::RunError);
  // with the TC model on, the same set-up goes on: the collapse is broken by elastic collisions
  // (the three spheres then cool towards rest, so only a few dozen collisions are meaningful)
  es.tc = 1e-5;
  EventEngine f(m, es, rs, s);
  f.advance_collisions(30);
  EXPECT_GT(f.observe().tc_elastic, 0u);
  EXPECT_GE(f.min_gap(), -kOverlapTol);
}

// Without rescaling the temperature falls by orders of magnitude (alpha = 0.5: e^-0.21 per cpp),
// and nothing of hard-sphere dynamics depends on its scale. Before 2026-12-22 the kinetic energy
// was kept only by subtracting each collision's dissipation, whose round-off is relative to the
// starting energy: after ~16 decades T was floored at ~1e-16, and with it tau (1.2e6 instead of
// ~88 at 300 cpp), the Enskog rate (collision_rate_over_enskog 7e-5), the stall guard (a false
// "inelastic collapse" at 317 cpp of alpha = 0.8) and the far range; and once the peculiar speeds
// fell below the round-off centre-of-mass drift (T ~ 1e-35) the cell crossings per collision grew
// as 1/sqrt(T). Now the energy is summed afresh, and the drift removed, at every 16-fold cooling.
// Checks at 300 cpp (T ~ 1e-28 of the start): tau per cpp over 100-300 equals that over 0-100
// within 5 % (in the HCS d tau / dC is constant, tau's clock being the Enskog rate at the current
// temperature; measured 0.2866 and 0.2919, the first with the 20-cpp transient), fewer than 5
// events per collision (measured 3.34) and the momentum conserved.
namespace {
/// The unscaled runs below: binary x1 = 0.5, m1/m2 = 4, phi = 0.1, alpha = 0.5, N = 100, seed 1.
Scene unscaled_scene() {
  Scene sc;
  sc.mixture = Mixture::binary(0.5, 4.0, 1.0, 0.1, 0.5, 0.5, 0.5);
  sc.run.rescale = false;
  return sc;
}
}  // namespace

TEST(EventEngine, UnscaledRunKeepsItsClocksWhileTheTemperatureFalls) {
  const Scene sc = unscaled_scene();
  const BoxCount box = granmix::core::box_for_count(sc.mixture, 100);
  EventEngine e(sc, box, 1);
  e.advance_to_cpp(100);
  const auto a = e.observe();
  e.advance_to_cpp(300);
  const auto b = e.observe();
  std::printf("unscaled alpha = 0.5: ln T %.1f, tau per cpp %.4f (0-100) and %.4f (100-300), events/collision %.2f\n",
              b.lnT_unscaled, a.tau / a.cpp, (b.tau - a.tau) / (b.cpp - a.cpp),
              static_cast<double>(b.events - a.events) / (0.5 * (b.cpp - a.cpp) * box.N));
  EXPECT_LT(b.lnT_unscaled, -50.0);  // the regime the test is about
  EXPECT_NEAR((b.tau - a.tau) / (b.cpp - a.cpp), a.tau / a.cpp, 0.05 * a.tau / a.cpp);
  EXPECT_LT(static_cast<double>(b.events - a.events) / (0.5 * (b.cpp - a.cpp) * box.N), 5.0);
  EXPECT_LT(momentum_error(e), 1e-12);
}

// The temperature of an unscaled run can fall out of double precision's range: the run stops
// with the reason at 1e-250 of its start (alpha = 0.5 reached ~1e-300 at ~3300 cpp and ended in
// "internal error: enskog: T_i[0] = inf", status 1).
TEST(EventEngine, UnscaledRunStopsBeforeTheTemperatureUnderflows) {
  const Scene sc = unscaled_scene();
  EventEngine e(sc, granmix::core::box_for_count(sc.mixture, 100), 1);
  std::string msg;
  try {
    e.advance_to_cpp(5000);
  } catch (const granmix::core::RunError& err) {
    msg = err.what();
  }
  EXPECT_NE(msg.find("without rescaling the temperature fell below 1e-250 of its start"), std::string::npos) << msg;
  EXPECT_LT(e.observe().lnT_unscaled, std::log(1e-250));
  EXPECT_GT(e.observe().lnT_unscaled, std::log(1e-300));
}

// A restitution so small (alpha12 = 1e-300) that a 1-2 collision leaves its pair no relative
// speed: the pairs stick, the TC model makes every later collision elastic, and the clock stands
// still. The stall guard's window (2 N + 64 events, ~2 cpp here) is far shorter than a small
// box's run: with 100 N + 10^6 events the CLI's default scene with this alpha12 (N = 164) ran its
// last 195 of 200 cpp at one instant and reported a cooling rate of 2.6e-17 per cpp, and with
// 4 N + 1000 (~10 cpp) a run of 20 cpp still ended with status 0 (its last 15 cpp at one
// instant). Now the run stops within two windows of the clock stopping, and the message says why.
TEST(EventEngine, StickingPairsStopTheRunNamingTheRestitution) {
  auto sc = scene_for(Mixture::binary(0.1, 4.0, 1.0, 0.2, 0.8, 0.8, 1e-300));
  EventEngine e(sc, granmix::core::box_for_count(sc.mixture, 164), 1);
  try {
    e.advance_to_cpp(20);
    ADD_FAILURE() << "ran to 20 cpp";
  } catch (const granmix::core::RunError& err) {
    const std::string msg = err.what();
    EXPECT_NE(msg.find("the run stalls"), std::string::npos) << msg;
    EXPECT_NE(msg.find("pairs are sticking: the smallest restitution, 1e-300"), std::string::npos) << msg;
  }
  const auto o = e.observe();
  std::printf("stopped at %.1f cpp, time %.6g\n", o.cpp, o.time);
  EXPECT_LT(o.cpp, 20.0);
}

// A small box collapsing with the TC model off: binary x1 = 0.5, m1/m2 = 4, phi = 0.1, alpha =
// 0.1, N = 23 (0.3 L_vortex), seeds 1 and 2. Its clock stood still from ~9 cpp on (a helper's probe:
// ~1050 collisions at one instant, a cooling rate of -6.5e-17 per cpp, status 0) while the stall
// window, 4 N + 1000 = 1092 events, never filled. It must stop with the collapse named.
TEST(EventEngine, SmallBoxCollapseStopsTheRun) {
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    auto sc = scene_for(Mixture::binary(0.5, 4.0, 1.0, 0.1, 0.1, 0.1, 0.1));
    sc.engine.tc = 0;
    EventEngine e(sc, granmix::core::box_for_count(sc.mixture, 23), seed);
    try {
      e.advance_to_cpp(100);
      ADD_FAILURE() << "seed " << seed << " ran to 100 cpp";
    } catch (const granmix::core::RunError& err) {
      EXPECT_NE(std::string(err.what()).find("inelastic collapse? Enable or raise engine.tc"), std::string::npos)
          << err.what();
    }
  }
}

namespace {
void tc_prevents_collapse(double cpp) {
  // alpha = 0.5, phi = 0.3, L = 3 L_vortex: clusters form fast; without a cure inelastic collapse
  // stalls the run. With the default TC model the run reaches `cpp` with no overlap.
  auto sc = scene_for(Mixture::monodisperse(0.3, 0.5));
  const auto pred = granmix::theory::predict(granmix::theory::MixtureParams::monodisperse(0.3, 0.5));
  const BoxCount box = granmix::core::box_for_side(sc.mixture, 3.0 * pred.L_vortex_over_sigma12);
  std::printf("TC test: L_vortex = %.3f, N = %lld\n", pred.L_vortex_over_sigma12, static_cast<long long>(box.N));
  EventEngine e(sc, box, 3);
  const auto t0 = std::chrono::steady_clock::now();
  e.advance_to_cpp(cpp);
  const auto o = e.observe();
  std::printf("TC test: %.0f cpp in %.2f s, tc_elastic = %llu of %llu collisions\n", cpp,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
              static_cast<unsigned long long>(o.tc_elastic), static_cast<unsigned long long>(e.collisions()));
  std::printf("TC test: momentum error %.3g (relative), min gap %.3g\n", momentum_error(e), o.min_gap);
  EXPECT_NEAR(o.cpp, cpp, 0.01);
  EXPECT_GE(o.min_gap, -kOverlapTol);
  EXPECT_LT(momentum_error(e), 1e-12);
}
}  // namespace

TEST(EventEngine, TcModelPreventsCollapse) { tc_prevents_collapse(300); }
TEST(EventEngine, TcModelPreventsCollapse_Full) {
  SKIP_UNLESS_FULL();
  tc_prevents_collapse(2000);
}

TEST(EventEngine, LongRescaledRunKeepsMomentumAndDoesNotStall) {
  // Regression: 258 spheres, phi = 0.2, alpha = 0.8, L = 0.8 L_vortex (stable), rescaling on,
  // 1500 cpp (ln T_unscaled ~ -170). Rescaling v -> f v used to multiply the total momentum by
  // the cumulative factor sqrt(T0 / T_unscaled) ~ e^85: by ~650 cpp the centre-of-mass motion held
  // all the kinetic energy, rescaling stopped, and the run stalled at ~840 cpp. Rescaling about
  // the centre-of-mass velocity conserves momentum. Bounds: momentum 1e-12 relative (round-off,
  // as in the other tests); T within the rescaling band [1/16, 1] of the initial T (event.hpp;
  // 1e-9 slack);
  // the measured cooling per cpp within 10 % of Haff theory (a loose sanity bound: this tiny
  // system has finite-size corrections of a few %).
  auto sc = scene_for(Mixture::monodisperse(0.2, 0.8));
  const auto pred = granmix::theory::predict(granmix::theory::MixtureParams::monodisperse(0.2, 0.8));
  const BoxCount box = granmix::core::box_for_side(sc.mixture, 0.8 * pred.L_vortex_over_sigma12);
  EventEngine e(sc, box, 1);
  e.advance_to_cpp(1500);
  const auto o = e.observe();
  EXPECT_NEAR(o.cpp, 1500.0, 2.0 / static_cast<double>(box.N));
  EXPECT_LT(momentum_error(e), 1e-12);
  EXPECT_GE(o.T, 1.0 / 16.0 - 1e-9);
  EXPECT_LE(o.T, 1.0 + 1e-9);
  EXPECT_NEAR(-o.lnT_unscaled / 1500.0 / pred.cooling_rate_per_cpp, 1.0, 0.10);
  EXPECT_GE(e.min_gap(), -kOverlapTol);
}

TEST(Driver, FactoryAndReplicates) {
  auto sc = scene_for(Mixture::monodisperse(0.1, 0.9));
  sc.run.cpp = 10;
  sc.run.skip_cpp = 2;
  sc.run.sample_every_cpp = 1;
  sc.run.seed = 100;
  const BoxCount box = granmix::core::box_for_count(sc.mixture, 300);
  EXPECT_EQ(granmix::engine::make_engine(sc, box, 1)->kind(), "event");
  auto bad = sc;  // (the factory now also builds the soft engine: an unknown kind is the error case)
  bad.engine.kind = "no-such-engine";
  EXPECT_THROW(granmix::engine::make_engine(bad, box, 1), granmix::core::InputError);
  const auto r = granmix::engine::run_replicates(sc, box, 3, 2);
  ASSERT_EQ(r.runs.size(), 3u);
  EXPECT_EQ(r.runs[2].seed, 102u);
  EXPECT_EQ(r.runs[0].series.size(), 11u);
  EXPECT_NEAR(r.runs[0].series.back().cpp, 10.0, 2.0 / 300);
  // the same seed alone reproduces replicate 1 exactly (replicates differ only in seed)
  const auto one = granmix::engine::run_one(sc, box, 101);
  EXPECT_EQ(one.series.back().lnT_unscaled, r.runs[1].series.back().lnT_unscaled);
  EXPECT_GT(r.summary.cooling_rate_per_cpp.mean, 0.0);
  EXPECT_TRUE(std::isfinite(r.summary.cooling_rate_per_cpp.stderr_));
}

/// The run driver's memory check: the estimate is the measured peak bytes per particle times the
/// engines at once, plus kept snapshots; each refusal names the key to change. The available
/// memory is given, so the cases do not depend on the machine (no engine is made).
TEST(Driver, MemoryCheckRefusesWhatDoesNotFit) {
  auto sc = scene_for(Mixture::monodisperse(0.1, 0.9));
  sc.run.cpp = 1000;
  const BoxCount box = granmix::core::box_for_count(sc.mixture, 1000000);  // 1.6e8 bytes per event engine
  auto message = [&](int parallel, bool snaps, double available) -> std::string {
    try {
      granmix::engine::check_memory(sc, box, parallel, parallel, snaps, available);
    } catch (const granmix::core::InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(1, false, 1.7e8), "");  // 1.6e8 fits
  EXPECT_EQ(message(1, false, 0.0), "");    // unknown: no check
  const std::string one = message(1, false, 1.5e8);
  EXPECT_NE(one.find("box.N = 1000000"), std::string::npos) << one;
  EXPECT_NE(one.find("lower box.N"), std::string::npos) << one;
  const std::string four = message(4, false, 5e8);  // 6.4e8 for four, 1.6e8 for one
  EXPECT_NE(four.find("4 replicate(s) at once"), std::string::npos) << four;
  EXPECT_NE(four.find("lower run.threads"), std::string::npos) << four;
  sc.output.snapshots_every_cpp = 1.0;  // 1001 snapshots of 5.2e7 bytes
  const std::string snaps = message(1, true, 1e9);
  EXPECT_NE(snaps.find("1001 snapshot(s)"), std::string::npos) << snaps;
  EXPECT_NE(snaps.find("output.snapshots_every_cpp"), std::string::npos) << snaps;
  EXPECT_EQ(message(1, false, 1e9), "");  // without an output file no snapshot is kept
  // The time series of all replicates count too: 5e5 samples (every 0.02 cpp over 1e4 cpp) of
  // ~2.1e2 bytes and as many mode records of ~8.7e2 (box of 300: 4 shells, 16 wave vectors) are
  // ~5.4e8 bytes per replicate, 5.4e10 for 100, against an engine of 4.8e4 bytes.
  const BoxCount small = granmix::core::box_for_count(sc.mixture, 300);
  sc.output.snapshots_every_cpp = 0.0;
  sc.run.cpp = 1e4;
  sc.run.sample_every_cpp = 0.02;
  sc.analysis.modes_every_cpp = 0.02;
  auto series_message = [&](int replicates, double available) -> std::string {
    try {
      granmix::engine::check_memory(sc, small, 1, replicates, false, available);
    } catch (const granmix::core::InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(series_message(1, 1e9), "");
  const std::string series = series_message(100, 1e9);
  EXPECT_NE(series.find("the time series of 100 replicate(s)"), std::string::npos) << series;
  EXPECT_NE(series.find("raise run.sample_every_cpp or analysis.modes_every_cpp"), std::string::npos) << series;
  sc.run.sample_every_cpp = sc.analysis.modes_every_cpp = 1.0;
  // run_replicates checks before it makes an engine (a small box, so that a run without the
  // check would only take a moment: 300 particles, 4.8e4 bytes, and ~4.3e3 for the 4 samples and
  // 4 mode records of 2 cpp)
  sc.run.cpp = 2;
  granmix::engine::RunOptions opt;
  opt.available_memory = 4e4;
  EXPECT_THROW(granmix::engine::run_replicates(sc, small, 1, 1, opt), granmix::core::InputError);
  opt.available_memory = 6e4;
  EXPECT_EQ(granmix::engine::run_replicates(sc, small, 1, 1, opt).runs.size(), 1u);
}

/// Each schedule makes at most kMaxRecordsPerRun records per run (each one is an engine call and
/// a stored record): run.sample_every_cpp = 1e-9 over 1 cpp (1e9 samples) showed 0 cpp done and
/// an ETA of 7 hours after a minute before this check. The refusal names the key and the
/// smallest interval allowed.
TEST(Driver, RecordCountIsLimited) {
  auto sc = scene_for(Mixture::monodisperse(0.1, 0.9));
  sc.run.cpp = 1.0;
  auto message = [&](bool snaps) -> std::string {
    try {
      granmix::engine::check_records(sc, snaps);
    } catch (const granmix::core::InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(true), "");
  sc.run.sample_every_cpp = 1e-9;
  const std::string s = message(false);
  EXPECT_NE(s.find("run.sample_every_cpp = 1e-09"), std::string::npos) << s;
  EXPECT_NE(s.find("raise run.sample_every_cpp to at least 1.000002e-06"), std::string::npos) << s;
  // the interval it names passes, with the digits that takes (at six digits, run.cpp = 1e6 read
  // "run.sample_every_cpp = 1 ... raise run.sample_every_cpp to at least 1"; a note of 2026-12-22)
  const bool vortex = sc.analysis.vortex;
  sc.analysis.vortex = false;  // (its mode records' interval, 1, would be refused at these lengths too)
  for (double cpp : {1.0, 1e6, 5e8, 3.3e3}) {
    sc.run.cpp = cpp;
    sc.run.sample_every_cpp = cpp / 5e6;
    const std::string m = message(false);
    const auto at = m.find("to at least ");
    ASSERT_NE(at, std::string::npos) << m;
    const double least = std::stod(m.substr(at + 12));
    sc.run.sample_every_cpp = least;
    EXPECT_EQ(message(false), "") << cpp << ": " << m;
    EXPECT_LT(least, 1.001 * cpp / (granmix::engine::kMaxRecordsPerRun - 2.0)) << m;  // and is near the least
  }
  sc.run.cpp = 1.0;
  sc.analysis.vortex = vortex;
  sc.run.sample_every_cpp = 1.0 / (granmix::engine::kMaxRecordsPerRun - 2.0);  // exactly the limit
  EXPECT_EQ(message(false), "");
  sc.analysis.vortex = true;
  sc.analysis.modes_every_cpp = 1e-7;
  EXPECT_NE(message(false).find("analysis.modes_every_cpp"), std::string::npos);
  sc.analysis.vortex = false;  // no mode records
  EXPECT_EQ(message(false), "");
  sc.output.snapshots_every_cpp = 1e-7;
  EXPECT_EQ(message(false), "");  // no output file: no snapshot kept
  EXPECT_NE(message(true).find("output.snapshots_every_cpp"), std::string::npos);
  // run_replicates refuses before any engine is made
  sc.run.sample_every_cpp = 1e-9;
  EXPECT_THROW(granmix::engine::run_replicates(sc, granmix::core::box_for_count(sc.mixture, 300), 1, 1,
                                               granmix::engine::RunOptions{}),
               granmix::core::InputError);
}

/// SIGINT/SIGTERM (core/interrupt.hpp; the flag set here as the handler sets it): the run stops
/// at its next record and keeps what it has, replicates not yet started do not start, and the
/// summary is made from the records kept.
TEST(Driver, InterruptKeepsWhatWasSimulated) {
  auto sc = scene_for(Mixture::monodisperse(0.1, 0.9));
  sc.run.cpp = 50;
  sc.run.skip_cpp = 0;
  const BoxCount box = granmix::core::box_for_count(sc.mixture, 300);
  granmix::engine::RunOptions opt;
  opt.rethrow = false;  // as the CLI runs: keep the series, report the stop
  opt.progress = [](int, double cpp, double) {
    if (cpp >= 3.0) granmix::core::request_interrupt(SIGINT);
  };
  const auto r = granmix::engine::run_replicates(sc, box, 3, 1, opt);
  granmix::core::request_interrupt(0);
  ASSERT_EQ(r.runs.size(), 1u);  // one thread: replicates 1 and 2 had not started
  const auto& run = r.runs.front();
  EXPECT_EQ(run.error, "interrupted by SIGINT at 3 cpp");
  ASSERT_EQ(run.series.size(), 4u);  // samples at 0, 1, 2, 3 cpp
  EXPECT_NEAR(run.series.back().cpp, 3.0, 2.0 / 300);
  EXPECT_GT(r.summary.cooling_rate_per_cpp.mean, 0.0);
  // before any replicate has started there is nothing to keep: the run stops with the message
  granmix::core::request_interrupt(SIGTERM);
  try {
    granmix::engine::run_replicates(sc, box, 2, 1, opt);
    ADD_FAILURE() << "no stop";
  } catch (const granmix::core::RunError& e) {
    EXPECT_EQ(std::string(e.what()), "interrupted by SIGTERM at 0 cpp");
  }
  granmix::core::request_interrupt(0);
}

/// The event engine itself checks every 2^21 events (a record interval of a large box can
/// hold many more), so an interrupt during one long advance stops it at the next check; the
/// events are the same as in one call (the chunks only split the loop).
TEST(Driver, EventEngineChecksForInterruptsWhileItAdvances) {
  auto sc = scene_for(Mixture::monodisperse(0.1, 0.9));
  const BoxCount box = granmix::core::box_for_count(sc.mixture, 2000);
  EventEngine e(sc, box, 5);
  granmix::core::request_interrupt(SIGINT);
  try {
    e.advance_to_cpp(1100.0);  // 1.1e6 collisions, ~2.5e6 events: one check on the way, at 2^21 events
    ADD_FAILURE() << "no stop";
  } catch (const granmix::core::RunError& err) {
    const std::string at = "interrupted by SIGINT at " + std::to_string(2.0 * static_cast<double>(e.collisions()) / 2000).substr(0, 4);
    EXPECT_NE(std::string(err.what()).find(at), std::string::npos) << err.what() << " (expected " << at << ")";
  }
  granmix::core::request_interrupt(0);
  EXPECT_EQ(e.events(), std::uint64_t{1} << 21);
  EXPECT_LT(e.collisions(), std::uint64_t{1100} * 1000);
  // going on from there gives the same state as one uninterrupted advance
  e.advance_to_cpp(1100.0);
  EventEngine f(sc, box, 5);
  f.advance_to_cpp(1100.0);
  EXPECT_EQ(e.collisions(), f.collisions());
  EXPECT_EQ(e.time(), f.time());
  EXPECT_EQ(e.kinetic_energy(), f.kinetic_energy());
}

// The check counts events, not collisions: a dilute gas (phi = 1e-7, N = 20: ~1e4 crossings per
// collision) and the reference mode (N = 2000: each event predicts against all 2000, so it checks
// every 2^22 / 2000 = 2097 events) stop within one check's worth of work. With a check every
// 2^20 collisions, a reference run at N = 1e5 ignored SIGTERM for 10 minutes, and a dilute gas at
// phi = 1e-10 for its whole run (2.2e6 events per collision).
TEST(Driver, EventEngineChecksForInterruptsByWorkNotCollisions) {
  struct Case {
    double phi;
    std::int64_t N;
    bool reference;
    std::uint64_t events;
  } cases[] = {{1e-7, 20, false, std::uint64_t{1} << 21}, {0.2, 2000, true, 4194304 / 2000}};
  for (const auto& c : cases) {
    auto sc = scene_for(Mixture::binary(0.5, 2.0, 1.0, c.phi, 1, 1, 1));
    sc.engine.reference = c.reference;
    const BoxCount box = granmix::core::box_for_count(sc.mixture, c.N);
    EventEngine e(sc, box, 5);
    granmix::core::request_interrupt(SIGINT);
    EXPECT_THROW(e.advance_to_cpp(1e6), granmix::core::RunError);
    granmix::core::request_interrupt(0);
    EXPECT_EQ(e.events(), c.events) << "phi " << c.phi << (c.reference ? " reference" : "");
    EXPECT_LT(e.collisions(), std::uint64_t{500} * static_cast<std::uint64_t>(c.N)) << "phi " << c.phi;
  }
}

/// An interrupt inside an advance (here one sample interval of 5e6 collisions; the engine checks
/// every 2^21 events) ends the run where the engine stopped, and that state is recorded: the series ends
/// at the stop, past the last scheduled sample. (Another thread sets the flag, as the handler
/// would, 0.3 s into the run: the replicate has started, and 2^21 events take longer.)
TEST(Driver, InterruptInsideAnAdvanceRecordsTheStateThere) {
  auto sc = scene_for(Mixture::monodisperse(0.1, 0.9));
  sc.run.cpp = 20000;
  sc.run.sample_every_cpp = 5000;
  sc.analysis.vortex = false;
  const BoxCount box = granmix::core::box_for_count(sc.mixture, 2000);
  granmix::engine::RunOptions opt;
  opt.rethrow = false;
  std::thread signal([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    granmix::core::request_interrupt(SIGINT);
  });
  const auto r = granmix::engine::run_replicates(sc, box, 1, 1, opt);
  signal.join();
  granmix::core::request_interrupt(0);
  ASSERT_EQ(r.runs.size(), 1u);
  const auto& run = r.runs.front();
  EXPECT_EQ(run.error.rfind("interrupted by SIGINT at ", 0), 0u) << run.error;
  ASSERT_EQ(run.series.size(), 2u);  // the start, and the state where the engine stopped
  const double stop = run.series.back().cpp;
  EXPECT_GT(stop, 0.0);
  EXPECT_LT(stop, 5000.0);  // before the first scheduled sample
  // at a multiple of 2^21 events (the engine's checks)
  EXPECT_EQ(run.series.back().events % (std::uint64_t{1} << 21), 0u) << run.series.back().events;
}

/// An interrupt during the event engine's elastic equilibration (in its constructor; checked every
/// 2^21 events) ends the run with its message and no record, like a stop in the sampling loop.
TEST(Driver, InterruptDuringTheEquilibrationEndsTheRun) {
  auto sc = scene_for(Mixture::monodisperse(0.1, 0.9));
  sc.run.cpp = 10;
  sc.run.equilibrate_cpp = 1100;  // 1.1e6 collisions of 2000 particles: one check on the way
  const BoxCount box = granmix::core::box_for_count(sc.mixture, 2000);
  granmix::engine::RunOptions opt;
  opt.rethrow = false;
  granmix::core::request_interrupt(SIGTERM);
  const auto r = granmix::engine::run_one(sc, box, 1, 0, opt);
  granmix::core::request_interrupt(0);
  // stopped at the first check, 2^21 events (~9e5 collisions) into the 1.1e6 collisions
  EXPECT_EQ(r.error.rfind("interrupted by SIGTERM at ", 0), 0u) << r.error;
  EXPECT_NE(r.error.find(" cpp of the elastic equilibration"), std::string::npos) << r.error;
  EXPECT_LT(std::atof(r.error.c_str() + std::string("interrupted by SIGTERM at ").size()), 1100.0) << r.error;
  EXPECT_TRUE(r.series.empty());
  EXPECT_FALSE(std::isfinite(r.summary.cooling_rate_per_cpp));
}
