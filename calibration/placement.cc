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

namespace {

// The camera of view v in the table frame at angle 0, for given hand-eye and turntable calibrations.
Pose TableCam(const PlacementView& v, const Pose& flange_cam, const Pose& base_table, double offset) {
  return TableToBase(base_table, v.reading_rad, offset).inverse() * v.T_base_flange * flange_cam;
}

// A measured point in the table frame at angle 0; it remembers its view and camera-frame point (for the
// clusters and the upstream derivative).
struct ScenePoint {
  Eigen::Vector3d s_table, p_cam;
  int view;
};

// The views' points near the nominal object (within its radius + max_distance) and above the disc's top
// face, at most 3000 per view (evenly taken), grouped by view.
std::vector<ScenePoint> PlacementScene(const std::vector<PlacementView>& views, const Pose& T_table_obj_nominal,
                                       double radius, const Pose& T_flange_cam, const Pose& T_base_table, double offset,
                                       double max_distance) {
  std::vector<ScenePoint> scene;
  for (size_t vi = 0; vi < views.size(); ++vi) {
    const PlacementView& v = views[vi];
    const Pose T_table_cam = TableCam(v, T_flange_cam, T_base_table, offset);
    std::vector<ScenePoint> pts;
    for (const Eigen::Vector3f& p : v.cloud_cam.points) {
      if (!p.allFinite()) continue;
      const Eigen::Vector3d s = T_table_cam * p.cast<double>();
      if (s.z() < 2.0 || (s - T_table_obj_nominal.translation()).norm() > radius + max_distance) continue;
      pts.push_back({s, p.cast<double>(), static_cast<int>(vi)});
    }
    const size_t cap = 3000, n = pts.size();
    for (size_t k = 0; k < std::min(n, cap); ++k) scene.push_back(pts[k * n / std::min(n, cap)]);
  }
  return scene;
}

// The derivative of the fitted placement (omega, t) by the hand-eye and turntable errors (6 + 6), by
// implicit differentiation of the normal equations at the solution: d(pose) = -(J_p^T J_p)^-1 J_p^T J_u
// d(upstream), J_u from re-evaluating the residuals (fixed correspondences) with the hand-eye and turntable
// perturbed. The scene points are grouped by view, so the clusters in view order list the residuals in
// the order of `matches` (scene point, model point).
Eigen::Matrix<double, 6, 12> PlacementUpstreamDerivative(ceres::Problem* problem, const ResidualClusters& clusters,
                                                         PoseBlock* pose, const std::vector<PlacementView>& views,
                                                         const std::vector<ScenePoint>& scene,
                                                         const std::vector<std::pair<int, int>>& matches,
                                                         const PointCloud& model, const Pose& T_flange_cam,
                                                         const Pose& T_base_table, double offset) {
  std::vector<ceres::ResidualBlockId> order;
  for (const auto& c : clusters) order.insert(order.end(), c.begin(), c.end());
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = {pose->q, pose->t};
  eo.residual_blocks = order;
  eo.apply_loss_function = false;
  ceres::CRSMatrix crs;
  problem->Evaluate(eo, nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd Jp = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row)
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) Jp(row, crs.cols[k]) = crs.values[k];
  const Pose T_obj_table_fit = pose->ToPose().inverse();
  auto residuals = [&](const Vector6d& d_he, const Vector6d& d_table) {
    Pose base_table;
    double o;
    PerturbTurntable(T_base_table, offset, d_table, &base_table, &o);
    const Pose flange_cam = PerturbPose(T_flange_cam, d_he);
    std::vector<Pose> T_table_cam;
    for (const PlacementView& v : views) T_table_cam.push_back(TableCam(v, flange_cam, base_table, o));
    Eigen::VectorXd res(matches.size());
    for (size_t row = 0; row < matches.size(); ++row) {
      const auto& m = matches[row];
      const Eigen::Vector3d x = T_obj_table_fit * (T_table_cam[scene[m.first].view] * scene[m.first].p_cam);
      res(row) = model.normals[m.second].cast<double>().dot(x - model.points[m.second].cast<double>());
    }
    return res;
  };
  Eigen::MatrixXd Ju(matches.size(), 12);
  const double h = 1e-5;
  for (int k = 0; k < 12; ++k) {
    Vector6d a = Vector6d::Zero(), b = Vector6d::Zero();
    (k < 6 ? a : b)(k % 6) = h;
    const Eigen::VectorXd plus = residuals(a, b);
    const Eigen::VectorXd minus = residuals(-a, -b);
    Ju.col(k) = (plus - minus) / (2 * h);
  }
  const Eigen::MatrixXd D_tangent = -(Jp.transpose() * Jp).ldlt().solve(Jp.transpose() * Ju);
  Vector6d to_omega;
  to_omega << 2, 2, 2, 1, 1, 1;
  return to_omega.asDiagonal() * D_tangent;
}

}  // namespace

