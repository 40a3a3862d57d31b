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

namespace {

// The checks and the region search shared by both inputs: `z_at(u, v)` is the depth (mm) at a pixel of
// the w x h sensor image with intrinsics K, or <= 0 where there is none.
template <typename ZAt>
TargetLocation Locate(int w, int h, const PinholeIntrinsics& K, const PinholeIntrinsics& K_image, const BoxQuery& query,
                      const MappingOptions& options, ZAt z_at) {
  TargetLocation out;
  if (const std::string e = options.Check(); !e.empty()) {
    out.error = "mapping options: " + e;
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
  // The box centre and radius on the sensor image, through the normalised image plane.
  const double xn = (query.u - K_image.cx) / K_image.fx, yn = (query.v - K_image.cy) / K_image.fy;
  const double ud = K.cx + xn * K.fx, vd = K.cy + yn * K.fy;
  const double r = 0.5 * options.region_scale * query.diameter_px * K.fx / K_image.fx;
  std::vector<double> depths;
  const int v0 = std::max(0, static_cast<int>(std::floor(vd - r))), v1 = std::min(h - 1, static_cast<int>(std::ceil(vd + r)));
  const int u0 = std::max(0, static_cast<int>(std::floor(ud - r))), u1 = std::min(w - 1, static_cast<int>(std::ceil(ud + r)));
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      if ((u - ud) * (u - ud) + (v - vd) * (v - vd) > r * r) continue;
      ++out.region_pixels;
      const double z = z_at(u, v);
      if (z > 0.0) depths.push_back(z);
    }
  }
  out.valid_pixels = static_cast<int>(depths.size());
  if (depths.empty()) {
    out.error = "no valid depth in the sampling region around (" + std::to_string(query.u) + ", " +
                std::to_string(query.v) + ")";
    return out;
  }
  const size_t k = std::min(depths.size() - 1, static_cast<size_t>(options.z_quantile * depths.size()));
  std::nth_element(depths.begin(), depths.begin() + static_cast<std::ptrdiff_t>(k), depths.end());
  out.z_min_mm = depths[k];
  // X, Y along the box centre's ray (eq. 2 with Z = Zmin): X = px Z / f.
  out.A_cam = Eigen::Vector3d(xn * out.z_min_mm, yn * out.z_min_mm, out.z_min_mm);
  const int uc = static_cast<int>(std::lround(ud)), vc = static_cast<int>(std::lround(vd));
  if (uc >= 0 && vc >= 0 && uc < w && vc < h) {
    const double z = z_at(uc, vc);
    if (z > 0.0) {
      out.B_cam = Eigen::Vector3d((ud - K.cx) / K.fx * z, (vd - K.cy) / K.fy * z, z);
      out.has_B = true;
    }
  }
  out.ok = true;
  return out;
}

}  // namespace

TargetLocation LocateTarget(const Image<float>& disparity, const PinholeIntrinsics& K_disparity, double baseline_mm,
                            const PinholeIntrinsics& K_image, const BoxQuery& query, const MappingOptions& options) {
  TargetLocation out;
  if (disparity.empty() || disparity.width != K_disparity.width || disparity.height != K_disparity.height) {
    out.error = "the capture has no disparity image of the size of its intrinsics";
    return out;
  }
  if (!(baseline_mm > 0.0)) {
    out.error = "the capture's stereo baseline is not positive";
    return out;
  }
  // Eq. 2: Z = f t / d; then X = px t / d = px Z / f (and likewise Y), which Locate evaluates.
  const double ft = K_disparity.fx * baseline_mm;
  return Locate(disparity.width, disparity.height, K_disparity, K_image, query, options, [&](int u, int v) {
    const float d = disparity.at(u, v);
    return std::isfinite(d) && d > 0.0f ? ft / d : 0.0;
  });
}

TargetLocation LocateTargetInDepth(const Image<float>& depth, const PinholeIntrinsics& K_depth, const PinholeIntrinsics& K_image,
                                   const BoxQuery& query, const MappingOptions& options) {
  TargetLocation out;
  if (depth.empty() || depth.width != K_depth.width || depth.height != K_depth.height) {
    out.error = "the capture has no depth image of the size of its intrinsics";
    return out;
  }
  return Locate(depth.width, depth.height, K_depth, K_image, query, options, [&](int u, int v) {
    const float z = depth.at(u, v);
    return std::isfinite(z) && z > 0.0f ? static_cast<double>(z) : 0.0;
  });
}

}  // namespace dlppf
