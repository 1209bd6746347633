#pragma once
/// \file neighbor.hpp
/// Cell binning and a full Verlet neighbour list for a periodic cube, efficient for size ratios
/// 3-4: particles are binned per size class (species with the same pair cutoffs: one class for
/// a mixture of equal sizes) on one grid whose cell size is the SMALLEST pair cutoff; particle i
/// of species a searches the grid of class c only within the stencil radius ceil(cut_ac / cell)
/// that its own pair needs, so small particles never pay for the large pair.
/// Rows are sorted by neighbour index, so the list (and every force sum) is independent of the
/// order in which threads bin particles: Serial, OpenMP and CUDA give identical lists.
#include <Kokkos_Core.hpp>
#include <chrono>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

/// Defined while a device compiler pass (CUDA, HIP, SYCL) compiles the code: the host-only
/// paths of the kernels (timers, prefetches, buffered loops) test it.
#if defined(__CUDA_ARCH__) || defined(__HIP_DEVICE_COMPILE__) || defined(__SYCL_DEVICE_ONLY__)
#define GRANMIX_DEVICE_PASS 1
#endif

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
  int species = 0;     ///< species (S)
  int classes = 0;     ///< size classes (grids): species with equal cutoff rows share one
  double inv_cell = 0; ///< nc / L
  Kokkos::View<int*, MemSpace> cls;         ///< (S) class of each species
  Kokkos::View<int*, MemSpace> rep;         ///< (classes) one species of each class
  Kokkos::View<int*, MemSpace> rank;        ///< (N) scratch: a particle's rank in its bin while binning
  Kokkos::View<int*, MemSpace> bin_start;   ///< (S nc^3 + 1)
  Kokkos::View<int*, MemSpace> sorted;      ///< (N) particle ids grouped by bin, ascending within a bin
  /// True once the caller has permuted its particles into bin order (permute_into_bin_order):
  /// then sorted(k) == k, and the neighbour search reads bins as contiguous index ranges.
  bool identity = false;
};

/// Minimum-image difference along one axis for coordinates inside [0, L) (so |d| < L): two
/// compares instead of floor(), which is a library call on baseline x86-64.
KOKKOS_INLINE_FUNCTION double min_image(double d, double L, double /*invL*/) {
  const double h = 0.5 * L;
  return d > h ? d - L : (d < -h ? d + L : d);
}

/// Cell of a coordinate in [0, L) along one axis (clamped: a coordinate may round to L).
KOKKOS_INLINE_FUNCTION int cell_coord(double x, double inv_cell, int nc) {
  const int c = static_cast<int>(x * inv_cell);
  return c < 0 ? 0 : (c >= nc ? nc - 1 : c);
}

/// Bin of a particle: size-class-major, then cells z, y, x.
KOKKOS_INLINE_FUNCTION int bin_index(int cls, double x, double y, double z, double inv_cell, int nc) {
  return ((cls * nc + cell_coord(z, inv_cell, nc)) * nc + cell_coord(y, inv_cell, nc)) * nc +
         cell_coord(x, inv_cell, nc);
}

/// The size classes of S species from their (S x S, row-major, host) pair cutoffs: species a and
/// b share a class when cutoff(a, c) == cutoff(b, c) for every c, so a pair's cutoff depends
/// only on the species of one particle and the class of the other. Classes are numbered in
/// order of their first species. Returns the class of each species.
inline std::vector<int> size_classes(const double* cutoff, int S) {
  std::vector<int> cls(static_cast<std::size_t>(S), -1);
  int classes = 0;
  for (int a = 0; a < S; ++a) {
    if (cls[a] >= 0) continue;
    cls[a] = classes;
    for (int b = a + 1; b < S; ++b) {
      bool same = cls[b] < 0;
      for (int c = 0; c < S && same; ++c) same = cutoff[a * S + c] == cutoff[b * S + c];
      if (same) cls[b] = classes;
    }
    ++classes;
  }
  return cls;
}

/// Give the bins the class of each species (size_classes; by default each species is a class).
template <class MemSpace>
void set_size_classes(CellBins<MemSpace>& b, const std::vector<int>& cls) {
  const int S = static_cast<int>(cls.size());
  int classes = 0;
  for (int c : cls) classes = c + 1 > classes ? c + 1 : classes;
  b.cls = Kokkos::View<int*, MemSpace>("granmix::soft::species_class", S);
  b.rep = Kokkos::View<int*, MemSpace>("granmix::soft::class_species", classes);
  auto hc = Kokkos::create_mirror_view(b.cls);
  auto hr = Kokkos::create_mirror_view(b.rep);
  for (int a = S - 1; a >= 0; --a) {
    hc(a) = cls[a];
    hr(cls[a]) = a;
  }
  Kokkos::deep_copy(b.cls, hc);
  Kokkos::deep_copy(b.rep, hr);
  b.species = S;
  b.classes = classes;
}