PlacementResult CalibratePlacement(const std::vector<PlacementView>& views, const PointCloud& model,
                                   const Pose& T_table_obj_nominal, const Pose& T_flange_cam, const Pose& T_base_table,
                                   double offset, double max_distance, const Eigen::Matrix<double, 12, 12>& upstream_cov) {
  if (views.empty()) ThrowError("", "placement", "no views");
  if (!model.HasNormals() || model.size() < 10) ThrowError("", "placement", "the model needs 10 or more points with normals");
  if (!(max_distance > 0)) ThrowError("", "placement", "max_distance_mm must be positive");
  double radius = 0;
  for (const Eigen::Vector3f& p : model.points) radius = std::max(radius, static_cast<double>(p.norm()));
  const std::vector<ScenePoint> scene =
      PlacementScene(views, T_table_obj_nominal, radius, T_flange_cam, T_base_table, offset, max_distance);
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
    ResidualClusters clusters(views.size());
    std::vector<std::pair<int, int>> matches;  // (scene point, model point)
    for (size_t i = 0; i < scene.size(); ++i) {
      const Neighbour nb = tree.NearestWithin((T_obj_table * scene[i].s_table).cast<float>(), static_cast<float>(d));
      if (nb.index < 0) continue;
      clusters[scene[i].view].push_back(problem.AddResidualBlock(
          PlacementPointToPlaneCost::Create(scene[i].s_table, model.points[nb.index].cast<double>(),
                                            model.normals[nb.index].cast<double>()),
          new ceres::HuberLoss(1.0), pose.q, pose.t));
      matches.push_back({static_cast<int>(i), nb.index});
    }
    const int n = static_cast<int>(matches.size());
    if (n < 6) ThrowError("", "placement", "the views do not overlap the model near the nominal placement");
    r.stats.solver_summary = Solve(&problem, 25);
    if (round < rounds - 1) continue;
    r.stats.condition_number = JacobianCondition(&problem);
    CheckConditioning(r.stats.condition_number, 1e7, "placement", "the visible surface does not pin down the pose");
    r.stats.rms = ResidualRms(&problem);
    r.stats.observations = n;
    // The clouds' part: cluster-robust by view (a view's points share its flange pose error, and the
    // D435's depth error is correlated across a frame), so thousands of points per view do not count
    // as thousands of independent measurements.
    std::vector<ResidualClusters::value_type> used;
    for (auto& c : clusters)
      if (!c.empty()) used.push_back(c);
    Eigen::MatrixXd cov;
    if (JointCovariance(&problem, {pose.q, pose.t}, used, &cov)) r.covariance_measurement = PoseCovarianceFromTangent(cov);
    r.d_upstream = PlacementUpstreamDerivative(&problem, clusters, &pose, views, scene, matches, model, T_flange_cam,
                                               T_base_table, offset);
    r.covariance = r.covariance_measurement + r.d_upstream * upstream_cov * r.d_upstream.transpose();
    r.sigma_rotation_deg = SigmaRotationDeg(r.covariance);
    r.sigma_translation_mm = SigmaTranslationMm(r.covariance);
  }
  r.stats.units = "mm (point to plane)";
  r.T_table_obj = pose.ToPose();
  return r;
}

}  // namespace dlppf
