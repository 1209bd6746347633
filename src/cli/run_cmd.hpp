#pragma once
// The simulation commands of the CLI: run, spectrum, modes.
#include <optional>
#include <string>
#include <vector>

namespace granmix::cli {

struct RunArgs {
  std::string scene;
  std::vector<std::string> sets;
  std::optional<std::string> engine;  ///< --engine (given, even empty: overrides engine.kind)
  std::string out;     ///< overrides output.file when set
  bool json = false;
  /// --replicates and --threads: override run.replicates and run.threads when given, checked
  /// there like the scene's own values (so --replicates 0 is an error, not "the scene's value").
  /// Kept as given (an integer's digits, checked in load()), so that a value beyond int's range
  /// is refused with the key's allowed range rather than CLI11's bare "Could not convert".
  std::optional<std::string> replicates, threads;
  bool quiet = false;  ///< no progress line
};

/// `granmix run`: simulate the scene (replicates), print the comparison with theory, write HDF5.
int run_cmd(const RunArgs& a, std::vector<std::string> kokkos_args);
/// `granmix spectrum FILE.h5`: shell spectra of the last snapshot and the detector's verdict.
int spectrum_cmd(const std::string& file, bool json, int grid);
/// `granmix modes SCENE`: transverse-mode relaxation rates -> measured zeta0*, eta*, k_c, L_vortex.
int modes_cmd(const RunArgs& a, std::vector<std::string> kokkos_args);

}  // namespace granmix::cli
