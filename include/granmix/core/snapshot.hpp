#pragma once
/// \file snapshot.hpp
/// A host copy of the particle state: what engines hand to the analysis and to the output.
/// Structure of arrays; positions are wrapped into [0, L).
#include <cstdint>
#include <vector>

namespace granmix::core {

struct Snapshot {
  double L = 0;          ///< cubic box side
  double time = 0;       ///< time of the dynamics without rescaling (as engine::Observables::time)
  double cpp = 0;        ///< collisions per particle so far (2 x collisions / N)
  double tau = 0;        ///< the paper's tau = (1/2) int nu_H dt of the unscaled dynamics
  std::vector<double> x, y, z;     ///< positions, size N
  std::vector<double> vx, vy, vz;  ///< velocities, size N
  std::vector<int> species;        ///< species id per particle, in [0, s)
  std::vector<double> mass;        ///< mass of each species, size s
  std::vector<double> diameter;    ///< diameter of each species, size s

  std::size_t size() const { return x.size(); }
};

}  // namespace granmix::core
