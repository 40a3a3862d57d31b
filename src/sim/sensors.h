// Depth and colour sensor models of the paper's rig, each from its published numbers
// (../shared/reference/bop-format-metrics-calibration-sensors.md, section 4).
//
// Both depth sensors are stereo cameras: depth is computed in the left imager's frame and the second
// imager sits at +baseline along the camera's x axis. The analytic model (section 5.1 of the reference)
// works in the disparity domain: d = f B / Z, d' = d + N(0, sigma_d), quantised, Z' = f B / d', which gives
// the datasheets' RMS law sigma_Z = Z^2 sigma_d / (f B) exactly; plus the invalid pixels of real stereo:
// below min-Z (largest disparity searched) and beyond max range, the band on the left image edge and the
// shadows left of depth edges that the second imager cannot see, grazing surfaces, dropouts and flying
// pixels at depth discontinuities.
#ifndef DLPPF_SRC_SIM_SENSORS_H_
#define DLPPF_SRC_SIM_SENSORS_H_

#include <cstdint>
#include <string>

#include "src/core/camera.h"
#include "src/core/depth_filter.h"
#include "src/core/image.h"
#include "src/core/point_cloud.h"
#include "src/core/pose.h"
#include "src/sim/render_scene.h"
#include "src/sim/renderer.h"
#include "src/sim/sensor_modes.h"

namespace dlppf {

struct StereoDepthModel {
  std::string name;
  PinholeIntrinsics intrinsics;     // of the measured depth (the left imager in the mode the sensor runs)
  // The SDK's decimation filter applied to every frame (librealsense's filter magnitude; 1: none): the
  // application receives DecimateDepth(measured, decimation) with DecimatedIntrinsics (src/core/depth_filter.h).
  int decimation = 1;
  double baseline_mm = 50.0;
  double subpixel_sigma_px = 0.08;  // disparity noise std (Intel BKM: 0.08 for the D435)
  double disparity_step_px = 1.0 / 32.0;  // output quantisation of the disparity (0: none)
  double max_disparity_px = 126.0;  // disparity search range -> min-Z = f B / max_disparity
  double max_z_mm = 10000.0;
  double min_cos_incidence = 0.17;  // surfaces seen at more than ~80 deg from their normal are lost
  double edge_jump_ratio = 0.03;    // a neighbour farther than 3 % of Z in depth marks a discontinuity
  double edge_dropout_prob = 0.5;   // at a discontinuity: pixel lost ...
  double flying_pixel_prob = 0.25;  // ... or mixed between foreground and background depth
  bool occlusion_shadows = true;    // invalidate what the second imager cannot see ...
  // ... found as a stereo matcher finds it, from the image itself: pixel u is occluded when a pixel to
  // its right lands at or left of its column in the second image (u' - d(u') <= u - d(u)); one sweep per
  // row. true: trace a shadow ray to the second imager instead (also catches occluders outside the view).
  bool occlusion_ray_cast = false;

  std::string Check() const;
  // The intrinsics of the depth image the application receives (after decimation).
  PinholeIntrinsics OutputIntrinsics() const;
  // A colour image registered to the output depth at `rgb_scale` times its resolution: the measured
  // grid's intrinsics scaled by rgb_scale / decimation (pixel-centre convention kept).
  PinholeIntrinsics RegisteredRgb(int rgb_scale) const;
  double focal_px() const { return intrinsics.fx; }
  double MinZ() const { return intrinsics.fx * baseline_mm / max_disparity_px; }
  // The datasheet RMS law of the measuring mode, mm (before decimation).
  double DepthRms(double z_mm) const { return z_mm * z_mm * subpixel_sigma_px / (intrinsics.fx * baseline_mm); }
};

// The Intel RealSense D435 in one of its depth modes (sensor_modes.h).
StereoDepthModel D435Depth(D435Mode mode = D435Mode::k320x240);

// Roboception rc_visard 65: 1280x960 colour (4 mm lens, H 61 deg: f = 1087 px), baseline 65 mm, disparity
// at 640x480 ("High") or 320x240 ("Medium") with d_eps = 0.25 px; range 0.2 m to infinity.
StereoDepthModel RcVisardDepth(RcVisardMode mode = RcVisardMode::k640x480);
PinholeIntrinsics RcVisardColor();

// What the sensor measured.
struct SensorDepth {
  DepthImage depth;           // mm, 0 = invalid
  Image<float> disparity;     // px, 0 = invalid (the rc_visard's disparity image of eq. 2)
};

// Applies the stereo model to an ideal render made with model.intrinsics from the left imager's pose.
// `scene` answers the occlusion queries towards the second imager. Deterministic for a given seed
// (independent of the number of threads).
SensorDepth ApplyStereoModel(const RenderedFrame& ideal, const RenderScene& scene, const StereoDepthModel& model,
                             uint64_t seed, int threads = 0);

// The depth noise of a model measured on a fronto-parallel plane at z_mm: the std of the measured depth
// (valid pixels of `frames` frames) against the datasheet's RMS law of the measuring mode, and, for a
// model with decimation, of the frames the application receives.
struct PlaneNoise {
  double z_mm = 0.0;
  double law_mm = 0.0;            // DepthRms(z): z^2 sigma_d / (f B) of the measuring mode
  double measured_mm = 0.0;       // std on the measured grid
  double output_mm = 0.0;         // std after the SDK's decimation (= measured_mm without it)
  double output_bias_mm = 0.0;    // mean error after decimation (the median's pick of the nearer)
  size_t measured_pixels = 0, output_pixels = 0;
};
PlaneNoise MeasurePlaneNoise(const StereoDepthModel& model, double z_mm, int frames, uint64_t seed);

// An object standing on a table, seen by `model` 30 deg off the table's normal with the object's top
// `distance_mm` away: the cloud the application receives (organized, on the output grid, after
// decimation), the renderer's true normals on that grid and what each pixel shows (0 table, 1 object,
// -1 nothing). For the normals benchmark and its tests.
struct NormalsView {
  PointCloud cloud;
  PinholeIntrinsics K;   // of the output grid
  Image<float> truth;    // 3 channels, camera frame
  LabelImage label;
};
NormalsView RenderNormalsView(const StereoDepthModel& model, const TriangleMesh& object, double distance_mm,
                              uint64_t seed);
// Median angle (deg, unsigned) between `normals` (one per cloud point, NaN: none) and the true ones, over
// the measured table and object points; with_normal: the fraction of measured points that have one.
struct NormalsError {
  double table_deg = 0.0, object_deg = 0.0, with_normal = 0.0;
};
NormalsError MedianNormalError(const NormalsView& view, const std::vector<Eigen::Vector3f>& normals);

}  // namespace dlppf

#endif  // DLPPF_SRC_SIM_SENSORS_H_
