// Writes granmix's initial state (core::make_initial_state, the one bench_soft starts from: seed 1)
// of the issue-#5 throughput scene as a LAMMPS data file (atom_style sphere), so that
// benchmarks/lammps_compare.sh runs LAMMPS on exactly the same configuration.
// Usage: write_lammps_data N SIZE_RATIO FILE
#include <cmath>
#include <cstdio>
#include <exception>

#include "driver_args.hpp"
#include <cstdlib>

#include "granmix/core/initial_state.hpp"
#include "granmix/core/mixture.hpp"

int main(int argc, char** argv) try {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s N SIZE_RATIO FILE\n", argv[0]);
    return 2;
  }
  const long N = static_cast<long>(granmix::bench::int_arg(argv[1], "N", 2, 2147483647LL));
  const double R = granmix::bench::num_arg(argv[2], "SIZE_RATIO", 0.0, 1e100, true, "(0, 1e100]");
  const auto m = granmix::core::Mixture::binary(0.5, 2.0, R, 0.2, 0.9, 0.9, 0.9);
  const auto box = granmix::core::box_for_count(m, N);
  const auto s = granmix::core::make_initial_state(m, box, 1);
  FILE* f = std::fopen(argv[3], "w");
  if (!f) {
    std::fprintf(stderr, "cannot write %s\n", argv[3]);
    return 2;
  }
  std::fprintf(f, "granmix initial state, seed 1\n\n%zu atoms\n2 atom types\n\n", s.size());
  std::fprintf(f, "0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n\nAtoms # sphere\n\n", s.L, s.L, s.L);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const int sp = s.species[i];
    const double d = s.diameter[sp], rho = s.mass[sp] / (M_PI / 6.0 * d * d * d);
    std::fprintf(f, "%zu %d %.17g %.17g %.17g %.17g %.17g\n", i + 1, sp + 1, d, rho, s.x[i], s.y[i], s.z[i]);
  }
  std::fprintf(f, "\nVelocities\n\n");
  for (std::size_t i = 0; i < s.size(); ++i)
    std::fprintf(f, "%zu %.17g %.17g %.17g 0 0 0\n", i + 1, s.vx[i], s.vy[i], s.vz[i]);
  std::fclose(f);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "write_lammps_data: %s\n", e.what());
  return 2;
}
