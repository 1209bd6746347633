#pragma once
/// \file neighbor.hpp
/// Cell binning and a full Verlet neighbour list for a periodic cube, efficient for size ratios
/// 3-4: particles are binned per species on one grid whose cell size is the SMALLEST pair cutoff;
/// particle i of species a searches the grid of species b only within the stencil radius
/// ceil(cut_ab / cell) that its own pair needs, so small particles never pay for the large pair.
/// Rows are sorted by neighbour index, so the list (and every force sum) is independent of the
/// order in which threads bin particles: Serial, OpenMP and CUDA give identical lists.
#include <Kokkos_Core.hpp>

namespace granmix::kernels {

template <class MemSpace>
struct NeighborList {
  Kokkos::View<int*, MemSpace> offsets;    ///< (N+1) row starts
  Kokkos::View<int*, MemSpace> neighbors;  ///< column indices, rows sorted ascending
  int total = 0;                           ///< entries in use
};

/// Binning workspace, reused between rebuilds (allocation only when the grid grows).
template <class MemSpace>
struct CellBins {
  int nc = 0;          ///< cells per side
  double cell = 0;     ///< cell side (>= smallest cutoff)
  int species = 0;
  Kokkos::View<int*, MemSpace> cell_of;     ///< (N) bin of each particle: species * nc^3 + cell
  Kokkos::View<int*, MemSpace> bin_start;   ///< (S nc^3 + 1)
  Kokkos::View<int*, MemSpace> bin_fill;    ///< (S nc^3) cursor
  Kokkos::View<int*, MemSpace> sorted;      ///< (N) particle ids grouped by bin
};

/// Minimum-image difference along one axis for coordinates inside [0, L) (so |d| < L): two
/// compares instead of floor(), which is a library call on baseline x86-64.
KOKKOS_INLINE_FUNCTION double min_image(double d, double L, double /*invL*/) {
  const double h = 0.5 * L;
  return d > h ? d - L : (d < -h ? d + L : d);
}

/// Bin particles. `cutoff` is (S x S) pair cutoffs; the cell size is the smallest cutoff, or
/// L / floor(L / cut_min) so cells tile the box.
template <class ExecSpace, class PosView, class SpeciesView, class MemSpace>
void bin_particles(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z,
                   const SpeciesView& species, int n_species, double L, double cut_min, CellBins<MemSpace>& b) {
  const int N = static_cast<int>(x.extent(0));
  int nc = static_cast<int>(L / cut_min);
  if (nc < 1) nc = 1;
  if (nc > 1024) nc = 1024;
  const int nbins = n_species * nc * nc * nc;
  if (b.cell_of.extent(0) != static_cast<std::size_t>(N)) {
    b.cell_of = Kokkos::View<int*, MemSpace>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "granmix::soft::cell_of"), N);
    b.sorted = Kokkos::View<int*, MemSpace>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "granmix::soft::sorted"), N);
  }
  if (b.bin_start.extent(0) != static_cast<std::size_t>(nbins + 1)) {
    b.bin_start = Kokkos::View<int*, MemSpace>("granmix::soft::bin_start", nbins + 1);
    b.bin_fill = Kokkos::View<int*, MemSpace>("granmix::soft::bin_fill", nbins);
  }
  b.nc = nc;
  b.cell = L / nc;
  b.species = n_species;
  const double inv_cell = nc / L;
  auto cell_of = b.cell_of;
  auto start = b.bin_start;
  auto fill = b.bin_fill;
  auto sorted = b.sorted;
  Kokkos::deep_copy(exec, fill, 0);
  Kokkos::parallel_for(
      "granmix::soft::bin_count", Kokkos::RangePolicy<ExecSpace>(exec, 0, N), KOKKOS_LAMBDA(const int i) {
        int cx = static_cast<int>(x(i) * inv_cell), cy = static_cast<int>(y(i) * inv_cell),
            cz = static_cast<int>(z(i) * inv_cell);
        cx = cx < 0 ? 0 : (cx >= nc ? nc - 1 : cx);
        cy = cy < 0 ? 0 : (cy >= nc ? nc - 1 : cy);
        cz = cz < 0 ? 0 : (cz >= nc ? nc - 1 : cz);
        const int bin = ((species(i) * nc + cz) * nc + cy) * nc + cx;
        cell_of(i) = bin;
        Kokkos::atomic_increment(&fill(bin));
      });
  Kokkos::parallel_scan(
      "granmix::soft::bin_scan", Kokkos::RangePolicy<ExecSpace>(exec, 0, nbins),
      KOKKOS_LAMBDA(const int k, int& acc, const bool final) {
        const int c = fill(k);
        if (final) {
          start(k) = acc;
          fill(k) = acc;
        }
        acc += c;
        if (final && k == nbins - 1) start(nbins) = acc;
      });
  Kokkos::parallel_for(
      "granmix::soft::bin_fill", Kokkos::RangePolicy<ExecSpace>(exec, 0, N), KOKKOS_LAMBDA(const int i) {
        const int slot = Kokkos::atomic_fetch_add(&fill(cell_of(i)), 1);
        sorted(slot) = i;
      });
}

