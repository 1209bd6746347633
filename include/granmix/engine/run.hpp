#pragma once
/// \file run.hpp
/// The run driver shared by both engines: sampling of observables into a time series, the
/// summary figures of one run, and R independent replicates run in parallel on std::threads.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "granmix/analysis/detector.hpp"
#include "granmix/analysis/spectra.hpp"

#include <limits>

#include "granmix/core/mixture.hpp"
#include "granmix/core/scene.hpp"
#include "granmix/engine/engine.hpp"
#include "granmix/engine/soft.hpp"

namespace granmix::engine {

/// Build the engine the scene asks for: "event" or "soft" (Kokkos must then be initialised);
/// any other kind is a core::InputError. `seed` is the replicate's seed.
std::unique_ptr<Engine> make_engine(const core::Scene& scene, const core::BoxCount& box, std::uint64_t seed);

/// Summary figures of one run (or, in ReplicateSummary, their mean and standard error).
struct Summary {
  // The first four are NaN where the samples at cpp >= skip_cpp do not give them (none for
  // T1/T2; fewer than two for the others): a run that ends at or just after skip_cpp.
  /// T_1/T_2 as the ratio of the means over the samples with cpp >= skip_cpp of T_1/T and T_2/T (1
  /// for s = 1): relabelling the species inverts it, and identical species give 1 (the mean of
  /// the ratio T_1/T_2 was biased by its fluctuations: +13 % at N = 10, ~1.3 / N)
  double T1_over_T2 = 1;
  double T1_over_T = 1, T2_over_T = 1;   ///< those two means (1 for s = 1)
  double cooling_rate_per_cpp = 0;       ///< -d ln T_unscaled / dC, least-squares slope over samples after skip_cpp
  double zeta0_star = 0;                 ///< -(1/2) d ln T_unscaled / d tau, the same fit against tau (theory's zeta0*)
  double collision_rate_over_enskog = 0; ///< measured cpp per unscaled time / Enskog sum_ij x_i nu_ij(T_i), after skip
  double p_over_nT = 1;                  ///< 1 + p_c / (n T): 1 + the change of Observables::virial over that of tau, after skip
  double wall_seconds = 0;               ///< wall time of the run (engine construction included)
  double collisions = 0;                 ///< collisions executed after cooling started
  double collisions_per_second = 0;      ///< collisions / wall time of the cooling part
  double events_per_collision = 0;       ///< all events (stale, cell crossings) per collision
  double vortex_unstable = 0;            ///< 1 when the vortex detector judged the run unstable, else 0
  double vortex_onset_cpp = std::numeric_limits<double>::quiet_NaN();  ///< NaN when stable or not judged
};

/// The time series and summary of one run.
struct RunResult {
  std::uint64_t seed = 0;
  std::vector<Observables> series;  ///< samples at cpp = 0, sample_every_cpp, ..., run.cpp
  Summary summary;
  /// Lowest-shell Fourier modes every analysis.modes_every_cpp (when analysis.vortex), and the
  /// vortex detector's verdict on them.
  analysis::ModeSeries modes;
  std::optional<analysis::DetectorResult> detector;
  /// Particle snapshots (only when RunOptions::keep_snapshots and this is replicate 0): at
  /// cpp = 0, every output.snapshots_every_cpp, and at the end (first and last when 0).
  std::vector<core::Snapshot> snapshots;
  /// Empty, or the core::RunError message of a run that stopped early (the series up to there is kept).
  std::string error;
  /// Soft-engine figures (steps, dt, largest overlap, threads, backend); empty for the event engine.
  SoftStats soft;
};

/// What the caller wants from a run besides the series.
struct RunOptions {
  /// Called from the worker thread after every sample: (replicate, cpp reached, cpp target).
  std::function<void(int, double, double)> progress;
  /// Keep particle snapshots of replicate 0 (for the HDF5 output).
  bool keep_snapshots = false;
  /// Rethrow a RunError (true) or keep the partial series and record the message (false).
  bool rethrow = true;
  /// Record the lowest-shell modes even where the scene runs no vortex detector (granmix modes,
  /// which fits them; the detector still runs only with analysis.vortex).
  bool record_modes = false;
  /// Bytes the run may use for its engines and snapshots (check_memory): < 0 what the machine has
  /// available (available_memory_bytes()), 0 no check.
  double available_memory = -1.0;
};

/// Mean and standard error (sample standard deviation / sqrt(R); NaN for R = 1) of a figure.
struct MeanError {
  double mean = 0;
  double stderr_ = 0;
};

struct ReplicateSummary {
  MeanError T1_over_T2, cooling_rate_per_cpp, zeta0_star, collision_rate_over_enskog, p_over_nT, wall_seconds, collisions,
      collisions_per_second, events_per_collision;
  /// Where the runs ended (their last samples: an interrupted ensemble's replicates end apart)
  /// and the TC model's elastic collisions there.
  MeanError cpp, tau, tc_elastic;
  /// Soft engine (zero for the event engine): steps, particle steps per second of stepping wall
  /// time and the time step, each the mean; the largest overlap the largest over the runs.
  MeanError steps, particle_steps_per_second, dt;
  double max_overlap_over_sigma = 0;
  int unstable = 0;   ///< replicates the vortex detector judged unstable
  int judged = 0;     ///< replicates with a verdict (stable or unstable)
  double earliest_onset_cpp = std::numeric_limits<double>::quiet_NaN();
  double earliest_cluster_onset_cpp = std::numeric_limits<double>::quiet_NaN();
  /// The replicate whose verdict is the ensemble's: the first unstable one, else the first judged,
  /// else the first (its detector reason is the ensemble's vortex_reason).
  int witness = 0;
};

struct ReplicateResult {
  std::vector<RunResult> runs;  ///< in seed order: seed, seed + 1, ..., seed + R - 1
  ReplicateSummary summary;
};

/// Summary figures of a finished series (exposed for tests and for engines' own drivers).
/// Uses theory's chi_bmcsl at the box's realised density for the Enskog collision rate.
Summary summarise(const core::Scene& scene, const core::BoxCount& box, const std::vector<Observables>& series);

/// Run one replicate with `seed`: build the engine, sample every run.sample_every_cpp up to run.cpp,
/// record lowest-shell modes every analysis.modes_every_cpp when analysis.vortex (and judge them).
RunResult run_one(const core::Scene& scene, const core::BoxCount& box, std::uint64_t seed, int replicate = 0,
                  const RunOptions& options = {});

/// Records one schedule may make per run (samples, mode records, snapshots).
constexpr double kMaxRecordsPerRun = 1e6;
/// Refuses (core::InputError naming the key and the smallest interval allowed) a run whose
/// run.sample_every_cpp, analysis.modes_every_cpp (with analysis.vortex) or, with keep_snapshots,
/// output.snapshots_every_cpp makes more than kMaxRecordsPerRun records over run.cpp: each record
/// is an engine call and a stored sample, so 1e9 of them take hours (run.sample_every_cpp = 1e-9
/// over 1 cpp of scenes/default.toml showed 0 cpp done and an ETA of 7 hours after a minute,
/// before 2026-12-22). run_replicates() calls it first.
void check_records(const core::Scene& scene, bool keep_snapshots);
/// Refuses (core::InputError naming analysis.shells and analysis.low_n2) a detector that has no
/// shell above low_n2 among the analysis.shells lowest: it compares the shells up to low_n2 with
/// those above. Only with analysis.vortex; run_replicates() and `granmix scene check` call it.
void check_detector(const core::Scene& scene);
/// Refuses (core::InputError naming the key to change) a run whose estimated peak memory exceeds
/// `available` bytes (0: no check): `parallel` engines of box.N particles at their measured peak
/// bytes per particle (event engine 160, soft engine soft_host_bytes_per_particle()), plus, with
/// keep_snapshots, the snapshots kept for the output file, plus the time series and mode records of
/// all `replicates` (kept until the run ends; from the records' sizes). run_replicates() calls it
/// before any engine is made (RunOptions::available_memory), so a box too large for the machine
/// ends with a message instead of the kernel's out-of-memory kill.
void check_memory(const core::Scene& scene, const core::BoxCount& box, int parallel, int replicates,
                  bool keep_snapshots, double available);
/// MemAvailable of /proc/meminfo in bytes (0 where it cannot be read).
double available_memory_bytes();

/// Run `replicates` independent replicates (seeds run.seed ... run.seed + R - 1) on `threads`
/// std::threads (0: hardware concurrency; never more threads than replicates). The soft engine
/// runs its replicates one after the other (each uses every Kokkos thread). With
/// options.rethrow the first exception of any replicate is rethrown after all threads have stopped.
ReplicateResult run_replicates(const core::Scene& scene, const core::BoxCount& box, int replicates, int threads,
                               const RunOptions& options = {});
/// The replicate figures of `runs` (means and standard errors over them, the detector's counts):
/// what run_replicates() puts in ReplicateResult::summary, for any subset of its runs.
ReplicateSummary summarise_replicates(const std::vector<RunResult>& runs);
/// Same with scene.run.replicates and scene.run.threads.
ReplicateResult run_replicates(const core::Scene& scene, const core::BoxCount& box, const RunOptions& options = {});

}  // namespace granmix::engine
