#include "src/core/depth_filter.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "src/core/error.h"

namespace dlppf {
namespace {

int PaddedToFour(int n) { return (n + 3) / 4 * 4; }

void CheckFactor(int factor) {
  if (factor < 1 || factor > 8) {
    ThrowError("", "decimation", "factor must be in [1, 8] (librealsense's filter magnitude), got " +
                                     std::to_string(factor));
  }
}

}  // namespace

DepthImage DecimateDepth(const DepthImage& depth, int factor) {
  CheckFactor(factor);
  if (factor == 1) return depth;
  const int real_w = depth.width / factor, real_h = depth.height / factor;
  DepthImage out(PaddedToFour(real_w), PaddedToFour(real_h), 1, 0.0f);
  float valid[64];
  for (int v = 0; v < real_h; ++v) {
    for (int u = 0; u < real_w; ++u) {
      int n = 0;
      double sum = 0.0;
      for (int dy = 0; dy < factor; ++dy) {
        for (int dx = 0; dx < factor; ++dx) {
          const float z = depth.at(u * factor + dx, v * factor + dy);
          if (z > 0.0f) {
            valid[n++] = z;
            sum += z;
          }
        }
      }
      if (n == 0) continue;
      if (factor <= 3) {
        // The member one below the middle for an even count, as librealsense's opt_med2..9 pick it.
        const int k = n % 2 ? n / 2 : n / 2 - 1;
        std::nth_element(valid, valid + k, valid + n);
        out.at(u, v) = valid[k];
      } else {
        out.at(u, v) = static_cast<float>(sum / n);
      }
    }
  }
  return out;
}

PinholeIntrinsics DecimatedIntrinsics(const PinholeIntrinsics& K, int factor) {
  CheckFactor(factor);
  if (factor == 1) return K;
  PinholeIntrinsics d;
  d.width = PaddedToFour(K.width / factor);
  d.height = PaddedToFour(K.height / factor);
  d.fx = K.fx / factor;
  d.fy = K.fy / factor;
  d.cx = K.cx / factor;
  d.cy = K.cy / factor;
  return d;
}

PinholeIntrinsics UndoDecimationShift(const PinholeIntrinsics& reported, int factor) {
  CheckFactor(factor);
  PinholeIntrinsics K = reported;
  K.cx -= (factor - 1) / (2.0 * factor);
  K.cy -= (factor - 1) / (2.0 * factor);
  return K;
}

DepthImage AlignDepthToColor(const DepthImage& depth, const PinholeIntrinsics& K_depth,
                             const PinholeIntrinsics& K_color) {
  if (depth.width != K_depth.width || depth.height != K_depth.height) {
    ThrowError("", "align depth to colour", "the depth image is " + std::to_string(depth.width) + "x" +
                                               std::to_string(depth.height) + ", its intrinsics say " +
                                               std::to_string(K_depth.width) + "x" + std::to_string(K_depth.height));
  }
  if (K_depth.width == K_color.width && K_depth.height == K_color.height && K_depth.fx == K_color.fx &&
      K_depth.fy == K_color.fy && K_depth.cx == K_color.cx && K_depth.cy == K_color.cy) {
    return depth;
  }
  DepthImage out(K_color.width, K_color.height, 1, 0.0f);
  // Same optical centre: a pixel maps through the normalised image plane, whatever its depth.
  const auto to_color = [&](float u, float v, int* x, int* y) {
    const float cu = static_cast<float>((u - K_depth.cx) / K_depth.fx * K_color.fx + K_color.cx);
    const float cv = static_cast<float>((v - K_depth.cy) / K_depth.fy * K_color.fy + K_color.cy);
    *x = static_cast<int>(cu + 0.5f);
    *y = static_cast<int>(cv + 0.5f);
  };
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!(z > 0.0f)) continue;
      int x0, y0, x1, y1;
      to_color(u - 0.5f, v - 0.5f, &x0, &y0);
      to_color(u + 0.5f, v + 0.5f, &x1, &y1);
      if (x0 < 0 || y0 < 0 || x1 >= K_color.width || y1 >= K_color.height) continue;
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          float& o = out.at(x, y);
          o = o > 0.0f ? std::min(o, z) : z;
        }
      }
    }
  }
  return out;
}

DepthImage SubsampleAlignedDepth(const DepthImage& aligned, int factor) {
  CheckFactor(factor);
  if (factor == 1) return aligned;
  const int pw = PaddedToFour(aligned.width / factor), ph = PaddedToFour(aligned.height / factor);
  DepthImage out(pw, ph, 1, 0.0f);
  for (int v = 0; v < ph; ++v)
    for (int u = 0; u < pw; ++u)
      if (aligned.Contains(u * factor, v * factor)) out.at(u, v) = aligned.at(u * factor, v * factor);
  return out;
}

MaskImage MaskOnDepthGrid(const MaskImage& mask, const PinholeIntrinsics& K_mask, const PinholeIntrinsics& K_depth) {
  MaskImage out(K_depth.width, K_depth.height);
  for (int v = 0; v < K_depth.height; ++v) {
    for (int u = 0; u < K_depth.width; ++u) {
      const int x = static_cast<int>(std::lround((u - K_depth.cx) / K_depth.fx * K_mask.fx + K_mask.cx));
      const int y = static_cast<int>(std::lround((v - K_depth.cy) / K_depth.fy * K_mask.fy + K_mask.cy));
      out.at(u, v) = mask.Contains(x, y) ? mask.at(x, y) : 0;
    }
  }
  return out;
}

}  // namespace dlppf
