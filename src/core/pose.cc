#include "src/core/pose.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "src/core/error.h"

namespace dlppf {

Pose MakePose(const Eigen::Matrix3d& R_a_b, const Eigen::Vector3d& t_a_b) {
  Pose T = Pose::Identity();
  T.linear() = R_a_b;
  T.translation() = t_a_b;
  return T;
}

double RotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const double c = ((R_a.transpose() * R_b).trace() - 1.0) / 2.0;
  return std::acos(std::clamp(c, -1.0, 1.0));
}

Eigen::Vector3d RotationToAxisAngle(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(ProjectToRotation(R));
  return aa.axis() * aa.angle();
}

Eigen::Matrix3d AxisAngleToRotation(const Eigen::Vector3d& axis_angle) {
  const double angle = axis_angle.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, axis_angle / angle).toRotationMatrix();
}

Eigen::Vector3d RotationToEulerZYX(const Eigen::Matrix3d& R) {
  // R = Rz(y) Ry(p) Rx(r): R(2,0) = -sin(p), R(1,0)/R(0,0) = tan(y), R(2,1)/R(2,2) = tan(r).
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  double yaw, roll;
  if (std::abs(R(2, 0)) < 1.0 - 1e-12) {
    yaw = std::atan2(R(1, 0), R(0, 0));
    roll = std::atan2(R(2, 1), R(2, 2));
  } else {  // Gimbal lock: only yaw - roll (or yaw + roll) is defined; put it all in yaw.
    yaw = std::atan2(-R(0, 1), R(1, 1));
    roll = 0.0;
  }
  return {yaw, pitch, roll};
}

Eigen::Matrix3d EulerZYXToRotation(const Eigen::Vector3d& ypr) {
  return (Eigen::AngleAxisd(ypr[0], Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(ypr[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(ypr[2], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

bool IsRotation(const Eigen::Matrix3d& R, double tolerance) {
  if (!R.allFinite()) return false;
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return err <= tolerance && R.determinant() > 0.0;
}

Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Pose LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
            const Eigen::Vector3d& up_world) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up_world);  // image right = forward x up
  if (x.norm() < 1e-9) ThrowError("", "LookAt", "up direction is parallel to the viewing direction");
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // image down
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return MakePose(R, eye);
}

std::array<double, 16> PoseToRowMajor(const Pose& T) {
  std::array<double, 16> a;
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a[4 * r + c] = M(r, c);
  return a;
}

}  // namespace dlppf
