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
  double max_vote_px = 5.0;
  // Heatmap peaks are maxima of their (2 r + 1) x (2 r + 1) window (output pixels): one peak per object
  // even for the long ones.
  int peak_radius_px = 2;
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

}  // namespace dlppf

#endif  // DLPPF_SRC_DETECT_DETECTOR_H_
