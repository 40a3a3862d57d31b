// Rigid poses and rotation utilities.
//
// Frame naming: `T_a_b` is the pose of frame b expressed in frame a; it maps points from b into a
// (p_a = T_a_b * p_b), so T_a_c = T_a_b * T_b_c. Units: millimetres and radians.
#ifndef DLPPF_SRC_CORE_POSE_H_
#define DLPPF_SRC_CORE_POSE_H_

#include <Eigen/Core>
#include <array>
#include <Eigen/Geometry>

namespace dlppf {

using Pose = Eigen::Isometry3d;

// T_a_b from a rotation R_a_b and a translation t_a_b (mm).
Pose MakePose(const Eigen::Matrix3d& R_a_b, const Eigen::Vector3d& t_a_b);

// Angle (rad, in [0, pi]) of the relative rotation R_a^T R_b: acos((tr(R_a^T R_b) - 1) / 2), with the
// argument clamped to [-1, 1] so rounding never yields NaN.
double RotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

// Rotation vector (axis * angle, rad) of R, and back (Rodrigues).
Eigen::Vector3d RotationToAxisAngle(const Eigen::Matrix3d& R);
Eigen::Matrix3d AxisAngleToRotation(const Eigen::Vector3d& axis_angle);

// Intrinsic Z-Y'-X'' Euler angles (yaw, pitch, roll) in rad with R = Rz(yaw) Ry(pitch) Rx(roll); for
// reports only (never for arithmetic: Euler angles are singular at pitch = +-pi/2).
Eigen::Vector3d RotationToEulerZYX(const Eigen::Matrix3d& R);
Eigen::Matrix3d EulerZYXToRotation(const Eigen::Vector3d& yaw_pitch_roll);

// True if R^T R = I within `tolerance` (max abs entry) and det(R) > 0.
bool IsRotation(const Eigen::Matrix3d& R, double tolerance = 1e-6);

// The rotation closest to M in the Frobenius norm (SVD projection onto SO(3)).
Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& M);

// The 4x4 matrix of T, row-major: the 16 numbers by which the JSON files (rig.json, calibration files)
// store a pose.
std::array<double, 16> PoseToRowMajor(const Pose& T);

// The camera pose T_world_cam of an OpenCV camera (x right, y down, z forward) at `eye` looking at
// `target`; `up_world` is the direction that appears upwards in the image (the camera's -y).
Pose LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
            const Eigen::Vector3d& up_world);

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_POSE_H_
