// The object's placement on the turntable from eye-in-hand clouds at several table angles: one pose
// T_table_obj aligned to every view at once (point-to-plane, alternating correspondences and Ceres).
#include <cmath>

#include "calibration/calibration.h"
#include "calibration/ceres_util.h"
#include "calibration/costs.h"
#include "src/core/error.h"
#include "src/core/kdtree.h"

namespace dlppf {
using namespace calib_internal;

PlacementResult CalibratePlacement(const std::vector<PlacementView>& views, const PointCloud& model,
                                   const Pose& T_table_obj_nominal, const Pose& T_flange_cam, const Pose& T_base_table,
                                   double offset, double max_distance) {
  if (views.empty()) ThrowError("", "placement", "no views");
  if (!model.HasNormals() || model.size() < 10) ThrowError("", "placement", "the model needs 10 or more points with normals");
  if (!(max_distance > 0)) ThrowError("", "placement", "max_distance_mm must be positive");
  double radius = 0;
  for (const Eigen::Vector3f& p : model.points) radius = std::max(radius, static_cast<double>(p.norm()));
  // Scene points in the table frame at angle 0, near the nominal object and above the disc's top face.
  std::vector<Eigen::Vector3d> scene;
  for (const PlacementView& v : views) {
    const Pose T_table_cam = TableToBase(T_base_table, v.reading_rad, offset).inverse() * v.T_base_flange * T_flange_cam;
    std::vector<Eigen::Vector3d> pts;
    for (const Eigen::Vector3f& p : v.cloud_cam.points) {
      if (!p.allFinite()) continue;
      const Eigen::Vector3d s = T_table_cam * p.cast<double>();
      if (s.z() < 2.0 || (s - T_table_obj_nominal.translation()).norm() > radius + max_distance) continue;
      pts.push_back(s);
    }
    const size_t cap = 3000, n = pts.size();
    for (size_t k = 0; k < std::min(n, cap); ++k) scene.push_back(pts[k * n / std::min(n, cap)]);
  }
  if (scene.size() < 50) ThrowError("", "placement", "fewer than 50 measured points near the nominal placement");
  const KdTree3 tree(model.points);
  PoseBlock pose(T_table_obj_nominal);
  PlacementResult r;
  const int rounds = 10;
  for (int round = 0; round < rounds; ++round) {
    const double d = std::max(2.0, max_distance * (1.0 - static_cast<double>(round) / (rounds - 1)));
    const Pose T_obj_table = pose.ToPose().inverse();
    ceres::Problem problem;
    pose.AddTo(&problem);
    int n = 0;
    for (const Eigen::Vector3d& s : scene) {
      const Neighbour nb = tree.NearestWithin((T_obj_table * s).cast<float>(), static_cast<float>(d));
      if (nb.index < 0) continue;
      problem.AddResidualBlock(PlacementPointToPlaneCost::Create(s, model.points[nb.index].cast<double>(),
                                                                 model.normals[nb.index].cast<double>()),
                               new ceres::HuberLoss(1.0), pose.q, pose.t);
      ++n;
    }
    if (n < 6) ThrowError("", "placement", "the views do not overlap the model near the nominal placement");
    r.stats.solver_summary = Solve(&problem, 25);
    if (round == rounds - 1) {
      r.stats.condition_number = JacobianCondition(&problem);
      CheckConditioning(r.stats.condition_number, 1e7, "placement", "the visible surface does not pin down the pose");
      r.stats.rms = ResidualRms(&problem);
      r.stats.observations = n;
      std::vector<Eigen::MatrixXd> cov;
      if (TangentCovariance(&problem, {pose.q, pose.t}, &cov)) {
        r.sigma_rotation_deg = RotationSigmaDeg(cov[0]);
        r.sigma_translation_mm = TranslationSigma(cov[1]);
      }
    }
  }
  r.stats.units = "mm (point to plane)";
  r.T_table_obj = pose.ToPose();
  return r;
}

}  // namespace dlppf
