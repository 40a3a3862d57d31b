#include "datasets/visibility.h"

#include <algorithm>
#include <cmath>

#include "src/core/error.h"

namespace dlppf {

DepthImage DepthToDistance(const DepthImage& depth, const PinholeIntrinsics& K) {
  DepthImage dist(depth.width, depth.height);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const double z = depth.at(u, v);
      if (!(z > 0)) continue;
      const double x = (u - K.cx) / K.fx * z, y = (v - K.cy) / K.fy * z;
      dist.at(u, v) = static_cast<float>(std::sqrt(x * x + y * y + z * z));
    }
  }
  return dist;
}

MaskImage EstimateVisibMask(const DepthImage& d_test, const DepthImage& d_model, double delta,
                            VisibilityMode mode) {
  if (d_test.width != d_model.width || d_test.height != d_model.height) {
    ThrowError("", "EstimateVisibMask", "test and model images differ in size");
  }
  MaskImage visib(d_test.width, d_test.height);
  for (size_t i = 0; i < d_test.data.size(); ++i) {
    const float t = d_test.data[i], m = d_model.data[i];
    bool v;
    if (mode == VisibilityMode::kBop19) v = m > 0 && (m - t <= delta || t == 0);
    else v = t > 0 && m > 0 && m - t <= delta;
    visib.data[i] = v ? 255 : 0;
  }
  return visib;
}

std::array<int, 4> MaskBbox(const MaskImage& mask, int ox, int oy) {
  int x0 = mask.width, y0 = mask.height, x1 = -1, y1 = -1;
  for (int y = 0; y < mask.height; ++y) {
    for (int x = 0; x < mask.width; ++x) {
      if (!mask.at(x, y)) continue;
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
  }
  if (x1 < 0) return {-1, -1, -1, -1};
  return {x0 + ox, y0 + oy, x1 - x0, y1 - y0};
}

PinholeIntrinsics BigCanvasIntrinsics(const PinholeIntrinsics& K) {
  PinholeIntrinsics big = K;
  big.width = 3 * K.width;
  big.height = 3 * K.height;
  big.cx = K.cx + K.width;
  big.cy = K.cy + K.height;
  return big;
}

GtInfo ComputeGtInfo(const DepthImage& depth_test, const DepthImage& depth_model_big,
                     const PinholeIntrinsics& K, double delta, MaskImage* mask_out,
                     MaskImage* mask_visib_out) {
  const int W = K.width, H = K.height;
  if (depth_test.width != W || depth_test.height != H) ThrowError("", "ComputeGtInfo", "depth_test is not W x H");
  if (depth_model_big.width != 3 * W || depth_model_big.height != 3 * H) {
    ThrowError("", "ComputeGtInfo", "depth_model_big is not 3W x 3H");
  }
  // The image-sized crop of the big render is the instance's depth in the image itself.
  DepthImage depth_gt(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) depth_gt.at(x, y) = depth_model_big.at(x + W, y + H);
  const DepthImage dist_gt = DepthToDistance(depth_gt, K);
  const DepthImage dist_test = DepthToDistance(depth_test, K);
  const MaskImage visib = EstimateVisibMask(dist_test, dist_gt, delta, VisibilityMode::kBop19);

  GtInfo info;
  MaskImage mask_big(3 * W, 3 * H);
  for (size_t i = 0; i < mask_big.data.size(); ++i) mask_big.data[i] = depth_model_big.data[i] > 0 ? 255 : 0;
  info.px_count_all = static_cast<int>(std::count_if(mask_big.data.begin(), mask_big.data.end(), [](uint8_t v) { return v; }));
  MaskImage mask(W, H);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const bool m = depth_gt.at(x, y) > 0;
      mask.at(x, y) = m ? 255 : 0;
      if (m && depth_test.at(x, y) > 0) ++info.px_count_valid;
    }
  }
  info.px_count_visib = static_cast<int>(std::count_if(visib.data.begin(), visib.data.end(), [](uint8_t v) { return v; }));
  info.visib_fract = info.px_count_all > 0 ? static_cast<double>(info.px_count_visib) / info.px_count_all : 0.0;
  if (info.px_count_visib > 0) {
    info.bbox_obj = MaskBbox(mask_big, -W, -H);
    info.bbox_visib = MaskBbox(visib);
  }
  if (mask_out) *mask_out = mask;
  if (mask_visib_out) *mask_visib_out = visib;
  return info;
}

}  // namespace dlppf
