#include "src/core/normals.h"

#include <cmath>
#include <limits>

#include "src/core/error.h"

namespace dlppf {

std::string OrganizedNormalOptions::Check() const {
  if (step < 1) return "step must be >= 1";
  if (!(max_depth_jump > 0.0f)) return "max_depth_jump must be positive";
  return "";
}

void EstimateNormalsOrganized(PointCloud* cloud, const OrganizedNormalOptions& opt) {
  const std::string err = opt.Check();
  if (!err.empty()) ThrowError("", "OrganizedNormalOptions", err);
  if (!cloud->IsOrganized()) ThrowError("", "EstimateNormalsOrganized", "cloud is not organized");
  const int w = cloud->width, h = cloud->height, s = opt.step;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cloud->normals.assign(cloud->points.size(), Eigen::Vector3f(nan, nan, nan));
  auto at = [&](int u, int v) -> const Eigen::Vector3f& { return cloud->points[static_cast<size_t>(v) * w + u]; };
  auto usable = [&](int u, int v, const Eigen::Vector3f& c) {
    if (u < 0 || v < 0 || u >= w || v >= h) return false;
    const Eigen::Vector3f& q = at(u, v);
    return q.allFinite() && std::abs(q.z() - c.z()) <= opt.max_depth_jump;
  };
  // Difference along one image axis: central if both neighbours are usable, else one-sided.
  auto diff = [&](int u, int v, int du, int dv, const Eigen::Vector3f& c, Eigen::Vector3f* d) {
    const bool plus = usable(u + du, v + dv, c), minus = usable(u - du, v - dv, c);
    if (plus && minus) *d = at(u + du, v + dv) - at(u - du, v - dv);
    else if (plus) *d = at(u + du, v + dv) - c;
    else if (minus) *d = c - at(u - du, v - dv);
    else return false;
    return true;
  };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector3f& c = at(u, v);
      if (!c.allFinite()) continue;
      Eigen::Vector3f dx, dy;
      if (!diff(u, v, s, 0, c, &dx) || !diff(u, v, 0, s, c, &dy)) continue;
      Eigen::Vector3f n = dx.cross(dy);
      const float len = n.norm();
      if (!(len > 0.0f)) continue;
      n /= len;
      if (n.dot(c) > 0.0f) n = -n;  // face the camera at the origin
      cloud->normals[static_cast<size_t>(v) * w + u] = n;
    }
  }
}

std::string KnnNormalOptions::Check() const {
  if (k < 0) return "k must be >= 0";
  if (k == 0 && !(radius > 0.0)) return "radius must be positive when k == 0";
  if (k > 0 && k < 3) return "k must be >= 3";
  return "";
}

}  // namespace dlppf