/// Sort v(lo..hi-1) ascending in place by insertion (ranges here hold a few entries: bins ~1
/// particle, neighbour rows ~4), so results do not depend on the order threads filled them.
template <class IntView>
KOKKOS_INLINE_FUNCTION void insertion_sort(const IntView& v, int lo, int hi) {
  for (int a = lo + 1; a < hi; ++a) {
    const int key = v(a);
    int c = a - 1;
    while (c >= lo && v(c) > key) {
      v(c + 1) = v(c);
      --c;
    }
    v(c + 1) = key;
  }
}

/// The most bins (cells x species) per particle bin_particles makes.
constexpr double kMaxBinsPerParticle = 4.0;

/// Bin particles (by size class: set_size_classes first, or each species is its own class). No
/// per-particle bin index is stored: it is recomputed from the positions
/// (cell_coord) wherever it is needed, and the bin start array doubles as the counter. The cell
/// size is the smallest pair cutoff cut_min, L / floor(L / cut_min) so cells tile the box, but
/// no more than kMaxBinsPerParticle bins per particle: at size ratio 3 the small pair's cells
/// hold ~0.03 particles each and the bin array alone would take ~130 B per particle (measured:
/// N = 32 768, sigma1/sigma2 = 3, phi = 0.2: 2 x 81^3 bins); coarser cells there only add
/// candidates to the small-small search and take cells off the large-large one.
template <class ExecSpace, class PosView, class SpeciesView, class MemSpace>
void bin_particles(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z,
                   const SpeciesView& species, int n_species, double L, double cut_min, CellBins<MemSpace>& b) {
  const int N = static_cast<int>(x.extent(0));
  if (b.species != n_species || b.cls.extent(0) != static_cast<std::size_t>(n_species)) {
    std::vector<int> own(static_cast<std::size_t>(n_species));
    for (int a = 0; a < n_species; ++a) own[a] = a;
    set_size_classes(b, own);
  }
  const int n_classes = b.classes;
  const int nc_cap = static_cast<int>(std::cbrt(kMaxBinsPerParticle * static_cast<double>(N) / n_classes));
  // (the min in double: L / cut_min of a dilute box can exceed an int)
  int nc = static_cast<int>(std::min(L / cut_min, static_cast<double>(nc_cap)));
  if (nc < 1) nc = 1;
  if (nc > 1024) nc = 1024;
  const int nbins = n_classes * nc * nc * nc;
  if (b.rank.extent(0) != static_cast<std::size_t>(N)) {
    b.rank = Kokkos::View<int*, MemSpace>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "granmix::soft::bin_rank"), N);
    b.sorted = Kokkos::View<int*, MemSpace>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "granmix::soft::sorted"), N);
  }
  if (b.bin_start.extent(0) != static_cast<std::size_t>(nbins + 1))
    b.bin_start = Kokkos::View<int*, MemSpace>("granmix::soft::bin_start", nbins + 1);
  b.nc = nc;
  b.cell = L / nc;
  const double inv_cell = nc / L;
  const auto cls = b.cls;
  b.inv_cell = inv_cell;
  auto rank = b.rank;
  auto start = b.bin_start;
  auto sorted = b.sorted;
  Kokkos::deep_copy(exec, start, 0);
  Kokkos::parallel_for(
      "granmix::soft::bin_count", Kokkos::RangePolicy<ExecSpace>(exec, 0, N), KOKKOS_LAMBDA(const int i) {
        const int bin = bin_index(cls(species(i)), x(i), y(i), z(i), inv_cell, nc);
        rank(i) = Kokkos::atomic_fetch_add(&start(bin), 1);
      });
  Kokkos::parallel_scan(
      "granmix::soft::bin_scan", Kokkos::RangePolicy<ExecSpace>(exec, 0, nbins + 1),
      KOKKOS_LAMBDA(const int k, int& acc, const bool final) {
        const int c = k < nbins ? start(k) : 0;
        if (final) start(k) = acc;
        acc += c;
      });
  Kokkos::parallel_for(
      "granmix::soft::bin_fill", Kokkos::RangePolicy<ExecSpace>(exec, 0, N), KOKKOS_LAMBDA(const int i) {
        const int bin = bin_index(cls(species(i)), x(i), y(i), z(i), inv_cell, nc);
        sorted(start(bin) + rank(i)) = i;
      });
  // Threads fill a bin in any order: sort each bin by particle id (bins hold ~1 particle), so the
  // bin order, and the permutation derived from it, is the same on every backend.
  Kokkos::parallel_for(
      "granmix::soft::bin_sort", Kokkos::RangePolicy<ExecSpace>(exec, 0, nbins), KOKKOS_LAMBDA(const int k) {
        insertion_sort(sorted, start(k), start(k + 1));
      });
  b.identity = false;
}

/// Gather `src` into `dst` in bin order: dst(k) = src(sorted(k)). Up to three arrays per launch.
template <class ExecSpace, class View, class MemSpace>
void gather3(const ExecSpace& exec, const CellBins<MemSpace>& b, const View& s0, const View& s1, const View& s2,
             const View& d0, const View& d1, const View& d2) {
  auto perm = b.sorted;
  Kokkos::parallel_for(
      "granmix::soft::permute", Kokkos::RangePolicy<ExecSpace>(exec, 0, static_cast<int>(perm.extent(0))),
      KOKKOS_LAMBDA(const int k) {
        const int p = perm(k);
        d0(k) = s0(p);
        d1(k) = s1(p);
        d2(k) = s2(p);
      });
}

