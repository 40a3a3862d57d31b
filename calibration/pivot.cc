// TCP pivot calibration (reference section 3.3; IGSIO's vtkIGSIOPivotCalibrationAlgo).
#include <Eigen/Dense>

#include "calibration/calibration.h"
#include "calibration/ceres_util.h"
#include "calibration/costs.h"
#include "src/core/error.h"

namespace dlppf {
using namespace calib_internal;

PivotResult CalibratePivot(const std::vector<Pose>& poses) {
  if (poses.size() < 3) ThrowError("", "pivot", "need at least 3 flange poses, got " + std::to_string(poses.size()));
  // Linear least squares: [R_i  -I] [t; c] = -p_i.
  const int n = static_cast<int>(poses.size());
  Eigen::MatrixXd A(3 * n, 6);
  Eigen::VectorXd b(3 * n);
  for (int i = 0; i < n; ++i) {
    A.block<3, 3>(3 * i, 0) = poses[i].linear();
    A.block<3, 3>(3 * i, 3) = -Eigen::Matrix3d::Identity();
    b.segment<3>(3 * i) = -poses[i].translation();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  CheckConditioning(s(0) / std::max(1e-300, s(5)), 1e4, "pivot",
                    "the flange rotations are (nearly) about one axis, so the tip offset along it is unobservable; "
                    "tilt the tool about at least two axes");
  const Eigen::VectorXd x = svd.solve(b);
  PivotResult r;
  r.linear_t_flange_tip = x.head<3>();
  double t[3] = {x(0), x(1), x(2)}, c[3] = {x(3), x(4), x(5)};
  ceres::Problem problem;
  for (const Pose& T : poses) {
    problem.AddResidualBlock(PivotCost::Create(T), new ceres::HuberLoss(1.0), t, c);
  }
  r.stats.solver_summary = Solve(&problem);
  r.stats.condition_number = JacobianCondition(&problem);
  r.stats.rms = ResidualRms(&problem) * std::sqrt(3.0);  // per pose: |R t + p - c|
  r.stats.units = "mm";
  r.stats.observations = n;
  r.t_flange_tip = Eigen::Vector3d(t[0], t[1], t[2]);
  r.p_base_pivot = Eigen::Vector3d(c[0], c[1], c[2]);
  // Every pose is its own measurement (the robot's repeatability and the tip's seat are drawn anew per
  // pose): the classical covariance.
  Eigen::MatrixXd cov;
  if (JointCovariance(&problem, {t, c}, {}, &cov)) {
    r.covariance_tip = cov.topLeftCorner<3, 3>();
    r.sigma_tip_mm = cov.diagonal().head<3>().cwiseMax(0.0).cwiseSqrt();
    r.sigma_pivot_mm = cov.diagonal().tail<3>().cwiseMax(0.0).cwiseSqrt();
  }
  return r;
}

}  // namespace dlppf
