#include "src/pipeline/mapping.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace dlppf {

std::string MappingOptions::Check() const {
  if (!(region_scale > 0.0 && region_scale <= 4.0)) return "region_scale must be in (0, 4]";
  if (!(z_quantile >= 0.0 && z_quantile < 1.0)) return "z_quantile must be in [0, 1)";
  return "";
}

TargetLocation LocateTarget(const Image<float>& disparity, const PinholeIntrinsics& K_disparity, double baseline_mm,
                            const PinholeIntrinsics& K_image, const BoxQuery& query, const MappingOptions& options) {
  TargetLocation out;
  if (const std::string e = options.Check(); !e.empty()) {
    out.error = "mapping options: " + e;
    return out;
  }
  if (disparity.empty() || disparity.width != K_disparity.width || disparity.height != K_disparity.height) {
    out.error = "the capture has no disparity image of the size of its intrinsics";
    return out;
  }
  if (!(baseline_mm > 0.0)) {
    out.error = "the capture's stereo baseline is not positive";
    return out;
  }
  if (!(std::isfinite(query.u) && std::isfinite(query.v) && query.u >= -0.5 && query.v >= -0.5 &&
        query.u <= K_image.width - 0.5 && query.v <= K_image.height - 0.5)) {
    out.error = "the box centre lies outside the " + std::to_string(K_image.width) + "x" +
                std::to_string(K_image.height) + " image";
    return out;
  }
  if (!(std::isfinite(query.diameter_px) && query.diameter_px > 0.0)) {
    out.error = "the box diameter must be positive";
    return out;
  }
  // The box centre and radius on the disparity image, through the normalised image plane.
  const double xn = (query.u - K_image.cx) / K_image.fx, yn = (query.v - K_image.cy) / K_image.fy;
  const double ud = K_disparity.cx + xn * K_disparity.fx, vd = K_disparity.cy + yn * K_disparity.fy;
  const double r = 0.5 * options.region_scale * query.diameter_px * K_disparity.fx / K_image.fx;
  const double f = K_disparity.fx;
  std::vector<double> depths;
  const int v0 = std::max(0, static_cast<int>(std::floor(vd - r))), v1 = std::min(disparity.height - 1, static_cast<int>(std::ceil(vd + r)));
  const int u0 = std::max(0, static_cast<int>(std::floor(ud - r))), u1 = std::min(disparity.width - 1, static_cast<int>(std::ceil(ud + r)));
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      if ((u - ud) * (u - ud) + (v - vd) * (v - vd) > r * r) continue;
      ++out.region_pixels;
      const float d = disparity.at(u, v);
      if (std::isfinite(d) && d > 0.0f) depths.push_back(f * baseline_mm / d);
    }
  }
  out.valid_pixels = static_cast<int>(depths.size());
  if (depths.empty()) {
    out.error = "no valid disparity in the sampling region around (" + std::to_string(query.u) + ", " +
                std::to_string(query.v) + ")";
    return out;
  }
  const size_t k = std::min(depths.size() - 1, static_cast<size_t>(options.z_quantile * depths.size()));
  std::nth_element(depths.begin(), depths.begin() + static_cast<std::ptrdiff_t>(k), depths.end());
  out.z_min_mm = depths[k];
  // X, Y along the box centre's ray (eq. 2 with Z = Zmin): X = px Z / f.
  out.A_cam = Eigen::Vector3d(xn * out.z_min_mm, yn * out.z_min_mm, out.z_min_mm);
  const int uc = static_cast<int>(std::lround(ud)), vc = static_cast<int>(std::lround(vd));
  if (uc >= 0 && vc >= 0 && uc < disparity.width && vc < disparity.height) {
    const float d = disparity.at(uc, vc);
    if (std::isfinite(d) && d > 0.0f) {
      // Eq. 2 as printed: P = (px t / d, py t / d, f t / d).
      const double t_over_d = baseline_mm / d;
      out.B_cam = Eigen::Vector3d((ud - K_disparity.cx) * t_over_d, (vd - K_disparity.cy) * t_over_d * K_disparity.fx / K_disparity.fy,
                                  f * t_over_d);
      out.has_B = true;
    }
  }
  out.ok = true;
  return out;
}

}  // namespace dlppf