/// Gather one array: dst(k) = src(sorted(k)).
template <class ExecSpace, class View, class MemSpace>
void gather1(const ExecSpace& exec, const CellBins<MemSpace>& b, const View& src, const View& dst) {
  auto perm = b.sorted;
  Kokkos::parallel_for(
      "granmix::soft::permute", Kokkos::RangePolicy<ExecSpace>(exec, 0, static_cast<int>(perm.extent(0))),
      KOKKOS_LAMBDA(const int k) { dst(k) = src(perm(k)); });
}

/// After the caller has gathered every per-particle array into bin order (with gather3/gather1
/// and the permutation b.sorted): the search then treats sorted as the identity.
template <class MemSpace>
void finish_bin_order(CellBins<MemSpace>& b) {
  b.identity = true;
}

/// Visits every candidate j of particle i within the pair cutoff (f(j, r^2)), over the stencil of each
/// class grid (a plain struct, so no lambda captures `this` and CUDA sees no generic lambda).
template <class PosView, class SpeciesView, class CutView, class MemSpace>
struct StencilVisitor {
  PosView x, y, z;
  SpeciesView species;
  CutView cutoff;
  Kokkos::View<int*, MemSpace> start, sorted, rep;
  double L, invL, cell, inv_cell;
  int nc, S;  ///< S: the size classes
  bool identity;
  bool half;  ///< only candidates j > i are wanted

  /// Candidates k0 <= k < k1 of the bin-ordered index range (contiguous bins). For a half list
  /// of particles in bin order (identity), the part of the range below i is skipped.
  template <class F>
  KOKKOS_INLINE_FUNCTION void scan(const int i, const double xi, const double yi, const double zi, const double cut2,
                                   int k0, const int k1, F& f) const {
    if (half && identity && k0 <= i) k0 = i + 1;
    for (int k = k0; k < k1; ++k) {
      const int j = identity ? k : sorted(k);
      if (j == i) continue;
      const double rx = min_image(xi - x(j), L, invL), ry = min_image(yi - y(j), L, invL),
                   rz = min_image(zi - z(j), L, invL);
      const double r2 = rx * rx + ry * ry + rz * rz;
      if (r2 < cut2) f(j, r2);
    }
  }

  template <class F>
  KOKKOS_INLINE_FUNCTION void operator()(const int i, F&& f) const {
    const int si = species(i);
    const double xi = x(i), yi = y(i), zi = z(i);
    const int cx = cell_coord(xi, inv_cell, nc), cy = cell_coord(yi, inv_cell, nc), cz = cell_coord(zi, inv_cell, nc);
    for (int sb = 0; sb < S; ++sb) {
      const double cut = cutoff(si, rep(sb)), cut2 = cut * cut;
      int r = static_cast<int>(ceil(cut / cell - 1e-12));
      if (r < 1) r = 1;
      const bool all = 2 * r + 1 >= nc;  // the stencil wraps the whole box: visit each cell once
      const int n = all ? nc : 2 * r + 1;
      // Bins are x-fastest and contiguous: a stencil row (dz, dy) is one index range, or two
      // where it wraps around the box; no modulo in the loop.
      for (int a = 0; a < n; ++a) {
        int oz = all ? a : cz - r + a;
        oz = oz < 0 ? oz + nc : (oz >= nc ? oz - nc : oz);
        for (int c = 0; c < n; ++c) {
          int oy = all ? c : cy - r + c;
          oy = oy < 0 ? oy + nc : (oy >= nc ? oy - nc : oy);
          const int row = ((sb * nc + oz) * nc + oy) * nc;
          if (all) {
            scan(i, xi, yi, zi, cut2, start(row), start(row + nc), f);
            continue;
          }
          int x0 = cx - r, x1 = cx + r;  // inclusive; 2r + 1 < nc, so at most one end wraps
          if (x0 < 0) {
            scan(i, xi, yi, zi, cut2, start(row + x0 + nc), start(row + nc), f);
            x0 = 0;
          } else if (x1 >= nc) {
            scan(i, xi, yi, zi, cut2, start(row), start(row + x1 - nc + 1), f);
            x1 = nc - 1;
          }
          scan(i, xi, yi, zi, cut2, start(row + x0), start(row + x1 + 1), f);
        }
      }
    }
  }
};

