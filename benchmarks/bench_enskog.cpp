/// \file bench_enskog.cpp
/// Cost of the Enskog theory: one binary predict() (target < 20 us on one core) and a sweep of
/// 100 000 binary mixtures over the paper's parameter space and beyond (target < 3 s).
#include <benchmark/benchmark.h>

#include <cmath>

#include "granmix/theory/enskog.hpp"

namespace {

using granmix::theory::MixtureParams;
using granmix::theory::predict;

// theory.md section 6 key point.
void BM_PredictBinaryKeyPoint(benchmark::State& state) {
  const MixtureParams p = MixtureParams::binary(0.1, 4.0, 1.0, 0.2, 0.8);
  for (auto _ : state) {
    auto r = predict(p);
    benchmark::DoNotOptimize(r.L_vortex_over_sigma12);
  }
}
BENCHMARK(BM_PredictBinaryKeyPoint);

// The hard HCS point (plain Newton from equipartition fails there).
void BM_PredictBinaryHardRoot(benchmark::State& state) {
  const MixtureParams p = MixtureParams::binary(0.1, 10.0, 1.0, 0.2, 0.7);
  for (auto _ : state) {
    auto r = predict(p);
    benchmark::DoNotOptimize(r.L_vortex_over_sigma12);
  }
}
BENCHMARK(BM_PredictBinaryHardRoot);

void BM_PredictMonodisperse(benchmark::State& state) {
  const MixtureParams p = MixtureParams::monodisperse(0.2, 0.8);
  for (auto _ : state) {
    auto r = predict(p);
    benchmark::DoNotOptimize(r.L_vortex_over_sigma12);
  }
}
BENCHMARK(BM_PredictMonodisperse);

void BM_PredictTernary(benchmark::State& state) {
  MixtureParams p;
  p.mass = {4.0, 1.0, 0.5};
  p.diameter = {1.5, 1.0, 0.8};
  p.fraction = {0.2, 0.5, 0.3};
  p.alpha = Eigen::MatrixXd::Constant(3, 3, 0.8);
  p.phi = 0.2;
  for (auto _ : state) {
    auto r = predict(p);
    benchmark::DoNotOptimize(r.L_vortex_over_sigma12);
  }
}
BENCHMARK(BM_PredictTernary);

// 100 000 binary mixtures: 10 x1 x 25 mass ratios (1e-2..1e2) x 10 size ratios (0.3..3) x 8 alpha
// (0.3..0.99) x 5 phi (0.01..0.5). Parameters are built outside the timed region.
void BM_Sweep100k(benchmark::State& state) {
  std::vector<MixtureParams> params;
  params.reserve(100000);
  for (int ix = 0; ix < 10; ++ix)
    for (int im = 0; im < 25; ++im)
      for (int is = 0; is < 10; ++is)
        for (int ia = 0; ia < 8; ++ia)
          for (int ip = 0; ip < 5; ++ip)
            params.push_back(MixtureParams::binary(0.05 + 0.1 * ix, std::pow(10.0, -2.0 + 4.0 * im / 24.0),
                                                   0.3 * std::pow(10.0, is / 9.0), 0.01 + 0.1225 * ip,
                                                   0.3 + 0.69 * ia / 7.0));
  for (auto _ : state) {
    double sum = 0.0;
    for (const auto& p : params) sum += predict(p).L_vortex_over_sigma12;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(params.size()));
}
BENCHMARK(BM_Sweep100k)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
