// Terrain queries per second: height + gradient on a 1000 x 1000 grid at seeded random
// points (target: 20 million per second). Baselines in the same run: the same queries on
// a tilted plane (no memory traffic) and on a 100 x 100 grid (fits in L1/L2), so the
// grid's cost is seen against the dispatch cost and against cache misses.
#include "stdlib/terrain.h"

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

namespace {

using hcc::stdlib::Grid;
using hcc::stdlib::Terrain;

Terrain wavy_grid(size_t n, double cell) {
  std::vector<double> z(n * n);
  for (size_t j = 0; j < n; ++j) {
    for (size_t i = 0; i < n; ++i) {
      z[j * n + i] = 0.01 * static_cast<double>((i * 7 + j * 13) % 101);
    }
  }
  return Terrain(Grid(n, n, 0.0, 0.0, cell, cell, std::move(z), "bench"));
}

// A fixed set of query points inside [0, extent]^2 from a seeded engine (raw bits).
std::vector<double> query_points(double extent, size_t count) {
  std::mt19937_64 rng(20240601);
  std::vector<double> xy(2 * count);
  for (double& v : xy) v = extent * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
  return xy;
}

constexpr size_t kPoints = 1 << 16;

// What a native's value + gradient callbacks do: two calls per point.
void run_height_then_gradient(benchmark::State& state, const Terrain& t, double extent) {
  const std::vector<double> xy = query_points(extent, kPoints);
  size_t k = 0;
  for (auto _ : state) {
    const double x = xy[2 * k], y = xy[2 * k + 1];
    double gx, gy;
    const double z = t.height(x, y);
    t.gradient(x, y, &gx, &gy);
    benchmark::DoNotOptimize(z);
    benchmark::DoNotOptimize(gx);
    benchmark::DoNotOptimize(gy);
    k = (k + 1) & (kPoints - 1);
  }
  state.counters["queries/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Height and gradient in one call (Terrain::sample).
void run_sample(benchmark::State& state, const Terrain& t, double extent) {
  const std::vector<double> xy = query_points(extent, kPoints);
  size_t k = 0;
  for (auto _ : state) {
    const auto s = t.sample(xy[2 * k], xy[2 * k + 1]);
    benchmark::DoNotOptimize(s);
    k = (k + 1) & (kPoints - 1);
  }
  state.counters["queries/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Grid1000_HeightThenGradient(benchmark::State& state) {
  static const Terrain t = wavy_grid(1000, 0.1);
  run_height_then_gradient(state, t, 99.9);
}
void BM_Grid1000_Sample(benchmark::State& state) {
  static const Terrain t = wavy_grid(1000, 0.1);
  run_sample(state, t, 99.9);
}
void BM_Grid100_Sample(benchmark::State& state) {
  static const Terrain t = wavy_grid(100, 1.0);
  run_sample(state, t, 99.0);
}
void BM_Plane_Sample(benchmark::State& state) {
  static const Terrain t = Terrain::plane(1.0, 0.1, -0.05);
  run_sample(state, t, 99.9);
}

BENCHMARK(BM_Grid1000_HeightThenGradient);
BENCHMARK(BM_Grid1000_Sample);
BENCHMARK(BM_Grid100_Sample);
BENCHMARK(BM_Plane_Sample);

}  // namespace

BENCHMARK_MAIN();
