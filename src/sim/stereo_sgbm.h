// The higher-fidelity depth path: render the stereo camera's IR pair lit by a random-dot projector and
// match it with OpenCV's semi-global block matching (Hirschmuller, PAMI 2008; cv::StereoSGBM), as
// BlenderProc's stereo_global_matching does (../shared/reference, section 5 item 4). It reproduces stereo
// artifacts (smoothing over the matching window, edge fattening, holes where the pattern is weak)
// instead of the analytic model's per-pixel noise. The analytic ApplyStereoModel stays the default.
#ifndef DLPPF_SRC_SIM_STEREO_SGBM_H_
#define DLPPF_SRC_SIM_STEREO_SGBM_H_

#include <cstdint>
#include <string>

#include "src/core/image.h"
#include "src/core/pose.h"
#include "src/sim/render_scene.h"
#include "src/sim/sensors.h"

namespace dlppf {

struct SgbmStereoOptions {
  double dot_density = 0.3;      // fraction of projector pixels that are bright dots
  double dot_contrast = 0.75;    // dot brightness over the ambient IR level
  double ir_noise_sigma = 2.0;   // grey levels of sensor noise
  int block_size = 5;            // SGBM window
  int uniqueness_ratio = 10;
  std::string Check() const;
};

struct SgbmStereoResult {
  SensorDepth depth;
  Image<uint8_t> left_ir, right_ir;  // the rendered pair (for inspection)
};

// Renders the IR pair of `model` (left imager at T_world_cam, right imager at +baseline along its x,
// projector at the left imager's centre) and matches it. Deterministic for a given seed.
SgbmStereoResult SimulateStereoSgbm(const RenderScene& scene, const StereoDepthModel& model, const Pose& T_world_cam,
                                    uint64_t seed, const SgbmStereoOptions& options = {});

}  // namespace dlppf

#endif  // DLPPF_SRC_SIM_STEREO_SGBM_H_
