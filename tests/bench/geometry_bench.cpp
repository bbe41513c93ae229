// Google Benchmark figures for container geometry: what the simulator pays per frame to find
// the tilted source cup's liquid plane, and what the estimator pays once per pour for its
// fill-height table.
#include <benchmark/benchmark.h>

#include <cmath>

#include "decant/base/resources.h"
#include "decant/geometry/container.h"

namespace {

using decant::geometry::Container;
using decant::geometry::Plane;

const Container& Builtin(const std::string& id) {
  static std::map<std::string, Container> cache;
  auto it = cache.find(id);
  if (it == cache.end()) {
    for (auto& d :
         decant::geometry::ReadContainerCatalog(decant::FindResourceDir() / "containers")) {
      if (d.id == id) it = cache.emplace(id, Container(std::move(d))).first;
    }
  }
  return it->second;
}

void BM_VolumeBelowTiltedPlane(benchmark::State& state) {
  const auto& cavity = Builtin("source_cup").cavity();
  const Eigen::Vector3d up(-std::sin(1.0), 0.0, std::cos(1.0));
  const Plane plane = cavity.SpillPlane(up);
  for (auto _ : state)
    benchmark::DoNotOptimize(cavity.VolumeBelowMl(plane));
  state.counters["triangles"] = static_cast<double>(cavity.surface().triangles.size());
}
BENCHMARK(BM_VolumeBelowTiltedPlane)->Unit(benchmark::kMicrosecond);

void BM_FillHeightTable20Bins(benchmark::State& state) {
  const auto& cavity = Builtin("tan_mug").cavity();
  std::vector<double> volumes;
  for (int i = 0; i < 20; ++i)
    volumes.push_back(std::min(cavity.capacity_ml(), 10.0 + 20.0 * i));
  for (auto _ : state)
    benchmark::DoNotOptimize(cavity.FillHeightTable(volumes));
}
BENCHMARK(BM_FillHeightTable20Bins)->Unit(benchmark::kMillisecond);

void BM_CavityFromGeneratedMugSolid(benchmark::State& state) {
  const auto& solid = Builtin("redgray_mug").solid();
  for (auto _ : state)
    benchmark::DoNotOptimize(decant::geometry::Cavity::FromSolid(solid));
  state.counters["triangles"] = static_cast<double>(solid.triangles.size());
}
BENCHMARK(BM_CavityFromGeneratedMugSolid)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
