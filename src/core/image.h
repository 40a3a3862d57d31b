// Plain row-major images (no OpenCV in public headers). Depth is float millimetres along the optical
// axis (Z), 0 where there is no measurement.
#ifndef DLPPF_SRC_CORE_IMAGE_H_
#define DLPPF_SRC_CORE_IMAGE_H_

#include <cstdint>
#include <vector>

namespace dlppf {

template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> data;  // row-major, channels interleaved

  Image() = default;
  Image(int w, int h, int c = 1, T fill = T()) : width(w), height(h), channels(c),
        data(static_cast<size_t>(w) * h * c, fill) {}

  bool empty() const { return data.empty(); }
  T& at(int x, int y, int c = 0) { return data[(static_cast<size_t>(y) * width + x) * channels + c]; }
  const T& at(int x, int y, int c = 0) const {
    return data[(static_cast<size_t>(y) * width + x) * channels + c];
  }
  bool Contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
};

using DepthImage = Image<float>;    // Z in mm, 0 = invalid
using MaskImage = Image<uint8_t>;   // 0 = background, non-zero = foreground
using RgbImage = Image<uint8_t>;    // 3 channels, R G B
using LabelImage = Image<int32_t>;  // per-pixel instance id, -1 = none

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_IMAGE_H_