/// Visits every candidate j of particle i within the pair cutoff, over the stencil of each
/// species grid (a plain struct, so no lambda captures `this` and CUDA sees no generic lambda).
template <class PosView, class SpeciesView, class CutView, class MemSpace>
struct StencilVisitor {
  PosView x, y, z;
  SpeciesView species;
  CutView cutoff;
  Kokkos::View<int*, MemSpace> cell_of, start, sorted;
  double L, invL, cell;
  int nc, S;

  template <class F>
  KOKKOS_INLINE_FUNCTION void operator()(const int i, F&& f) const {
    const int cell_idx = cell_of(i) % (nc * nc * nc);
    const int cx = cell_idx % nc, cy = (cell_idx / nc) % nc, cz = cell_idx / (nc * nc);
    const int si = species(i);
    for (int sb = 0; sb < S; ++sb) {
      const double cut = cutoff(si, sb), cut2 = cut * cut;
      int r = static_cast<int>(ceil(cut / cell - 1e-12));
      if (r < 1) r = 1;
      const bool all = 2 * r + 1 >= nc;  // the stencil wraps the whole box: visit each cell once
      const int lo = all ? 0 : -r, hi = all ? nc - 1 : r;
      for (int dz = lo; dz <= hi; ++dz)
        for (int dy = lo; dy <= hi; ++dy)
          for (int dx = lo; dx <= hi; ++dx) {
            const int ox = all ? dx : (cx + dx + nc) % nc, oy = all ? dy : (cy + dy + nc) % nc,
                      oz = all ? dz : (cz + dz + nc) % nc;
            const int nb = ((sb * nc + oz) * nc + oy) * nc + ox;
            for (int k = start(nb); k < start(nb + 1); ++k) {
              const int j = sorted(k);
              if (j == i) continue;
              const double rx = min_image(x(i) - x(j), L, invL), ry = min_image(y(i) - y(j), L, invL),
                           rz = min_image(z(i) - z(j), L, invL);
              if (rx * rx + ry * ry + rz * rz < cut2) f(j);
            }
          }
    }
  }
};

/// Build the full neighbour list: j is a neighbour of i (j != i) when the minimum-image distance
/// is below cutoff(species_i, species_j). `cutoff` is a (S, S) View. Grows the list as needed.
template <class ExecSpace, class PosView, class SpeciesView, class CutView, class MemSpace>
void build_neighbor_list(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z,
                         const SpeciesView& species, const CutView& cutoff, double L, const CellBins<MemSpace>& b,
                         NeighborList<MemSpace>& list) {
  const int N = static_cast<int>(x.extent(0));
  const int nc = b.nc, S = b.species;
  const double cell = b.cell, invL = 1.0 / L;
  auto cell_of = b.cell_of;
  auto start = b.bin_start;
  auto sorted = b.sorted;
  if (list.offsets.extent(0) != static_cast<std::size_t>(N + 1))
    list.offsets = Kokkos::View<int*, MemSpace>("granmix::soft::nlist_offsets", N + 1);
  auto offsets = list.offsets;

  const StencilVisitor<PosView, SpeciesView, CutView, MemSpace> visit{x, y, z, species, cutoff, cell_of, start, sorted,
                                                                    L, invL, cell, nc, S};

  Kokkos::parallel_for(
      "granmix::soft::nlist_count", Kokkos::RangePolicy<ExecSpace>(exec, 0, N), KOKKOS_LAMBDA(const int i) {
        int c = 0;
        visit(i, [&](int) { ++c; });
        offsets(i + 1) = c;
      });
  int total = 0;
  Kokkos::parallel_scan(
      "granmix::soft::nlist_scan", Kokkos::RangePolicy<ExecSpace>(exec, 0, N + 1),
      KOKKOS_LAMBDA(const int k, int& acc, const bool final) {
        const int c = k == 0 ? 0 : offsets(k);
        acc += c;
        if (final) offsets(k) = acc;
      },
      total);
  if (list.neighbors.extent(0) < static_cast<std::size_t>(total)) {
    const std::size_t cap = static_cast<std::size_t>(total) + static_cast<std::size_t>(total) / 5 + 16;
    list.neighbors = Kokkos::View<int*, MemSpace>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "granmix::soft::nlist"), cap);
  }
  list.total = total;
  auto nbr = list.neighbors;
  Kokkos::parallel_for(
      "granmix::soft::nlist_fill", Kokkos::RangePolicy<ExecSpace>(exec, 0, N), KOKKOS_LAMBDA(const int i) {
        int at = offsets(i);
        const int row = at;
        visit(i, [&](int j) { nbr(at++) = j; });
        // Insertion sort of the row (rows are short): a deterministic order on every backend.
        for (int a = row + 1; a < at; ++a) {
          const int v = nbr(a);
          int c = a - 1;
          while (c >= row && nbr(c) > v) {
            nbr(c + 1) = nbr(c);
            --c;
          }
          nbr(c + 1) = v;
        }
      });
  exec.fence();
}

}  // namespace granmix::kernels
