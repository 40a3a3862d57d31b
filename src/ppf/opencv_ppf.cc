#include "src/ppf/opencv_ppf.h"

#include <chrono>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/surface_matching.hpp>
#include <opencv2/surface_matching/ppf_helpers.hpp>

#include "datasets/bop_dataset.h"
#include "src/core/error.h"
#include "src/core/mesh.h"
#include "src/core/ply.h"
#include "src/ppf/ppf.h"

namespace dlppf {
namespace fs = std::filesystem;

namespace {
// N x 6 CV_32F (x y z nx ny nz) of the finite points with finite normals.
cv::Mat ToCvCloud(const std::vector<Eigen::Vector3f>& pts, const std::vector<Eigen::Vector3f>& normals) {
  std::vector<int> keep;
  for (size_t i = 0; i < pts.size(); ++i)
    if (pts[i].allFinite() && i < normals.size() && normals[i].allFinite()) keep.push_back(static_cast<int>(i));
  cv::Mat m(static_cast<int>(keep.size()), 6, CV_32F);
  for (int r = 0; r < m.rows; ++r) {
    float* row = m.ptr<float>(r);
    const Eigen::Vector3f& p = pts[keep[r]];
    const Eigen::Vector3f n = normals[keep[r]].normalized();
    row[0] = p.x();
    row[1] = p.y();
    row[2] = p.z();
    row[3] = n.x();
    row[4] = n.y();
    row[5] = n.z();
  }
  return m;
}
}  // namespace

struct OpencvPpfEstimator::Detector {
  cv::ppf_match_3d::PPF3DDetector ppf;
  cv::Mat model;
  std::mutex mutex;  // PPF3DDetector::match keeps per-call state: one match at a time per detector
  explicit Detector(const OpencvPpfOptions& o) : ppf(o.relative_sampling_step, o.relative_distance_step, o.num_angles) {}
};

std::string OpencvPpfOptions::Check() const {
  if (!(relative_sampling_step > 0 && relative_sampling_step < 1)) return "relative_sampling_step must be in (0, 1)";
  if (!(relative_distance_step > 0 && relative_distance_step < 1)) return "relative_distance_step must be in (0, 1)";
  if (!(num_angles >= 4)) return "num_angles must be >= 4";
  if (!(relative_scene_sample_step > 0 && relative_scene_sample_step <= 1)) return "relative_scene_sample_step must be in (0, 1]";
  if (!(relative_scene_distance > 0)) return "relative_scene_distance must be positive";
  if (icp_iterations < 0 || refine_top < 1) return "icp_iterations must be >= 0 and refine_top >= 1";
  if (!(model_voxel_rel > 0 && model_voxel_rel <= 4)) return "model_voxel_rel must be in (0, 4]";
  return "";
}

OpencvPpfEstimator::OpencvPpfEstimator(std::string models_dir, OpencvPpfOptions options)
    : models_dir_(std::move(models_dir)), options_(options) {
  const std::string problem = options_.Check();
  if (!problem.empty()) ThrowError("", "OpencvPpfOptions", problem);
}

OpencvPpfEstimator::~OpencvPpfEstimator() = default;

OpencvPpfEstimator::Detector* OpencvPpfEstimator::DetectorFor(int obj_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = detectors_.find(obj_id);
  if (it == detectors_.end()) {
    TriangleMesh mesh = ReadPly((fs::path(models_dir_) / ("obj_" + Id6(obj_id) + ".ply")).string());
    if (!mesh.HasNormals()) ComputeVertexNormals(&mesh);
    auto d = std::make_unique<Detector>(options_);
    // A uniform surface sampling, as for dlppf's and PCL's models (mesh vertices are unevenly
    // spread), voxel-averaged at model_voxel_rel of the sampling step: PPF3DDetector samples it down to
    // relative_sampling_step itself, but its training slows down badly with the input size.
    const PointCloud dense = SampleSurfaceUniform(mesh, 40000, 1);
    const double diameter = ComputeDiameter(mesh.vertices);
    const PointCloud input = NormalAwareDownsample(dense, options_.model_voxel_rel * options_.relative_sampling_step * diameter,
                                                   180.0 - 1e-3);
    d->model = ToCvCloud(input.points, input.normals);
    // Without setSearchParams the clustering thresholds are 0.05 scene units and ~30 rad, i.e. no
    // clustering at all (../shared/reference/ppf-method-and-peers.md, pitfall d): set Drost's.
    d->ppf.setSearchParams(options_.cluster_translation_rel * diameter, options_.cluster_rotation_deg * M_PI / 180.0);
    d->ppf.trainModel(d->model);
    it = detectors_.emplace(obj_id, std::move(d)).first;
  }
  return it->second.get();
}

EstimateOutput OpencvPpfEstimator::Estimate(const PointCloud& scene, int obj_id) const {
  Detector* det = DetectorFor(obj_id);
  EstimateOutput out;
  if (!scene.HasNormals()) ThrowError("", "opencv-ppf", "the scene needs normals");
  const cv::Mat scene_cv = ToCvCloud(scene.points, scene.normals);
  if (scene_cv.rows < 10) return out;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<cv::ppf_match_3d::Pose3DPtr> results;
  {
    std::lock_guard<std::mutex> lock(det->mutex);
    det->ppf.match(scene_cv, results, options_.relative_scene_sample_step, options_.relative_scene_distance);
  }
  const auto t1 = std::chrono::steady_clock::now();
  if (results.size() > static_cast<size_t>(options_.refine_top)) results.resize(options_.refine_top);
  if (!results.empty() && options_.icp_iterations > 0) {
    cv::ppf_match_3d::ICP icp(options_.icp_iterations, 0.005f, 2.5f, 8);
    icp.registerModelToScene(det->model, scene_cv, results);
  }
  const auto t2 = std::chrono::steady_clock::now();
  for (const auto& r : results) {
    PoseHypothesis h;
    Eigen::Matrix4d M;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) M(i, j) = r->pose(i, j);
    h.T_cam_obj = MakePose(ProjectToRotation(M.topLeftCorner<3, 3>()), M.topRightCorner<3, 1>());
    h.votes = static_cast<double>(r->numVotes);
    h.icp_rms_mm = r->residual;
    h.score = static_cast<double>(r->numVotes);
    out.poses.push_back(h);
  }
  // After ICP the best pose is the one with the smallest residual (OpenCV's sample prints them in order).
  std::stable_sort(out.poses.begin(), out.poses.end(),
                   [](const PoseHypothesis& a, const PoseHypothesis& b) { return a.icp_rms_mm < b.icp_rms_mm; });
  out.timing.voting_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  out.timing.refinement_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  out.total_ms = out.timing.Total();
  return out;
}

}  // namespace dlppf
