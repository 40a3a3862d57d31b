// Internal: the point pair feature, its quantisation and the alpha angle (shared by model and matching).
#ifndef DLPPF_SRC_PPF_PPF_COMMON_H_
#define DLPPF_SRC_PPF_PPF_COMMON_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace dlppf {
namespace ppf_internal {

// F(m1, m2) = (|d|, angle(n1, d), angle(n2, d), angle(n1, n2)) (Drost 2010, eq. 1 of the paper).
inline Eigen::Vector4f Feature(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                               const Eigen::Vector3f& n2) {
  const Eigen::Vector3f d = p2 - p1;
  const float dist = d.norm();
  if (dist <= 0.0f) return Eigen::Vector4f(0, 0, 0, 0);
  const Eigen::Vector3f dn = d / dist;
  auto angle = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    return std::acos(std::fmax(-1.0f, std::fmin(1.0f, a.dot(b))));
  };
  return Eigen::Vector4f(dist, angle(n1, dn), angle(n2, dn), angle(n1, n2));
}

// The rotation taking n to +x (the "g" frame of Drost: reference point at the origin, normal along x).
inline Eigen::Matrix3f AlignToX(const Eigen::Vector3f& n) {
  return Eigen::Quaternionf::FromTwoVectors(n, Eigen::Vector3f::UnitX()).toRotationMatrix();
}

// Angle of p2 about the x axis in the reference point's g frame: atan2(z, y) of R (p2 - p1).
inline float Alpha(const Eigen::Matrix3f& R_g, const Eigen::Vector3f& p1, const Eigen::Vector3f& p2) {
  const Eigen::Vector3f q = R_g * (p2 - p1);
  return std::atan2(q.z(), q.y());
}

}  // namespace ppf_internal
}  // namespace dlppf

#endif  // DLPPF_SRC_PPF_PPF_COMMON_H_