/// Build the neighbour list: j is a neighbour of i (j != i) when the minimum-image distance is
/// below cutoff(species_i, species_j). `cutoff` is a (S, S) View. Grows the list as needed.
/// `half`: keep only j > i (each pair once, in the row of its smaller index).
template <class ExecSpace, class PosView, class SpeciesView, class CutView, class MemSpace>
void build_neighbor_list(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z,
                         const SpeciesView& species, const CutView& cutoff, double L, const CellBins<MemSpace>& b,
                         NeighborList<MemSpace>& list, bool half = false) {
  const int N = static_cast<int>(x.extent(0));
  const int nc = b.nc, S = b.classes;
  const double cell = b.cell, invL = 1.0 / L;
  auto start = b.bin_start;
  auto sorted = b.sorted;
  if (list.offsets.extent(0) != static_cast<std::size_t>(N + 1))
    list.offsets = Kokkos::View<int*, MemSpace>("granmix::soft::nlist_offsets", N + 1);
  auto offsets = list.offsets;

  const StencilVisitor<PosView, SpeciesView, CutView, MemSpace> visit{
      x, y, z, species, cutoff, start, sorted, b.rep, L, invL, cell, b.inv_cell, nc, S, b.identity, half};

  Kokkos::parallel_for(
      "granmix::soft::nlist_count", Kokkos::RangePolicy<ExecSpace>(exec, 0, N), KOKKOS_LAMBDA(const int i) {
        int c = 0;
        visit(i, [&](int j, double) { c += (!half || j > i) ? 1 : 0; });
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
        visit(i, [&](int j, double) {
          if (!half || j > i) nbr(at++) = j;
        });
        insertion_sort(nbr, row, at);  // a deterministic row order on every backend
      });
  exec.fence();
}

/// The half neighbour list flattened into pairs (first < second) and ordered by the pair's gap
/// r - sigma_ij at the build, in kBuckets buckets of width `width` (the last one open-ended,
/// the first one holding the overlapping pairs too); within a bucket, pairs keep the row order.
/// Every particle has moved at most `travel` since the build, so a pair's gap has shrunk by at
/// most 2 travel: only the pairs of the first buckets can be near contact, and the force pass
/// visits that prefix (active()) instead of the whole list.
/// Rows (particles) per chunk of the pair list's build: the pairs of a bucket are in chunk order,
/// so a chunk boundary splits every bucket.
constexpr int kPairRows = 64;

/// Owner blocks (host backends with several threads): block t of P holds whole chunks of
/// kPairRows rows (so the blocks' Views share no cache line): one slab of each size class (the
/// bin order is class by class, each class in cell order), i.e. the segments s = g P + t of the
/// G P segments in index order (TouchedLists::seg). Every pass of a step gives block t to work item
/// t of P, the same thread each time (a static schedule), so the data a thread writes stays in
/// its core's cache: passing a particle's lines between cores costs more than the pass itself
/// (this machine, 32 768 particles: a drift after the other thread read the positions takes 3.5x
/// as long). block_chunk: the first chunk of block t of P in an even split of N particles.
KOKKOS_INLINE_FUNCTION int block_chunk(const int t, const int N, const int P) {
  const long C = (N + kPairRows - 1) / kPairRows;
  return static_cast<int>(C * t / P);
}

/// Owner blocks that follow the threads' speeds (measured: a vCPU of this machine runs at times
/// 0.7x the other; a clustering gas has more pairs in some blocks): given the blocks' first chunks
/// `bounds` (P + 1 of them, bounds[P] = C chunks) and the seconds each block's thread spent in the
/// step passes since they were set, the new bounds give each block a share of the chunks
/// proportional to its measured rate (chunks per second), moved halfway from the old share (the
/// timings are noisy), every block at least one chunk where C >= P. Blocks without a positive
/// time keep their size.
inline std::vector<int> balance_blocks(const std::vector<int>& bounds, const std::vector<double>& seconds) {
  const int P = static_cast<int>(bounds.size()) - 1, C = bounds[P];
  std::vector<double> rate(P), size(P);
  double total = 0;
  for (int t = 0; t < P; ++t) {
    size[t] = bounds[t + 1] - bounds[t];
    if (!(seconds[t] > 0) || size[t] <= 0) return bounds;
    rate[t] = size[t] / seconds[t];
    total += rate[t];
  }
  std::vector<int> out(P + 1, 0);
  double at = 0;
  const int least = C >= P ? 1 : 0;
  for (int t = 0; t < P; ++t) {
    at += 0.5 * (size[t] + C * rate[t] / total);
    int b = static_cast<int>(at + 0.5);
    b = b < out[t] + least ? out[t] + least : b;            // at least one chunk in block t
    b = b > C - least * (P - 1 - t) ? C - least * (P - 1 - t) : b;  // and in each later one
    out[t + 1] = b;
  }
  out[P] = C;
  return out;
}

/// Ints per owner block in TouchedLists' counts: block o's own count at o kCountStride, its
/// foreign count at o kCountStride + kForeignCount (each on its own 64-byte cache line).
constexpr int kCountStride = 32;
constexpr int kForeignCount = 16;

/// Seconds on the host clock (0 in device code): the owner-block passes time their work items.
KOKKOS_INLINE_FUNCTION double host_clock() {
#if defined(GRANMIX_DEVICE_PASS)
  return 0.0;
#else
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
#endif
}

