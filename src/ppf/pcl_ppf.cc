#include "src/ppf/pcl_ppf.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <pcl/console/print.h>
#include <pcl/features/ppf.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/ppf_registration.h>

#include "datasets/bop_dataset.h"
#include "src/core/error.h"
#include "src/core/mesh.h"
#include "src/core/ply.h"

namespace dlppf {
namespace fs = std::filesystem;

namespace {
using Cloud = pcl::PointCloud<pcl::PointNormal>;

// Finite points with finite normals, voxel-grid downsampled at `leaf` (VoxelGrid averages the normals,
// so they are normalised again, as PCL's PPF example does).
Cloud::Ptr Downsampled(const std::vector<Eigen::Vector3f>& pts, const std::vector<Eigen::Vector3f>& normals, float leaf) {
  Cloud::Ptr in(new Cloud);
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!pts[i].allFinite() || i >= normals.size() || !normals[i].allFinite()) continue;
    pcl::PointNormal p;
    p.getVector3fMap() = pts[i];
    p.getNormalVector3fMap() = normals[i].normalized();
    in->push_back(p);
  }
  Cloud::Ptr out(new Cloud);
  pcl::VoxelGrid<pcl::PointNormal> grid;
  grid.setInputCloud(in);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.filter(*out);
  Cloud::Ptr kept(new Cloud);
  for (pcl::PointNormal p : *out) {
    const float n = p.getNormalVector3fMap().norm();
    if (!(n > 1e-6f)) continue;
    p.getNormalVector3fMap() /= n;
    kept->push_back(p);
  }
  return kept;
}
}  // namespace

struct PclPpfEstimator::Model {
  Cloud::Ptr cloud;
  pcl::PPFHashMapSearch::Ptr hashmap;
  double diameter = 0.0;
  std::mutex mutex;  // one registration at a time per model (PCL makes no thread-safety promise)
};

std::string PclPpfOptions::Check() const {
  if (!(sampling_rel > 0 && sampling_rel < 1)) return "sampling_rel must be in (0, 1)";
  if (!(angle_step_deg > 0 && angle_step_deg <= 90)) return "angle_step_deg must be in (0, 90]";
  if (scene_reference_sampling < 1) return "scene_reference_sampling must be >= 1";
  if (!(cluster_translation_rel > 0) || !(cluster_rotation_deg > 0)) return "clustering thresholds must be positive";
  return "";
}

PclPpfEstimator::PclPpfEstimator(std::string models_dir, PclPpfOptions options)
    : models_dir_(std::move(models_dir)), options_(options) {
  const std::string problem = options_.Check();
  if (!problem.empty()) ThrowError("", "PclPpfOptions", problem);
  // PPFRegistration reports each alignment with PCL_INFO, which goes to stdout and would mix with a
  // command's own output (CSV paths, JSON): keep PCL's warnings and errors (stderr) only.
  pcl::console::setVerbosityLevel(pcl::console::L_WARN);
}

PclPpfEstimator::~PclPpfEstimator() = default;

PclPpfEstimator::Model* PclPpfEstimator::ModelFor(int obj_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = models_.find(obj_id);
  if (it == models_.end()) {
    TriangleMesh mesh = ReadPly((fs::path(models_dir_) / ("obj_" + Id6(obj_id) + ".ply")).string());
    if (!mesh.HasNormals()) ComputeVertexNormals(&mesh);
    auto m = std::make_unique<Model>();
    m->diameter = ComputeDiameter(mesh.vertices);
    const float step = static_cast<float>(options_.sampling_rel * m->diameter);
    // A dense surface sampling first: mesh vertices are unevenly spread over the surface.
    const PointCloud dense = SampleSurfaceUniform(mesh, 40000, 1);
    m->cloud = Downsampled(dense.points, dense.normals, step);
    pcl::PointCloud<pcl::PPFSignature>::Ptr features(new pcl::PointCloud<pcl::PPFSignature>);
    pcl::PPFEstimation<pcl::PointNormal, pcl::PointNormal, pcl::PPFSignature> estimation;
    estimation.setInputCloud(m->cloud);
    estimation.setInputNormals(m->cloud);
    estimation.compute(*features);
    m->hashmap.reset(new pcl::PPFHashMapSearch(static_cast<float>(options_.angle_step_deg * M_PI / 180.0), step));
    m->hashmap->setInputFeatureCloud(features);
    it = models_.emplace(obj_id, std::move(m)).first;
  }
  return it->second.get();
}

EstimateOutput PclPpfEstimator::Estimate(const PointCloud& scene, int obj_id) const {
  if (!scene.HasNormals()) ThrowError("", "pcl-ppf", "the scene needs normals");
  Model* model = ModelFor(obj_id);
  EstimateOutput out;
  const auto t0 = std::chrono::steady_clock::now();
  const Cloud::Ptr scene_pcl = Downsampled(scene.points, scene.normals, static_cast<float>(options_.sampling_rel * model->diameter));
  if (scene_pcl->size() < 10) return out;
  const auto t1 = std::chrono::steady_clock::now();
  Eigen::Matrix4f T;
  {
    std::lock_guard<std::mutex> lock(model->mutex);
    pcl::PPFRegistration<pcl::PointNormal, pcl::PointNormal> reg;
    reg.setSceneReferencePointSamplingRate(options_.scene_reference_sampling);
    reg.setPositionClusteringThreshold(static_cast<float>(options_.cluster_translation_rel * model->diameter));
    reg.setRotationClusteringThreshold(static_cast<float>(options_.cluster_rotation_deg * M_PI / 180.0));
    reg.setSearchMethod(model->hashmap);
    reg.setInputSource(model->cloud);
    reg.setInputTarget(scene_pcl);
    Cloud aligned;
    reg.align(aligned);
    T = reg.getFinalTransformation();
  }
  const auto t2 = std::chrono::steady_clock::now();
  if (T.allFinite()) {
    PoseHypothesis h;
    const Eigen::Matrix4d M = T.cast<double>();
    h.T_cam_obj = MakePose(ProjectToRotation(M.topLeftCorner<3, 3>()), M.topRightCorner<3, 1>());
    h.score = 1.0;
    out.poses.push_back(h);
  }
  out.timing.sampling_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  out.timing.voting_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  out.total_ms = out.timing.Total();
  return out;
}

}  // namespace dlppf
