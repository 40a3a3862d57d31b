// 2D detectors behind one interface (Le et al., Section 3.1): an image in, class ids with boxes, masks
// and scores out, as BOP 2D detections. `compact` runs the ONNX export of dlppf's compact bottom-up CNN
// (tools/python/dlppf/detect) with OpenCV DNN.
#ifndef DLPPF_SRC_DETECT_DETECTOR_H_
#define DLPPF_SRC_DETECT_DETECTOR_H_

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "datasets/results.h"
#include "src/core/image.h"

namespace dlppf {

struct DetectOptions {
  // The paper's ROI preprocessing: pixels outside the work area [x, y, w, h] (image pixels) are set to
  // zero before the network sees the image. Unset: the whole image.
  std::optional<std::array<int, 4>> roi;
  double min_score = 0.3;   // instance-centre heatmap peaks below this are not detections
  int min_pixels = 3;       // at the network's output resolution
  // A foreground pixel joins the peak nearest to where its offset points, if within this distance
  // (output pixels); else no instance.
  double max_vote_px = 8.0;
  // Heatmap peaks are maxima of their (2 r + 1) x (2 r + 1) window (output pixels): one peak per object
  // even for the long ones.
  int peak_radius_px = 2;
  // A long object (the phone, the iron, the lamp) can raise two heatmap maxima. Two peaks within
  // merge_max_px (output pixels) of each other are one instance when every pixel of the segment between
  // them has their class and a heatmap value of at least merge_ridge x the lower peak: between two
  // objects the heatmap falls to the background. 0: no merging.
  double merge_ridge = 0.2;
  double merge_max_px = 40.0;
  std::string Check() const;
};

struct DetectionTiming {
  double preprocess_ms = 0, network_ms = 0, decode_ms = 0;
};

class Detector2D {
 public:
  virtual ~Detector2D() = default;
  virtual std::string Name() const = 0;
  // Detections in `rgb` (3 channels); scene_id / image_id are left 0, time is the detector's seconds.
  virtual std::vector<Detection2D> Detect(const RgbImage& rgb, const DetectOptions& options,
                                          DetectionTiming* timing = nullptr) const = 0;
};

// Loads MODEL_DIR/compact.onnx and its sidecar compact.json (format dlppf-detector-1, version 1: input
// size, normalisation, stride). A missing or corrupt model is a dlppf::Error naming the file.
std::unique_ptr<Detector2D> LoadCompactDetector(const std::string& model_dir);

// The compact network's decoder on its raw outputs over the h x w output grid: semantic logits
// (C x h x w, class 0 the background), the instance-centre heatmap (h x w) and the centre offsets
// (2 x h x w: x then y, output pixels), all row-major. Peaks -> instances (DetectOptions) -> detections in
// a W x H image (masks and boxes scaled up), best first. The Python decoder (dlppf.detect.compact.decode)
// is the same rule.
std::vector<Detection2D> DecodeCompactOutputs(const float* semantic, int classes, const float* center,
                                             const float* offset, int h, int w, int W, int H,
                                             const DetectOptions& options);

}  // namespace dlppf

#endif  // DLPPF_SRC_DETECT_DETECTOR_H_