/// Host backends: start loading the cache line at `p` (for writing when Write); nothing in
/// device code. The address may lie outside any object: a prefetch cannot fault.
template <int Write = 0>
KOKKOS_FORCEINLINE_FUNCTION void prefetch_line(const void* p) {
#if defined(GRANMIX_DEVICE_PASS)
  (void)p;
#else
  __builtin_prefetch(p, Write);
#endif
}

/// prefetch_line<Write>() of element i of each of the Views (the touched passes' particles).
template <int Write = 0, class... Views>
KOKKOS_FORCEINLINE_FUNCTION void prefetch_element(const int i, const Views&... v) {
  (prefetch_line<Write>(&v(i)), ...);
}

/// Doubles between two owner blocks' timers in TouchedLists::seconds (a cache line each).
constexpr int kSecondsStride = 8;

/// The touched lists of the soft engine's step: the particles that got a force at the last step
/// (`last`) and those that get one in this step (`next`, appended by the pair pass; `flag` is zero
/// between steps). Each list is kept per owner block: block o's part of it is
/// [region(o), region(o + 1)) (as many entries as the block has particles); the particles its own thread appended fill it from the start (the own
/// count, plain adds: only that thread writes it), those another thread appended (a pair across
/// two blocks) from the end (the foreign count, atomic adds). for_each_in_block visits both.
/// `owned`: the step passes give block t to work item t (host backends); else one block
/// (blocks = 1, only the own count, atomic) covered by `last_launch` work items (devices, where
/// the host may not know the count). `shared` (owned, blocks > 1): 1 at the particles of a pair
/// across two blocks, set at each build (share_marks); only their force and flag need atomics.
template <class MemSpace>
struct TouchedLists {
  Kokkos::View<int*, MemSpace> flag, last, next, shared;
  /// owned, blocks > 1: seconds(t kSecondsStride) accumulates the time block t's work items took
  /// in the step passes (balance_blocks).
  Kokkos::View<double*, MemSpace> seconds;
  Kokkos::View<int*, MemSpace> last_count, next_count;  ///< blocks x kCountStride
  /// groups x blocks + 1 segment starts (particles; the last N): segment s belongs to block
  /// s % blocks (groups: the size classes with owner blocks, else 1).
  Kokkos::View<int*, MemSpace> seg;
  Kokkos::View<int*, MemSpace> region;  ///< blocks + 1: block o's part of a list starts at region(o)
  int blocks = 1, groups = 1;
  bool owned = false;
  int last_launch = 0;
};

/// The owner block of particle i: segment starts in `seg`, n = groups x P segments (few).
template <class IntView>
KOKKOS_INLINE_FUNCTION int owner_of(const IntView& seg, const int n, const int P, const int i) {
  int s = 0;
  while (s + 1 < n && i >= seg(s + 1)) ++s;
  return s % P;
}

/// The sum over block t's segments g P + t (G classes) of seg(g P + t + 1) - seg(g P + t): its
/// size in the units of `seg` (chunks or particles).
template <class Seg>
inline int block_size(const Seg& seg, const int P, const int G, const int t) {
  int n = 0;
  for (int g = 0; g < G; ++g) n += seg[g * P + t + 1] - seg[g * P + t];
  return n;
}

/// The touched passes' prefetch distance (list entries; see for_each_in_block).
constexpr int kTouchedAhead = 8;

/// f(i) for every particle i of block t's part of a touched list. With `ahead`, ahead(j) is
/// called first for the particle kTouchedAhead entries further on in the own part (the touched
/// particles are scattered: it prefetches their lines; the short foreign part goes without). The
/// plain form is its own loop: forwarded to the other with an empty `ahead`, the zeroing pass of
/// owned_accelerations ran 1.4x as long (kernel timer, N = 262 144, 5 rounds).
template <class IntView, class F>
KOKKOS_FORCEINLINE_FUNCTION void for_each_in_block(const IntView& list, const IntView& count, const IntView& region,
                                                   const int t, F&& f) {
  const int b = region(t), e = region(t + 1);
  for (int q = b; q < b + count(t * kCountStride); ++q) f(list(q));
  for (int q = e - count(t * kCountStride + kForeignCount); q < e; ++q) f(list(q));
}
template <class IntView, class F, class A>
KOKKOS_FORCEINLINE_FUNCTION void for_each_in_block(const IntView& list, const IntView& count, const IntView& region,
                                                   const int t, F&& f, A&& ahead) {
  const int b = region(t), e = region(t + 1), own_end = b + count(t * kCountStride);
  for (int q = b; q < own_end; ++q) {
    if (q + kTouchedAhead < own_end) ahead(list(q + kTouchedAhead));
    f(list(q));
  }
  for (int q = e - count(t * kCountStride + kForeignCount); q < e; ++q) f(list(q));
}

