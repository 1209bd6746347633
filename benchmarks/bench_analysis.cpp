// Analysis speed: the lowest 4 shells of 10^6 particles by exact sums (target < 50 ms on one core), and a
// whole 128^3 CIC/FFT spectrum of 10^6 particles (target < 1 s). Single-threaded (FFTW without threads).
#include <benchmark/benchmark.h>

#include <cmath>

#include "granmix/analysis/spectra.hpp"
#include "granmix/core/rng.hpp"

namespace ga = granmix::analysis;

namespace {
granmix::core::Snapshot make_gas(std::size_t N, int species) {
  granmix::core::Rng rng(2024);
  granmix::core::Snapshot s;
  s.L = std::cbrt(static_cast<double>(N) / 0.38);  // phi = 0.2 at unit diameter
  for (int i = 0; i < species; ++i) s.mass.push_back(1.0 + i);
  s.diameter.assign(s.mass.size(), 1.0);
  for (std::size_t j = 0; j < N; ++j) {
    s.x.push_back(s.L * rng.uniform());
    s.y.push_back(s.L * rng.uniform());
    s.z.push_back(s.L * rng.uniform());
    s.vx.push_back(rng.normal());
    s.vy.push_back(rng.normal());
    s.vz.push_back(rng.normal());
    s.species.push_back(static_cast<int>(j % static_cast<std::size_t>(species)));
  }
  return s;
}
}  // namespace

/// Exact p(k), n(k) at the 16 half-space vectors of shells 1..4 (no normalisation).
static void BM_ExactModesLowest4Shells(benchmark::State& state) {
  const auto s = make_gas(static_cast<std::size_t>(state.range(0)), static_cast<int>(state.range(1)));
  std::vector<ga::WaveVector> v;
  for (int n2 : ga::lowest_shells(4))
    for (const auto& w : ga::shell_vectors(n2)) v.push_back(w);
  const auto view = ga::ParticlesView::of(s);
  for (auto _ : state) benchmark::DoNotOptimize(ga::exact_modes(view, v));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ExactModesLowest4Shells)->Args({1000000, 1})->Args({1000000, 2})->Unit(benchmark::kMillisecond);

/// A full ModeRecord (validation, partial temperatures, modes, projections) of shells 1..4.
static void BM_ModeRecordLowest4Shells(benchmark::State& state) {
  const auto s = make_gas(static_cast<std::size_t>(state.range(0)), 2);
  const ga::ModeRecorder rec(4, s.L, static_cast<std::int64_t>(s.size()));
  for (auto _ : state) benchmark::DoNotOptimize(rec.record(s));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ModeRecordLowest4Shells)->Arg(1000000)->Unit(benchmark::kMillisecond);

/// Whole spectrum: CIC deposition of 4 (+ s) fields, r2c FFTs, shell sums. Plan made once, outside the loop.
static void BM_GridSpectrum(benchmark::State& state) {
  const auto s = make_gas(static_cast<std::size_t>(state.range(0)), static_cast<int>(state.range(2)));
  ga::GridSpectrum grid(static_cast<int>(state.range(1)));
  const auto view = ga::ParticlesView::of(s);
  for (auto _ : state) benchmark::DoNotOptimize(grid.compute(view));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_GridSpectrum)->Args({1000000, 128, 1})->Args({1000000, 128, 2})->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
