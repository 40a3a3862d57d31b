// Turntable axis, centre and encoder offset from tool-tip touches (reference section 3.4 (ii), with
// the encoder offset in a joint fit as in (iii)).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "calibration/calibration.h"
#include "calibration/ceres_util.h"
#include "calibration/costs.h"
#include "src/core/error.h"

namespace dlppf {
using namespace calib_internal;

Eigen::Matrix3d TableAxisFrame(const Eigen::Vector3d& axis) {
  const Eigen::Vector3d a = axis.normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - a.x() * a;
  if (x.norm() < 1e-9) ThrowError("", "turntable", "the axis is parallel to the base x axis (the frame convention fails)");
  x.normalize();
  Eigen::Matrix3d B;
  B.col(0) = x;
  B.col(1) = a.cross(x);
  B.col(2) = a;
  return B;
}

namespace {
double WrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }
}  // namespace

TurntableResult CalibrateTurntable(const std::vector<TurntableTouch>& touches, const std::vector<Eigen::Vector3d>& marks) {
  if (marks.empty()) ThrowError("", "turntable", "no mark positions given");
  for (const Eigen::Vector3d& m : marks)
    if (std::hypot(m.x(), m.y()) < 1.0) ThrowError("", "turntable", "a mark lies on the axis (radius < 1 mm): its touches say nothing about the axis");
  std::set<long> readings;
  double lo = 1e9, hi = -1e9;
  for (const TurntableTouch& t : touches) {
    if (t.mark < 0 || t.mark >= static_cast<int>(marks.size())) ThrowError("", "turntable", "touch of an unknown mark " + std::to_string(t.mark));
    readings.insert(std::lround(t.reading_rad * 1e6));
    lo = std::min(lo, t.reading_rad), hi = std::max(hi, t.reading_rad);
  }
  if (readings.size() < 3) ThrowError("", "turntable", "need touches at 3 or more table angles, got " + std::to_string(readings.size()));
  if (hi - lo < 30.0 * M_PI / 180.0)
    ThrowError("", "turntable", "the table angles span less than 30 degrees: the circle (centre and axis) is ill-defined");

  // Plane through all touched points (PCA), normal up.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const TurntableTouch& t : touches) mean += t.p_base_tip;
  mean /= touches.size();
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const TurntableTouch& t : touches) C += (t.p_base_tip - mean) * (t.p_base_tip - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  Eigen::Vector3d a = eig.eigenvectors().col(0);
  if (a.z() < 0) a = -a;
  const Eigen::Matrix3d B = TableAxisFrame(a);
  // A circle per mark in the plane (Kasa: x^2 + y^2 + D x + E y + F = 0); the centre is their mean.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int circles = 0;
  for (size_t j = 0; j < marks.size(); ++j) {
    std::vector<Eigen::Vector2d> uv;
    for (const TurntableTouch& t : touches)
      if (t.mark == static_cast<int>(j)) uv.push_back((B.transpose() * (t.p_base_tip - mean)).head<2>());
    if (uv.size() < 3) continue;
    Eigen::MatrixXd M(uv.size(), 3);
    Eigen::VectorXd rhs(uv.size());
    for (size_t k = 0; k < uv.size(); ++k) {
      M.row(k) << uv[k].x(), uv[k].y(), 1.0;
      rhs(k) = -uv[k].squaredNorm();
    }
    const Eigen::Vector3d def = M.colPivHouseholderQr().solve(rhs);
    const Eigen::Vector2d c2(-def(0) / 2, -def(1) / 2);
    centre += mean + B.col(0) * c2.x() + B.col(1) * c2.y() - a * marks[j].z();
    ++circles;
  }
  if (circles == 0) ThrowError("", "turntable", "no mark was touched at 3 or more table angles");
  centre /= circles;
  // The offset: circular mean of measured angle - reading - mark angle.
  double s = 0, c = 0;
  for (const TurntableTouch& t : touches) {
    const Eigen::Vector3d d = B.transpose() * (t.p_base_tip - centre);
    const double phi = std::atan2(d.y(), d.x()) - t.reading_rad - std::atan2(marks[t.mark].y(), marks[t.mark].x());
    s += std::sin(phi), c += std::cos(phi);
  }
  double offset = std::atan2(s, c);
  TurntableResult r;
  r.linear_T_base_table = MakePose(B, centre);
  r.linear_encoder_offset_rad = offset;

  double a_p[3] = {a.x(), a.y(), a.z()}, c_p[3] = {centre.x(), centre.y(), centre.z()}, o_p[1] = {offset};
  ceres::Problem problem;
  // The touches at one reading share the disc's angle error there (the encoder's, and the turn's
  // backlash): a cluster each.
  std::map<long, size_t> cluster_of_reading;
  ResidualClusters clusters;
  for (const TurntableTouch& t : touches) {
    const auto [it, added] = cluster_of_reading.emplace(std::lround(t.reading_rad * 1e6), clusters.size());
    if (added) clusters.emplace_back();
    clusters[it->second].push_back(problem.AddResidualBlock(
        TurntableTouchCost::Create(marks[t.mark], t.reading_rad, t.p_base_tip), new ceres::HuberLoss(1.0), a_p, c_p, o_p));
  }
  problem.SetManifold(a_p, new ceres::SphereManifold<3>);
  r.stats.solver_summary = Solve(&problem);
  r.stats.condition_number = JacobianCondition(&problem);
  CheckConditioning(r.stats.condition_number, 1e6, "turntable", "the touches do not pin down the axis, centre and offset");
  r.stats.rms = ResidualRms(&problem) * std::sqrt(3.0);
  r.stats.units = "mm";
  r.stats.observations = static_cast<int>(touches.size());
  const Eigen::Vector3d a_fit = Eigen::Vector3d(a_p[0], a_p[1], a_p[2]).normalized();
  r.T_base_table = MakePose(TableAxisFrame(a_fit), Eigen::Vector3d(c_p[0], c_p[1], c_p[2]));
  r.encoder_offset_rad = WrapAngle(o_p[0]);
  // Cluster-robust by reading, of the tangent (axis 2, centre 3, offset 1), mapped to (dc, alpha,
  // beta, doffset).
  Eigen::MatrixXd cov;
  if (JointCovariance(&problem, {a_p, c_p, o_p}, clusters, &cov)) {
    Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
    M.block<3, 3>(0, 2).setIdentity();
    M.block<2, 2>(3, 0) = AxisTangentToTableAngles(a_p, r.T_base_table);
    M(5, 5) = 1.0;
    r.covariance = M * cov * M.transpose();
    SetTurntableSigmas(&r);
  }
  return r;
}

Pose TableToBase(const Pose& T_base_table, double reading, double offset) {
  return T_base_table * MakePose(Eigen::AngleAxisd(reading + offset, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                 Eigen::Vector3d::Zero());
}

Pose ChainHandCamObj(const Pose& T_base_flange, const Pose& T_flange_cam, const Pose& T_base_table, double reading,
                     double offset, const Pose& T_table_obj) {
  return (T_base_flange * T_flange_cam).inverse() * TableToBase(T_base_table, reading, offset) * T_table_obj;
}

Pose ChainTopCamObj(const Pose& T_base_cam, const Pose& T_base_table, double reading, double offset, const Pose& T_table_obj) {
  return T_base_cam.inverse() * TableToBase(T_base_table, reading, offset) * T_table_obj;
}

PoseError ComparePoses(const Pose& a, const Pose& b) {
  return {RotationAngleBetween(a.linear(), b.linear()) * 180.0 / M_PI, (a.translation() - b.translation()).norm()};
}

}  // namespace dlppf