template <class MemSpace>
struct PairList {
  static constexpr int kBuckets = 16;
  NeighborList<MemSpace> rows;                ///< the half list (j > i), rows sorted
  Kokkos::View<int*, MemSpace> first, second; ///< pair p = (first(p), second(p)), gap order
  /// sigma_ij of pair p rounded up to a float (sigma (1 + 1e-6), above the double by more than a
  /// float's rounding): the force pass's distance test needs no species lookup with it.
  Kokkos::View<float*, MemSpace> sigma_up;
  Kokkos::View<int*, MemSpace> bucket;        ///< scratch: the bucket of each row entry (two-pass path)
  /// Single-scan path (host backends): each chunk of rows writes its pairs (j, and its row within
  /// the chunk x K + bucket) into a region of these, reserved with `cursor`; chunk_base(c) is
  /// where chunk c's region starts.
  Kokkos::View<int*, MemSpace> scan_j, scan_meta, chunk_base;
  Kokkos::View<int, MemSpace> cursor{"granmix::soft::pair_scan_cursor"};
  Kokkos::View<int, MemSpace> spilled{"granmix::soft::pair_scan_spilled"};
  Kokkos::View<int*, MemSpace> counts;        ///< scratch: per (bucket, chunk of rows) counts, then offsets
  Kokkos::View<int[kBuckets], MemSpace> ends{"granmix::soft::pair_bucket_ends"};  ///< bucket ends (device)
  typename Kokkos::View<int[kBuckets], MemSpace>::HostMirror ends_host = Kokkos::create_mirror_view(ends);
  int bucket_end[kBuckets] = {};              ///< host: pairs [0, bucket_end[b]) have build gap < (b + 1) width
  double width = 0;                           ///< bucket width (length)
  int total = 0;                              ///< pairs
  /// Owner blocks (set before a build; host backends): with blocks = P > 0 and the first chunks
  /// of their n segments, seg_chunks (n + 1, the last the chunk count; TouchedLists::seg), a build
  /// also fills split(k (n + 1) + s), the first pair of bucket k whose first particle is in
  /// segment s or later (s = n: the bucket's end). 0: not kept.
  int blocks = 0;
  std::vector<int> seg_chunks;
  Kokkos::View<int*, MemSpace> split;

  /// The number of leading pairs that contain every pair whose build gap is below `reach`
  /// (all of them for reach = inf or NaN).
  int active(double reach) const {
    if (!(reach < kBuckets * width)) return total;
    const int b = reach > 0 ? static_cast<int>(reach / width) : 0;
    return b >= kBuckets ? total : bucket_end[b];
  }
  /// The number of leading buckets that make up active(reach).
  int active_buckets(double reach) const {
    if (!(reach < kBuckets * width)) return kBuckets;
    const int b = reach > 0 ? static_cast<int>(reach / width) : 0;
    return b >= kBuckets ? kBuckets : b + 1;
  }
};

/// The value PairList::sigma_up stores for a pair of contact distance sig: above sig as a float
/// (a float rounds by at most 6e-8 relative).
KOKKOS_INLINE_FUNCTION float sigma_upper(const double sig) { return static_cast<float>(sig * (1.0 + 1e-6)); }

/// Reallocate v (contents not kept) when it holds fewer than `need` entries, to need + 20 %.
template <class View>
void grow_to(View& v, int need, const char* label) {
  if (v.extent(0) >= static_cast<std::size_t>(need)) return;
  const std::size_t cap = static_cast<std::size_t>(need) + static_cast<std::size_t>(need) / 5 + 16;
  v = View(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)), cap);
}

/// How build_pair_list finds the pairs: kAuto takes the single scan on host backends and the
/// two-pass one on devices; kTwoPass forces the latter (tests compare the two).
enum class PairListPath { kAuto, kTwoPass };

/// Bucket of a gap g (in bucket widths): 0 for overlapping pairs, K - 1 for the open-ended last.
KOKKOS_INLINE_FUNCTION int gap_bucket(const double g, const int K) {
  return g <= 0 ? 0 : (g >= K - 1 ? K - 1 : static_cast<int>(g));
}

/// Single scan over the stencils (host backends): each chunk of R rows collects its pairs
/// (j > i) with their gap buckets in a local buffer, sorts each row by j (the two-pass path's
/// order), counts them per bucket into counts(k C + c), reserves a region of pl.scan_* with one
/// atomic add on the cursor and copies them there. A chunk with more than kLocal pairs sets
/// `spilled` (the caller then takes the two-pass path); a cursor beyond the capacity of pl.scan_*
/// tells the caller to grow them and scan again. The regions' order may differ between threads;
/// the placement reads each chunk's own region, so the list does not.
template <class Visitor, class SpeciesView, class CutView, class MemSpace, int R, int K>
struct PairScan {
  static constexpr int kLocal = 2048;
  Visitor visit;
  SpeciesView species;
  CutView sigma;
  Kokkos::View<int*, MemSpace> counts, scan_j, scan_meta, chunk_base;
  Kokkos::View<int, MemSpace> cursor, spilled;
  int N, C, capacity;
  double inv_w;

