// Pinhole camera intrinsics in OpenCV's convention (x right, y down, z forward; pixel centres at
// integer coordinates, as in BOP's cam_K).
#ifndef DLPPF_SRC_CORE_CAMERA_H_
#define DLPPF_SRC_CORE_CAMERA_H_

#include <Eigen/Core>
#include <string>

namespace dlppf {

struct PinholeIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0.0, fy = 0.0;  // focal lengths, px
  double cx = 0.0, cy = 0.0;  // principal point, px

  // Empty string if valid, else what is wrong (non-positive size or focal length, non-finite values).
  std::string Check() const;

  // 3x3 matrix K = [fx 0 cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d K() const;
  static PinholeIntrinsics FromK(const Eigen::Matrix3d& K, int width, int height);

  // Pixel (u, v) of a point p_cam (mm) with p_cam.z() > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_cam) const;
  // The point at depth z (mm, along the optical axis) seen at pixel (u, v).
  Eigen::Vector3d Backproject(double u, double v, double z) const;

  // Intrinsics of the same camera at a resolution scaled by `factor` (e.g. 0.5 for 640x480 ->
  // 320x240): pixel-centre convention preserved, c' = (c + 0.5) * factor - 0.5.
  PinholeIntrinsics Scaled(double factor) const;

  // Horizontal and vertical field of view, rad.
  double HorizontalFov() const;
  double VerticalFov() const;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_CAMERA_H_
