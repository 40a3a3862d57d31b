// Benchmarks of src/core against peers measured in the same run (Google Benchmark):
//  - normals of an organized 640x480 cloud: dlppf's grid differences vs PCL's
//    IntegralImageNormalEstimation (AVERAGE_3D_GRADIENT) vs PCL's kd-tree NormalEstimation;
//  - PLY reading of a real LM-O mesh: dlppf's reader.
// Run: build/bin/core_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <cmath>

#include "src/core/camera.h"
#include "src/core/file_io.h"
#include "src/core/mesh.h"
#include "src/core/normals.h"
#include "src/core/ply.h"
#include "src/core/point_cloud.h"

namespace dlppf {
namespace {

// A 640x480 depth image of a sphere (r 80 mm at 500 mm) in front of a tilted plane: curved and flat
// surfaces and one depth edge, like a D435 view of an object on a table.
PointCloud TestCloud() {
  PinholeIntrinsics K{640, 480, 615.0, 615.0, 319.5, 239.5};
  DepthImage depth(640, 480);
  const Eigen::Vector3d c(0, 0, 500);
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3d ray = K.Backproject(u, v, 1.0).normalized();
      double z = 700.0 / (ray.z() + 0.3 * ray.y()) * ray.z();  // plane z + 0.3 y = 700
      const double b = ray.dot(c), disc = b * b - (c.squaredNorm() - 80.0 * 80.0);
      if (disc > 0) z = std::min(z, (b - std::sqrt(disc)) * ray.z());
      depth.at(u, v) = static_cast<float>(z);
    }
  }
  return DepthToPointCloud(depth, K, /*organized=*/true);
}

// Mean angle (deg) between estimated normals and the analytic ones of TestCloud's sphere and plane.
double MeanNormalErrorDeg(const PointCloud& c, const std::vector<Eigen::Vector3f>& normals) {
  const Eigen::Vector3f centre(0, 0, 500), plane_n = -Eigen::Vector3f(0, 0.3f, 1).normalized();
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3f& p = c.points[i];
    if (!p.allFinite() || !normals[i].allFinite()) continue;
    const bool on_sphere = std::abs((p - centre).norm() - 80.0f) < 0.5f;
    const Eigen::Vector3f truth = on_sphere ? Eigen::Vector3f((p - centre).normalized()) : plane_n;
    sum += std::acos(std::clamp(std::abs(truth.dot(normals[i].normalized())), 0.0f, 1.0f)) * 180.0 / M_PI;
    ++n;
  }
  return n ? sum / n : 0.0;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPcl(const PointCloud& c) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>(c.width, c.height));
  for (size_t i = 0; i < c.points.size(); ++i) {
    (*out)[i].x = c.points[i].x();
    (*out)[i].y = c.points[i].y();
    (*out)[i].z = c.points[i].z();
  }
  return out;
}

void BM_NormalsOrganized_Dlppf(benchmark::State& state) {
  const PointCloud base = TestCloud();
  for (auto _ : state) {
    PointCloud c = base;
    EstimateNormalsOrganized(&c);
    benchmark::DoNotOptimize(c.normals.data());
    state.counters["mean_err_deg"] = MeanNormalErrorDeg(c, c.normals);
  }
  state.SetItemsProcessed(state.iterations() * base.size());
}
BENCHMARK(BM_NormalsOrganized_Dlppf)->Unit(benchmark::kMillisecond);

void BM_NormalsOrganized_PclIntegralImage(benchmark::State& state) {
  const PointCloud base = TestCloud();
  const auto cloud = ToPcl(base);
  for (auto _ : state) {
    pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setNormalEstimationMethod(ne.AVERAGE_3D_GRADIENT);
    ne.setMaxDepthChangeFactor(0.02f);
    ne.setNormalSmoothingSize(5.0f);
    ne.setInputCloud(cloud);
    pcl::PointCloud<pcl::Normal> normals;
    ne.compute(normals);
    benchmark::DoNotOptimize(normals.data());
    std::vector<Eigen::Vector3f> n(normals.size());
    for (size_t i = 0; i < n.size(); ++i) n[i] = normals[i].getNormalVector3fMap();
    state.counters["mean_err_deg"] = MeanNormalErrorDeg(base, n);
  }
  state.SetItemsProcessed(state.iterations() * cloud->size());
}
BENCHMARK(BM_NormalsOrganized_PclIntegralImage)->Unit(benchmark::kMillisecond);

void BM_NormalsKnn_PclKdTree(benchmark::State& state) {
  PointCloud c = RemoveInvalidPoints(TestCloud());
  // Every 4th point (77k), as a downsampled scene cloud.
  PointCloud sub;
  for (size_t i = 0; i < c.size(); i += 4) sub.points.push_back(c.points[i]);
  KnnNormalOptions o;
  o.k = 10;
  for (auto _ : state) {
    PointCloud s = sub;
    EstimateNormalsKnn(&s, o);
    benchmark::DoNotOptimize(s.normals.data());
    state.counters["mean_err_deg"] = MeanNormalErrorDeg(s, s.normals);
  }
  state.SetItemsProcessed(state.iterations() * sub.size());
}
BENCHMARK(BM_NormalsKnn_PclKdTree)->Unit(benchmark::kMillisecond);

void BM_ReadPly_LmoDriller(benchmark::State& state) {
  const std::string path = std::string(DLPPF_SHARED_DIR) + "/data/lmo/models/obj_000008.ply";
  if (!FileExists(path)) {
    state.SkipWithError("LM-O meshes not found");
    return;
  }
  for (auto _ : state) {
    TriangleMesh m = ReadPly(path);
    benchmark::DoNotOptimize(m.vertices.data());
  }
}
BENCHMARK(BM_ReadPly_LmoDriller)->Unit(benchmark::kMillisecond);

void BM_Diameter_LmoDriller(benchmark::State& state) {
  const std::string path = std::string(DLPPF_SHARED_DIR) + "/data/lmo/models/obj_000008.ply";
  if (!FileExists(path)) {
    state.SkipWithError("LM-O meshes not found");
    return;
  }
  const TriangleMesh m = ReadPly(path);
  for (auto _ : state) benchmark::DoNotOptimize(ComputeDiameter(m.vertices));
}
BENCHMARK(BM_Diameter_LmoDriller)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace dlppf

BENCHMARK_MAIN();
