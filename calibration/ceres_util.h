// Internal: pose parameter blocks for Ceres (unit quaternion w, x, y, z on QuaternionManifold, plus a
// translation), the covariance of a solution and the conditioning of its Jacobian.
#ifndef DLPPF_CALIBRATION_CERES_UTIL_H_
#define DLPPF_CALIBRATION_CERES_UTIL_H_

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "src/core/pose.h"

namespace dlppf {
namespace calib_internal {

struct PoseBlock {
  double q[4];  // w, x, y, z
  double t[3];
  explicit PoseBlock(const Pose& T = Pose::Identity());
  Pose ToPose() const;
  // Adds both blocks to the problem, the quaternion on ceres::QuaternionManifold.
  void AddTo(ceres::Problem* problem);
};

// y = R(q) x + t, templated for autodiff.
template <typename T>
void Transform(const T* q, const T* t, const T* x, T* y) {
  ceres::UnitQuaternionRotatePoint(q, x, y);
  y[0] += t[0];
  y[1] += t[1];
  y[2] += t[2];
}
// y = R(q)^T (x - t): the inverse transform.
template <typename T>
void InverseTransform(const T* q, const T* t, const T* x, T* y) {
  const T d[3] = {x[0] - t[0], x[1] - t[1], x[2] - t[2]};
  const T qi[4] = {q[0], -q[1], -q[2], -q[3]};
  ceres::UnitQuaternionRotatePoint(qi, d, y);
}

// Solves with dense QR / Levenberg-Marquardt; returns the brief report.
std::string Solve(ceres::Problem* problem, int max_iterations = 200);

// Covariance of `blocks` in their tangent spaces, scaled by the residual variance
// sigma^2 = 2 cost / (residuals - tangent dof). Returns false if Ceres finds it rank deficient.
bool TangentCovariance(ceres::Problem* problem, const std::vector<const double*>& blocks,
                       std::vector<Eigen::MatrixXd>* covariances);

// Condition number of the Jacobian at the current parameters (tangent space, columns scaled to unit
// norm so that mm and rad mix), and the residual RMS per residual component.
double JacobianCondition(ceres::Problem* problem);
double ResidualRms(ceres::Problem* problem);

// 1-sigma rotation (deg) per tangent axis of a QuaternionManifold block (its tangent is half the
// rotation vector) and 1-sigma translation (mm) from 3x3 covariances.
Eigen::Vector3d RotationSigmaDeg(const Eigen::MatrixXd& quaternion_tangent_cov);
Eigen::Vector3d TranslationSigma(const Eigen::MatrixXd& cov);

// Throws a dlppf::Error naming `what` when the condition number shows a degenerate configuration.
void CheckConditioning(double condition, double limit, const std::string& what, const std::string& degeneracy);

}  // namespace calib_internal
}  // namespace dlppf

#endif  // DLPPF_CALIBRATION_CERES_UTIL_H_
