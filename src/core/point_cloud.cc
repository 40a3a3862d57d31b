#include "src/core/point_cloud.h"

#include <cmath>
#include <limits>

namespace dlppf {

PointCloud DepthToPointCloud(const DepthImage& depth, const PinholeIntrinsics& K, bool organized) {
  PointCloud cloud;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (organized) {
    cloud.width = depth.width;
    cloud.height = depth.height;
    cloud.points.assign(static_cast<size_t>(depth.width) * depth.height,
                        Eigen::Vector3f(nan, nan, nan));
  }
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!(z > 0.0f) || !std::isfinite(z)) continue;
      const Eigen::Vector3f p = K.Backproject(u, v, z).cast<float>();
      if (organized) {
        cloud.points[static_cast<size_t>(v) * depth.width + u] = p;
      } else {
        cloud.points.push_back(p);
      }
    }
  }
  return cloud;
}

DepthImage PointCloudToDepth(const PointCloud& cloud, const PinholeIntrinsics& K) {
  DepthImage depth(K.width, K.height, 1, 0.0f);
  for (const Eigen::Vector3f& p : cloud.points) {
    if (!p.allFinite() || p.z() <= 0.0f) continue;
    const Eigen::Vector2d uv = K.Project(p.cast<double>());
    const int u = static_cast<int>(std::lround(uv.x()));
    const int v = static_cast<int>(std::lround(uv.y()));
    if (!depth.Contains(u, v)) continue;
    float& d = depth.at(u, v);
    if (d == 0.0f || p.z() < d) d = p.z();
  }
  return depth;
}

PointCloud TransformPointCloud(const PointCloud& cloud, const Pose& T_a_b) {
  PointCloud out = cloud;
  const Eigen::Matrix3f R = T_a_b.linear().cast<float>();
  const Eigen::Vector3f t = T_a_b.translation().cast<float>();
  for (Eigen::Vector3f& p : out.points) p = R * p + t;
  for (Eigen::Vector3f& n : out.normals) n = R * n;
  return out;
}

PointCloud RemoveInvalidPoints(const PointCloud& cloud) {
  PointCloud out;
  const bool has_n = cloud.HasNormals();
  const bool has_c = cloud.colors.size() == cloud.points.size() && !cloud.colors.empty();
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    if (!cloud.points[i].allFinite()) continue;
    out.points.push_back(cloud.points[i]);
    if (has_n) out.normals.push_back(cloud.normals[i]);
    if (has_c) out.colors.push_back(cloud.colors[i]);
  }
  return out;
}

}  // namespace dlppf
