// PPF benchmarks (Google Benchmark): model building per catalogue object, and matching a noise-free
// sampled cloud of it (the voting, clustering and ICP of one target).
// Run: build/bin/ppf_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "datasets/objects/catalogue.h"
#include "src/ppf/ppf.h"

namespace dlppf {
namespace {

const ObjectModel& Object(int id) {
  static std::map<int, std::unique_ptr<ObjectModel>> cache;
  auto& o = cache[id];
  if (!o) o = std::make_unique<ObjectModel>(BuildCatalogueObject(id, 3.0));
  return *o;
}

void BM_PpfBuildModel(benchmark::State& state) {
  const ObjectModel& obj = Object(static_cast<int>(state.range(0)));
  size_t points = 0;
  for (auto _ : state) {
    const PpfModel m = BuildPpfModel(obj.mesh);
    points = m.points.size();
    benchmark::DoNotOptimize(m.entries.data());
  }
  state.SetLabel(obj.entry.name);
  state.counters["model_points"] = static_cast<double>(points);
}
BENCHMARK(BM_PpfBuildModel)->DenseRange(1, 9)->Unit(benchmark::kMillisecond);

void BM_PpfMatchSampledCloud(benchmark::State& state) {
  const ObjectModel& obj = Object(static_cast<int>(state.range(0)));
  const PpfModel model = BuildPpfModel(obj.mesh);
  const Pose T = MakePose(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(), {0, 0, 400});
  const PointCloud scene = TransformPointCloud(SampleSurfaceUniform(obj.mesh, 20000, 7), T);
  double votes = 0;
  for (auto _ : state) {
    const PpfResult r = MatchPpf(model, scene);
    votes = static_cast<double>(r.votes);
    benchmark::DoNotOptimize(r.poses.data());
  }
  state.SetLabel(obj.entry.name);
  state.counters["votes"] = votes;
}
BENCHMARK(BM_PpfMatchSampledCloud)->DenseRange(1, 9)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace dlppf

BENCHMARK_MAIN();
