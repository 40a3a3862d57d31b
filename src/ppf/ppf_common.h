// Internal: the point pair feature, its quantisation and the alpha angle (shared by model and matching).
#ifndef DLPPF_SRC_PPF_PPF_COMMON_H_
#define DLPPF_SRC_PPF_PPF_COMMON_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace dlppf {
namespace ppf_internal {

// acos to within 7e-5 rad (Abramowitz and Stegun 4.4.45), 3-4x faster than std::acos: the features
// are quantised in 12-degree bins, and three acos per pair are a large part of the voting time.
inline float FastAcos(float x) {
  const float ax = std::fmin(1.0f, std::fabs(x));
  const float r = std::sqrt(1.0f - ax) * (1.5707288f + ax * (-0.2121144f + ax * (0.0742610f - 0.0187293f * ax)));
  return x >= 0 ? r : static_cast<float>(M_PI) - r;
}

// F(m1, m2) = (|d|, angle(n1, d), angle(n2, d), angle(n1, n2)) (Drost 2010, eq. 1 of the paper).
inline Eigen::Vector4f Feature(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                               const Eigen::Vector3f& n2) {
  const Eigen::Vector3f d = p2 - p1;
  const float dist = d.norm();
  if (dist <= 0.0f) return Eigen::Vector4f(0, 0, 0, 0);
  const Eigen::Vector3f dn = d / dist;
  auto angle = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return FastAcos(a.dot(b)); };
  return Eigen::Vector4f(dist, angle(n1, dn), angle(n2, dn), angle(n1, n2));
}

// Pairs left out of the model and skipped in the scene: short nearly coplanar pairs (normals within
// `max_angle` and shorter than `short_distance`; Hinterstoisser 2016, Misc3D), and pairs of points on one
// plane at any distance (both normals perpendicular to d within `max_angle`, normals within `max_angle`).
// Both carry little shape information and crowd the hash table: on the support plane, the table top and
// the flat faces of the objects they are the bulk of all pairs (PpfModelOptions).
inline bool IsFilteredPair(const Eigen::Vector4f& f, float short_distance, float max_angle, bool coplanar) {
  if (f[3] >= max_angle) return false;
  if (f[0] < short_distance) return true;
  constexpr float kHalfPi = static_cast<float>(M_PI / 2);
  return coplanar && std::fabs(f[1] - kHalfPi) < max_angle && std::fabs(f[2] - kHalfPi) < max_angle;
}

// The rotation taking n to +x (the "g" frame of Drost: reference point at the origin, normal along x).
// FromTwoVectors' quaternion is normalised again: in float, for n close to -x (1 + cos small but above
// Eigen's 1e-5 switch to its SVD branch) w = sqrt(2 (1 + cos)) / 2 loses most of its digits and the
// quaternion is off unit length (R^T R off I by up to 0.036 in PpfTest.AlignToXIsARotationForEveryNormal);
// the candidate poses built from it were not rotations (a glue bottle's far view: 2e-3), and every
// reader of rigid transforms refused them.
inline Eigen::Matrix3f AlignToX(const Eigen::Vector3f& n) {
  return Eigen::Quaternionf::FromTwoVectors(n, Eigen::Vector3f::UnitX()).normalized().toRotationMatrix();
}

// Angle of p2 about the x axis in the reference point's g frame: atan2(z, y) of R (p2 - p1).
inline float Alpha(const Eigen::Matrix3f& R_g, const Eigen::Vector3f& p1, const Eigen::Vector3f& p2) {
  const Eigen::Vector3f q = R_g * (p2 - p1);
  return std::atan2(q.z(), q.y());
}

}  // namespace ppf_internal
}  // namespace dlppf

#endif  // DLPPF_SRC_PPF_PPF_COMMON_H_
