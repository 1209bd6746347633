#pragma once
/// \file event.hpp
/// The event-driven engine: exact dynamics of smooth inelastic hard spheres (s species, per-pair
/// restitution alpha_ij) in a periodic cube.
///
/// Design (see also ARCHITECTURE.md, "The event engine"):
/// - Particles are advanced lazily: each carries the time t_i at which its stored position is valid
///   (its last velocity change). The kinematic state (position, t_i, velocity, species, collision
///   counter, periodic image) is one 64-byte cache line per particle (array of structs: the
///   neighbour loops gather random particles); particles are sorted into cell order at start.
///   Positions are unwrapped (no image copies): a per-particle image count maps them to cells;
///   positions are wrapped whenever all particles are synchronised (rescaling), and a particle
///   that has drifted 100 box lengths is wrapped at that cell crossing (pair separations unchanged).
/// - Cells: one cubic grid of width w, but a per-species-pair search range r_ab = ceil(sigma_ab/w)
///   (so w can be smaller than the largest diameter when that pays off, e.g. at size ratio 3-4 with
///   few large spheres). w is chosen by a small cost model; at most 2-2.5 cells per particle. The
///   neighbour cells of a cell come from per-boundary-case tables of linear offsets and periodic
///   wrap codes (ranges <= 2), so no cell, interior or at a box face, does wrap arithmetic; the
///   pair times of the gathered candidates are computed eight at a time with AVX-512 where the
///   CPU has it, else two at a time with SSE2 (engine.simd; bitwise the same times). The cells'
///   lists are read in three passes of independent loads (first, second, third entries).
/// - Queue: one key per particle (the time of its earliest event: its best predicted collision or
///   its next cell crossing) in a calendar queue (event_queue.hpp: O(1) updates, the smallest key
///   by a scan of the current bucket of ~3 keys; ties by particle index). A predicted collision
///   stores the partner's event counter; it is stale (and the particle is simply re-predicted) when
///   the partner has collided since. Memory: 128-130 bytes per particle; the transient arrays of a
///   resort and of the kinetic sums live in the queue's links (measured peak RSS 147-148 bytes per
///   particle above the process baseline at N = 32 000, most of the rest code pages and the stack).
/// - Collision times are computed from the pair state at t_ref = max(t_i, t_j) only, so the same
///   pair always gets bitwise the same time whoever predicts it and whenever: the fast path and
///   the all-pairs reference mode produce the same collision sequence.
/// - Precision in dilute gases: a collision predicted from more than 32 sigma_ij of relative
///   flight (the quadratic's round-off grows as the square of that distance) is predicted again
///   from about 16 sigma_ij (an event that moves the particle to now); the clock restarts at 0 at
///   every synchronisation and after every 1e5 sigma_min of flight at the lightest species' rms
///   speed (an absolute time t resolves a contact only to ~eps t g). Pairs then meet at contact
///   to ~5e-11 sigma down to phi = 1e-10; a gas needing more than 1e8 events per collision
///   (cell crossings: phi below ~1e-13) is refused at start-up.
/// - Reference mode: every pair, the 27 images around its nearest one at t_ref (and at now), with
///   a horizon: a particle none of whose pairs collides before its relative flight reaches L / 2
///   is predicted afresh then (dilute or tiny boxes, where pairs meet after many box lengths).
/// - Homogeneous cooling with rescaling: when the kinetic energy falls below 1/16 of its target,
///   all particles are synchronised, the peculiar velocities rescaled (about the centre-of-mass
///   velocity) and every particle's collision predicted afresh (N predictions per rescale, so
///   rarer rescales are cheaper: 1/16 costs 0.04 predictions per collision at alpha = 0.9, where
///   1/2 cost 0.16). The unscaled time, ln T_unscaled and tau are accumulated exactly.
/// - TC model (Luding & McNamara 1998): a collision within t_c of either particle's previous
///   collision is elastic; t_c = EngineSettings::tc x the Enskog mean free time at the current
///   temperature (equipartition). Default tc = 1e-5 (scene.hpp): far below any physical
///   inter-collision time (fires essentially only inside collapsing clusters).
/// - Stall guard: if 100 N + 10^6 events pass while the clock advances less than 1e-9 mean free
///   times, the run stops with core::RunError (instead of hanging in inelastic collapse).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "granmix/core/mixture.hpp"
#include "granmix/core/scene.hpp"
#include "granmix/core/snapshot.hpp"
#include "granmix/engine/engine.hpp"

namespace granmix::engine {

/// The pair-time loop the event engine runs for engine.simd = `requested`: "avx512" (eight pairs
/// at a time, where the CPU has AVX-512 F and DQ) or "sse2" (two at a time; the portable scalar
/// loop where SSE2 is absent). "auto" picks the first this CPU runs. Both give bitwise the same
/// times, so the same dynamics. Throws core::InputError for "avx512" on a CPU without it.
std::string resolve_event_simd(const std::string& requested);

/// One executed collision (for tests comparing the fast path with the reference mode).
struct CollisionRecord {
  std::int32_t i = 0, j = 0;  ///< particle ids, i < j
  double time = 0;            ///< engine clock at the collision
};

class EventEngine final : public Engine {
 public:
  /// Build from a scene: random initial state (core::make_initial_state with `seed`), then the
  /// elastic equilibration of scene.run.equilibrate_cpp; cooling (cpp = 0) starts after it.
  EventEngine(const core::Scene& scene, const core::BoxCount& box, std::uint64_t seed);
  /// Build from an explicit state (positions in [0, L) or anywhere; wrapped). Throws
  /// core::InputError on overlap beyond 1e-9 sigma_ij or a box smaller than 2 sigma_max.
  EventEngine(const core::Mixture& mixture, const core::EngineSettings& engine, const core::RunSettings& run,
              const core::Snapshot& initial);
  ~EventEngine() override;
  EventEngine(const EventEngine&) = delete;
  EventEngine& operator=(const EventEngine&) = delete;

  std::string kind() const override { return "event"; }
  void advance_to_cpp(double cpp) override;
  Observables observe() const override;
  core::Snapshot snapshot() const override;
  double cpp() const override;

  /// Execute exactly n more collisions (stale events and cell crossings do not count).
  void advance_collisions(std::uint64_t n);
  /// Record every executed collision from now on (off by default).
  void record_collisions(bool on);
  const std::vector<CollisionRecord>& collision_log() const;
  /// Smallest r_ij - sigma_ij over all pairs now (length; negative = overlap). Uses the cells.
  double min_gap() const;
  /// Smallest (r_ij - sigma_ij) / sigma_ij over all pairs: the overlap in each pair's own diameter.
  double min_gap_over_sigma() const;
  /// Total kinetic energy and momentum now (current, possibly rescaled, clock).
  double kinetic_energy() const;
  void momentum(double p[3]) const;
  /// Collisions since cooling started, and events processed (all kinds).
  std::uint64_t collisions() const;
  std::uint64_t events() const;
  /// Engine clock (rescaled dynamics) now.
  double time() const;
  /// Cells per side (0 in reference mode) and the per-pair search ranges.
  int cells_per_side() const;
  /// List entries per cell that the cell gather reads in passes of independent loads (2 in small
  /// systems with sparse cells, else 3; the rest of a longer list by a walk); 0 in reference mode.
  /// The same candidates in the same order either way: a tuning choice, exposed for tests.
  int gather_entries() const;
  /// Bytes of heap memory held by the particle, cell and queue arrays.
  std::size_t memory_bytes() const;

  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace granmix::engine