  KOKKOS_INLINE_FUNCTION void operator()(const int c) const {
    int jj[kLocal], meta[kLocal], n[K];
    for (int k = 0; k < K; ++k) n[k] = 0;
    int m = 0;
    bool full = false;
    const int i1 = (c + 1) * R < N ? (c + 1) * R : N;
    for (int i = c * R; i < i1 && !full; ++i) {
      const int si = species(i), row = m;
      visit(i, [&](const int j, const double r2) {
        if (j <= i) return;
        if (m == kLocal) {
          full = true;
          return;
        }
        const int k = gap_bucket((sqrt(r2) - sigma(si, species(j))) * inv_w, K);
        // insertion by j within the row (rows hold a few pairs)
        int at = m++;
        while (at > row && jj[at - 1] > j) {
          jj[at] = jj[at - 1];
          meta[at] = meta[at - 1];
          --at;
        }
        jj[at] = j;
        meta[at] = (i - c * R) * K + k;
        ++n[k];
      });
    }
    if (full) {
      Kokkos::atomic_exchange(&spilled(), 1);
      return;
    }
    const int base = Kokkos::atomic_fetch_add(&cursor(), m);
    chunk_base(c) = base;
    for (int k = 0; k < K; ++k) counts(k * C + c) = n[k];
    if (base + m > capacity) return;  // the caller grows the buffers and scans again
    for (int e = 0; e < m; ++e) {
      scan_j(base + e) = jj[e];
      scan_meta(base + e) = meta[e];
    }
  }
};

