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
struct TurntableResult;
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

// Residual blocks grouped by what their errors share: every corner (or point) of one view carries that
// view's robot pose error and the camera's error for that frame, so they are correlated within a
// view and independent across views.
using ResidualClusters = std::vector<std::vector<ceres::ResidualBlockId>>;

// Joint covariance of `blocks` (their tangent spaces, in the order given; every other free block is
// marginalised) from the Jacobian J and the residuals r at the solution, as the solver sees them (loss
// applied). With no clusters: the classical (J^T J)^-1 s^2, s^2 = 2 cost / (m - dof), right when
// every residual's error is independent. With clusters: the cluster jackknife (CR3: leave each cluster
// out, linearised; Cameron & Miller, "A Practitioner's Guide to Cluster-Robust Inference", 2015), right
// when errors are correlated within a cluster: the classical one then counts each view's shared error
// once per corner and is too small by about the square root of the corners per view. Where leaving a
// cluster out leaves a parameter undetermined (or there is one cluster), the classical one is returned.
// Returns false when J^T J is rank deficient.
bool JointCovariance(ceres::Problem* problem, const std::vector<const double*>& blocks,
                     const ResidualClusters& clusters, Eigen::MatrixXd* covariance);

// The 6 x 6 covariance of a pose in (omega, dt) (calibration.h's convention) from the joint tangent
// covariance of its (q, t) blocks: ceres::QuaternionManifold's tangent is half the rotation vector,
// applied on the left (q' = Exp(delta) q), so omega = 2 delta.
Eigen::Matrix<double, 6, 6> PoseCovarianceFromTangent(const Eigen::MatrixXd& qt);

// Condition number of the Jacobian at the current parameters (tangent space, columns scaled to unit
// norm so that mm and rad mix), and the residual RMS per residual component.
double JacobianCondition(ceres::Problem* problem);
double ResidualRms(ceres::Problem* problem);

// The map from a SphereManifold<3> axis block's tangent at `axis` to the turntable's (alpha, beta): the
// axis's turn about the table frame's x and y axes (calibration.h's convention).
Eigen::Matrix2d AxisTangentToTableAngles(const double* axis, const Pose& T_base_table);

// sigma_centre_mm, sigma_axis_rad and sigma_offset_rad from r->covariance.
void SetTurntableSigmas(TurntableResult* r);

// Throws a dlppf::Error naming `what` when the condition number shows a degenerate configuration.
void CheckConditioning(double condition, double limit, const std::string& what, const std::string& degeneracy);

}  // namespace calib_internal
}  // namespace dlppf

#endif  // DLPPF_CALIBRATION_CERES_UTIL_H_
