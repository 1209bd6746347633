#pragma once
/// \file scene.hpp
/// A Scene is plain data: everything a run needs, every seed included. io/scene.hpp parses and
/// validates it from TOML and writes it back; engines, analysis and the CLI read it.
#include <cstdint>
#include <optional>
#include <string>

#include "granmix/core/mixture.hpp"

namespace granmix::core {

struct BoxSettings {
  std::optional<double> L_over_sigma12;   ///< box side in units of sigma_12 (sigma_1 for one species)
  std::optional<std::int64_t> N;          ///< or the total particle number
  std::optional<double> L_over_L_vortex;  ///< or the side in units of the theory's L_vortex (resolved by the CLI)
};

struct EngineSettings {
  std::string kind = "event";  ///< "event" (exact hard spheres) or "soft" (Kokkos spring-dashpot)
  // event-driven engine
  double tc = 1e-5;            ///< TC model: a collision within tc (in units of the Enskog mean free time) of either particle's previous collision is elastic; 0 turns the model off
  bool reference = false;      ///< slow exact reference mode (all-pairs prediction, no cells)
  std::string simd = "auto";   ///< pair-time loop: "auto" (the widest this CPU runs), "avx512" or "sse2" (same results)
  // soft-sphere engine
  double overlap = 0.005;          ///< (default from the run-time-against-error table, README) largest overlap delta/sigma12 of an undamped head-on collision at sqrt(3T/mu_ij)
  int steps_per_contact = 50;      ///< time step = shortest pair contact time / steps_per_contact
  double skin = 0.3;               ///< Verlet skin in units of sigma12 (Mixture::sigma_ref)
  double overlap_limit = 10.0;     ///< stop when an overlap exceeds this multiple of the target
};

struct RunSettings {
  double cpp = 100;              ///< run length in collisions per particle (after equilibration)
  std::uint64_t seed = 1;        ///< RNG seed of the initial state; replicate r uses seed + r
  bool rescale = true;           ///< rescale velocities to constant T (exact time reparametrisation)
  double equilibrate_cpp = 0;    ///< elastic equilibration before cooling starts
  double sample_every_cpp = 1;   ///< observables time-series interval
  double skip_cpp = 20;          ///< HCS transient excluded from fits and means
  int replicates = 1;            ///< independent seeds run by `granmix run`
  int threads = 0;               ///< worker threads for replicates (0: all hardware threads)
};

struct AnalysisSettings {
  bool vortex = true;            ///< run the vortex detector (and record lowest-shell modes)
  double modes_every_cpp = 1;    ///< interval of the on-the-fly lowest-shell Fourier modes
  int shells = 4;                ///< lowest |n|^2 shells recorded
  double dominance = 3.0;        ///< detector: lowest shell must exceed all higher shells by this factor
  double window_cpp = 50;        ///< detector: growth window at the end of the run
  int low_n2 = 1;                ///< detector: shells with |n|^2 <= low_n2 are "the lowest" (1: k = 2pi/L; 4: up to 4pi/L)
  double growth_sigma = 3.0;     ///< detector: the fitted slope of ln E over the window must exceed this many standard errors
  double level = 20.0;           ///< detector: a window mean of the lowest shells' E (uncorrelated gas: 1) this high is unstable
};

struct OutputSettings {
  std::string file;                ///< HDF5 file ("" for none)
  double snapshots_every_cpp = 0;  ///< particle snapshots interval (0: first and last only)
};

struct Scene {
  Mixture mixture;
  BoxSettings box;
  EngineSettings engine;
  RunSettings run;
  AnalysisSettings analysis;
  OutputSettings output;
};

}  // namespace granmix::core
