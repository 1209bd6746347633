#pragma once
// Shared helpers of the CLI commands (only src/cli reads argv).
#include <string>
#include <vector>

#include "granmix/core/mixture.hpp"
#include "granmix/core/scene.hpp"
#include "granmix/theory/enskog.hpp"

namespace granmix::cli {

/// The theory's view of a mixture.
theory::MixtureParams to_theory(const core::Mixture& m);
/// Resolve the box of a scene: L_over_L_vortex becomes L_over_sigma12 through the theory.
/// Returns the particle counts; updates scene.box in place so the resolved scene re-runs alike.
core::BoxCount resolve_box(core::Scene& scene);
/// Print a readable table of a theory prediction.
std::string theory_table(const core::Mixture& m, const theory::Prediction& p);
/// One JSON object with the theory prediction.
std::string theory_json(const theory::Prediction& p);

}  // namespace granmix::cli
