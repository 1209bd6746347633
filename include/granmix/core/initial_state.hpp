#pragma once
/// \file initial_state.hpp
/// Initial states shared by both engines: random non-overlapping positions and Maxwellian
/// velocities, every seed explicit. Replicates differ only in the seed (seed + r).
///
/// Positions (random_positions):
/// - phi <= 0.30: random sequential insertion (RSI) with a cell grid, large species first, at the
///   full diameters (at most 1000 attempts per particle before falling back).
/// - denser (up to 0.55), or when RSI fails: RSI at reduced diameters lambda sigma_i with
///   lambda^3 phi = 0.25, then Monte-Carlo "inflation" sweeps: every particle takes a random
///   hard-sphere move and then grows towards its own sigma_i by half its free gap to its nearest
///   neighbour (each particle limited only by its own neighbours, not by the global smallest gap,
///   so growth is fast), until every diameter has reached sigma_i; then as many sweeps again at
///   the full sizes, which relax the excess of near contacts the growth leaves. Each particle's
///   move size adapts to ~17 % accepted moves (a caged sphere keeps moving). Inflation sweeps at
///   N = 2000 (seeds 1-3): phi = 0.5 392-431, 0.55 1440-1533; N = 32 000 at 0.5: 533. The result is disordered and
///   non-overlapping (gap >= 0 exactly); the engine's optional elastic equilibration relaxes
///   the pair structure afterwards.
/// Velocities (maxwellian_velocities): each species at T_i = 1 (variance T/m_i per component),
/// total momentum removed, then each species rescaled to T_i = 1 exactly.
#include <cstdint>

#include "granmix/core/mixture.hpp"
#include "granmix/core/snapshot.hpp"

namespace granmix::core {

/// Largest volume fraction random_positions accepts.
inline constexpr double kPhiMaxInitial = 0.55;

/// Particle order of every state: species 0 first (N_0 particles), then species 1, ...
/// Fills L, x, y, z (in [0, L)), species, mass, diameter of `out`. Throws InputError when
/// box.phi_realised > kPhiMaxInitial or the box is smaller than 2 sigma_max, RunError if the
/// inflation does not converge (it does up to 0.55 in practice).
/// `sweeps`, when given, receives the number of Monte-Carlo sweeps, inflation and relaxation (0:
/// RSI at full size sufficed).
void random_positions(const Mixture& m, const BoxCount& box, std::uint64_t seed, Snapshot& out,
                      int* sweeps = nullptr);

/// Maxwellian velocities at T_i = T for every species, zero total momentum. `out` must already
/// hold species and mass (random_positions fills them). T > 0.
void maxwellian_velocities(std::uint64_t seed, double T, Snapshot& out);

/// random_positions(seed) + maxwellian_velocities(seed ^ 0x5bd1e995..., T = 1).
Snapshot make_initial_state(const Mixture& m, const BoxCount& box, std::uint64_t seed);

}  // namespace granmix::core