/// Build the half list and its gap-ordered pairs: a stable counting sort by bucket over chunks of
/// rows (counts, one exclusive scan, placement), deterministic on every backend. On host
/// backends one stencil scan finds the pairs and their buckets (PairScan); on devices, or when a
/// chunk holds more pairs than PairScan's buffer, build_neighbor_list's two scans (count, fill)
/// make the half list first and the buckets come from a pass over it. Both give the same list.
/// `sigma` is the (S, S) contact distance; `width` the bucket width (skin / kBuckets).
template <class ExecSpace, class PosView, class SpeciesView, class CutView, class MemSpace>
void build_pair_list(const ExecSpace& exec, const PosView& x, const PosView& y, const PosView& z,
                     const SpeciesView& species, const CutView& cutoff, const CutView& sigma, double L,
                     const CellBins<MemSpace>& b, double width, PairList<MemSpace>& pl,
                     PairListPath path = PairListPath::kAuto) {
  constexpr int K = PairList<MemSpace>::kBuckets;
  constexpr int R = kPairRows;
  const int N = static_cast<int>(x.extent(0));
  const int C = (N + R - 1) / R;
  if (pl.counts.extent(0) != static_cast<std::size_t>(K * C + 1))
    pl.counts = Kokkos::View<int*, MemSpace>("granmix::soft::pair_bucket_counts", K * C + 1);
  pl.width = width;
  const auto counts = pl.counts;
  const double invL = 1.0 / L, inv_w = 1.0 / width;
  bool scanned = false;
  constexpr bool host = Kokkos::SpaceAccessibility<Kokkos::HostSpace, MemSpace>::accessible;
  if constexpr (host) {  // PairScan's buffer lives on the stack of a host thread
    using Visitor = StencilVisitor<PosView, SpeciesView, CutView, MemSpace>;
    const Visitor visit{x, y, z, species, cutoff, b.bin_start, b.sorted, b.rep, L, invL, b.cell, b.inv_cell, b.nc,
                        b.classes, b.identity, true};
    if (pl.chunk_base.extent(0) != static_cast<std::size_t>(C))
      pl.chunk_base = Kokkos::View<int*, MemSpace>("granmix::soft::pair_chunk_base", C);
    const bool try_scan = b.identity && path == PairListPath::kAuto;
    for (int attempt = 0; try_scan && attempt < 2 && !scanned; ++attempt) {
      PairScan<Visitor, SpeciesView, CutView, MemSpace, R, K> f{visit, species, sigma, counts, pl.scan_j, pl.scan_meta,
                                                               pl.chunk_base, pl.cursor, pl.spilled, N, C,
                                                               static_cast<int>(pl.scan_j.extent(0)), inv_w};
      Kokkos::deep_copy(exec, pl.cursor, 0);
      Kokkos::deep_copy(exec, pl.spilled, 0);
      // Dynamic schedule: a chunk of large particles costs many times one of small ones (size
      // ratio 3: the bin order puts each class in one contiguous range, so a static split gave
      // one thread the large class and the other the small one).
      Kokkos::parallel_for("granmix::soft::pair_scan",
                           Kokkos::RangePolicy<ExecSpace, Kokkos::Schedule<Kokkos::Dynamic>>(exec, 0, C), f);
      exec.fence();
      if (pl.spilled.data()[0] != 0) break;  // host memory: read directly
      const int total = pl.cursor.data()[0];
      scanned = static_cast<std::size_t>(total) <= pl.scan_j.extent(0);  // else grown, scanned again
      grow_to(pl.scan_j, total, "granmix::soft::pair_scratch");
      grow_to(pl.scan_meta, total, "granmix::soft::pair_scratch_meta");
      pl.total = total;
    }
  }
  if (!scanned) {
    build_neighbor_list(exec, x, y, z, species, cutoff, L, b, pl.rows, /*half=*/true);
    pl.total = pl.rows.total;
    grow_to(pl.bucket, pl.total, "granmix::soft::pair_bucket");
    const auto off = pl.rows.offsets;
    const auto nbr = pl.rows.neighbors;
    const auto bucket = pl.bucket;
    Kokkos::parallel_for(
        "granmix::soft::pair_bucket_count", Kokkos::RangePolicy<ExecSpace>(exec, 0, C), KOKKOS_LAMBDA(const int c) {
          int n[K];
          for (int k = 0; k < K; ++k) n[k] = 0;
          const int i1 = (c + 1) * R < N ? (c + 1) * R : N;
          for (int i = c * R; i < i1; ++i) {
            const int si = species(i);
            for (int e = off(i); e < off(i + 1); ++e) {
              const int j = nbr(e);
              const double rx = min_image(x(i) - x(j), L, invL), ry = min_image(y(i) - y(j), L, invL),
                           rz = min_image(z(i) - z(j), L, invL);
              const int k = gap_bucket((sqrt(rx * rx + ry * ry + rz * rz) - sigma(si, species(j))) * inv_w, K);
              bucket(e) = k;
              ++n[k];
            }
          }
          for (int k = 0; k < K; ++k) counts(k * C + c) = n[k];
        });
  }
  Kokkos::parallel_scan(
      "granmix::soft::pair_bucket_scan", Kokkos::RangePolicy<ExecSpace>(exec, 0, K * C + 1),
      KOKKOS_LAMBDA(const int q, int& acc, const bool final) {
        const int v = q < K * C ? counts(q) : 0;
        if (final) counts(q) = acc;
        acc += v;
      });
  grow_to(pl.first, pl.total, "granmix::soft::pair_first");
  grow_to(pl.second, pl.total, "granmix::soft::pair_second");
  grow_to(pl.sigma_up, pl.total, "granmix::soft::pair_sigma_up");
  const auto first = pl.first, second = pl.second;
  const auto sigma_up = pl.sigma_up;
  if (scanned) {
    const auto sj = pl.scan_j, sm = pl.scan_meta, cb = pl.chunk_base;
    Kokkos::parallel_for(
        "granmix::soft::pair_bucket_place", Kokkos::RangePolicy<ExecSpace>(exec, 0, C), KOKKOS_LAMBDA(const int c) {
          int at[K], m = 0;
          for (int k = 0; k < K; ++k) {
            at[k] = counts(k * C + c);
            m += counts(k * C + c + 1) - at[k];  // chunk c's pairs of bucket k
          }
          const int e0 = cb(c);
          for (int e = e0; e < e0 + m; ++e) {
            const int q = sm(e), p = at[q % K]++, i = c * R + q / K, j = sj(e);
            first(p) = i;
            second(p) = j;
            sigma_up(p) = sigma_upper(sigma(species(i), species(j)));
          }
        });
  } else {
    const auto off = pl.rows.offsets;
    const auto nbr = pl.rows.neighbors;
    const auto bucket = pl.bucket;
    Kokkos::parallel_for(
        "granmix::soft::pair_bucket_place", Kokkos::RangePolicy<ExecSpace>(exec, 0, C), KOKKOS_LAMBDA(const int c) {
          int at[K];
          for (int k = 0; k < K; ++k) at[k] = counts(k * C + c);
          const int i1 = (c + 1) * R < N ? (c + 1) * R : N;
          for (int i = c * R; i < i1; ++i)
            for (int e = off(i); e < off(i + 1); ++e) {
              const int p = at[bucket(e)]++, j = nbr(e);
              first(p) = i;
              second(p) = j;
              sigma_up(p) = sigma_upper(sigma(species(i), species(j)));
            }
        });
  }
  // Bucket ends: the offset of bucket k + 1's first chunk (K small values to the host).
  const auto ends = pl.ends;
  Kokkos::parallel_for(
      "granmix::soft::pair_bucket_ends", Kokkos::RangePolicy<ExecSpace>(exec, 0, K),
      KOKKOS_LAMBDA(const int k) { ends(k) = counts((k + 1) * C); });
  Kokkos::deep_copy(pl.ends_host, ends);  // one small copy per build, into a mirror made once
  for (int k = 0; k < K; ++k) pl.bucket_end[k] = pl.ends_host(k);
  if constexpr (host) {
    if (pl.blocks > 0) {  // the host reads the offsets directly (counts is host memory)
      const int n = static_cast<int>(pl.seg_chunks.size()) - 1;
      if (pl.split.extent(0) != static_cast<std::size_t>(K * (n + 1)))
        pl.split = Kokkos::View<int*, MemSpace>("granmix::soft::pair_block_split", K * (n + 1));
      for (int k = 0; k < K; ++k)
        for (int s = 0; s <= n; ++s) pl.split.data()[k * (n + 1) + s] = counts.data()[k * C + pl.seg_chunks[s]];
    }
  }
}

}  // namespace granmix::kernels
