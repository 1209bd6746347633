#pragma once
/// \file engine.hpp
/// The small host-side interface both engines sit behind. An engine is built from a Scene and a
/// resolved BoxCount, advances in collisions per particle (cpp), and reports observables and
/// host Snapshots. Nothing here reaches device code.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "granmix/core/mixture.hpp"
#include "granmix/core/scene.hpp"
#include "granmix/core/snapshot.hpp"

namespace granmix::engine {

/// Instantaneous and cumulative observables. Temperatures are kinetic: T_i = m_i <|v - V|^2>_i / 3,
/// T = sum_i x_i T_i. When velocities are rescaled, `T_unscaled` is the temperature the dynamics
/// would have without rescaling (exact for hard spheres), and `time`/`tau` refer to that dynamics.
struct Observables {
  double time = 0;          ///< unscaled physical time since cooling started
  double cpp = 0;           ///< 2 x collisions / N since cooling started
  double tau = 0;           ///< (1/2) int nu_H dt of the unscaled dynamics
  double T = 0;             ///< current (possibly rescaled) mixture temperature
  double T_unscaled = 0;    ///< mixture temperature without rescaling (ln kept separately below)
  double lnT_unscaled = 0;  ///< ln of T_unscaled (finite where T_unscaled underflows)
  std::vector<double> T_i;  ///< partial temperatures, size s (current clock)
  std::vector<std::uint64_t> collisions;  ///< cumulative collisions per species pair, s*s symmetric (each pair once)
  std::uint64_t events = 0;               ///< events processed (collisions + cell crossings + ...)
  std::uint64_t tc_elastic = 0;           ///< collisions made elastic by the TC model
  double virial = 0;        ///< cumulative sum over collisions of mu_ij sigma_ij |dv_n| (for the collisional pressure)
  double min_gap = 0;       ///< smallest r_ij - sigma_ij over all pairs at this instant (units of length)
};

/// Host-side engine interface.
class Engine {
 public:
  virtual ~Engine() = default;
  virtual std::string kind() const = 0;
  /// Advance the dynamics until cpp (since cooling started) reaches `cpp`.
  virtual void advance_to_cpp(double cpp) = 0;
  virtual Observables observe() const = 0;
  virtual core::Snapshot snapshot() const = 0;
  /// Collisions per particle since cooling started (Observables::cpp), without the rest of observe().
  virtual double cpp() const = 0;
};

}  // namespace granmix::engine
