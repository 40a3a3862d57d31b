#include "src/core/camera.h"

#include <cmath>
#include <sstream>

namespace dlppf {

std::string PinholeIntrinsics::Check() const {
  std::ostringstream err;
  if (width <= 0 || height <= 0) err << "image size must be positive, got " << width << "x" << height;
  else if (!(std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy)))
    err << "intrinsics must be finite";
  else if (!(fx > 0.0 && fy > 0.0)) err << "focal lengths must be positive, got fx=" << fx << " fy=" << fy;
  return err.str();
}

Eigen::Matrix3d PinholeIntrinsics::K() const {
  Eigen::Matrix3d K;
  K << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return K;
}

PinholeIntrinsics PinholeIntrinsics::FromK(const Eigen::Matrix3d& K, int width, int height) {
  PinholeIntrinsics in;
  in.width = width;
  in.height = height;
  in.fx = K(0, 0);
  in.fy = K(1, 1);
  in.cx = K(0, 2);
  in.cy = K(1, 2);
  return in;
}

Eigen::Vector2d PinholeIntrinsics::Project(const Eigen::Vector3d& p) const {
  return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
}

Eigen::Vector3d PinholeIntrinsics::Backproject(double u, double v, double z) const {
  return {(u - cx) / fx * z, (v - cy) / fy * z, z};
}

PinholeIntrinsics PinholeIntrinsics::Scaled(double factor) const {
  PinholeIntrinsics s;
  s.width = static_cast<int>(std::lround(width * factor));
  s.height = static_cast<int>(std::lround(height * factor));
  s.fx = fx * factor;
  s.fy = fy * factor;
  s.cx = (cx + 0.5) * factor - 0.5;
  s.cy = (cy + 0.5) * factor - 0.5;
  return s;
}

double PinholeIntrinsics::HorizontalFov() const {
  return std::atan((cx + 0.5) / fx) + std::atan((width - cx - 0.5) / fx);
}

double PinholeIntrinsics::VerticalFov() const {
  return std::atan((cy + 0.5) / fy) + std::atan((height - cy - 0.5) / fy);
}

}  // namespace dlppf
