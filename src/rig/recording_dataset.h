// A recording of the turntable protocol (collect.h: a lab's rig or a served simulator) made into a BOP
// dataset with calibrated ground truth, as `dlppf dataset from-recording` writes it:
//   - scene_camera: K, depth_scale and the camera's pose from the recorded flange pose x the calibrated
//     hand-eye (T_base_cam = T_base_flange T_flange_cam) or the calibrated top camera;
//   - scene_gt from the GT chain of the paper (Fig. 14): the turntable's calibrated axis and the
//     encoder reading x the object's placement on the disc, calibrated from the recording's own
//     eye-in-hand views (the first repeat of every step at every distance, jointly; no hand-made
//     reference cloud), CalibratePlacement in calibration/calibration.h;
//   - rgb and depth on the colour grid (as librealsense's align gives it), camera_<split>.json;
//   - scene_gt_cov.json: each GT pose's covariance from the calibrations' (HandGtCovariance,
//     TopGtCovariance in calibration/calibration.h), with the placement's correlation to them.
// Masks, scene_gt_info and the targets files come after, from the written GT (WriteSplitGtInfo in
// eval/gt_info.h, EnumerateTestTargets), as bop_toolkit's scripts make them.
#ifndef DLPPF_SRC_RIG_RECORDING_DATASET_H_
#define DLPPF_SRC_RIG_RECORDING_DATASET_H_

#include <map>
#include <string>
#include <vector>

#include "calibration/calibration.h"
#include "src/rig/interfaces.h"

namespace dlppf {

// The depth frame's intrinsics for the GT calibration's clouds: a frame decimated from the colour grid
// (librealsense: align to colour, then decimate), whose reported K is K_colour / f, gets the exact
// rescaling instead (UndoDecimationShift in src/core/depth_filter.h); any other frame keeps its own.
PinholeIntrinsics UnshiftedDepthIntrinsics(const RgbdFrame& frame);

// One view of the placement calibration: the frame's measured points (on the depth's own grid) that
// stand on the disc (unprojected with UnshiftedDepthIntrinsics), i.e. within `disc_radius_mm` of its calibrated axis and more than 1 mm above it,
// with the flange pose and encoder reading they were taken at. Used by the simulated protocol and by
// from-recording alike.
PlacementView PlacementViewOnDisc(const RgbdFrame& frame, const Pose& T_base_flange, double reading_rad,
                                  const Pose& T_flange_cam, const Pose& T_base_table, double encoder_offset_rad,
                                  double disc_radius_mm);

// The GT poses' uncertainty, scene_gt_cov.json beside scene_gt.json: per image id, per GT instance (in
// scene_gt.json's order) {"obj_id", "cov": 36 numbers (T_cam_obj's error (omega rad, dt mm) in the
// camera frame, row-major: calibration.h's convention), "sigma_R_deg": [3], "sigma_t_mm": [3]}, or
// null for an instance whose GT is not calibrated. Written whole (temp file + rename).
struct GtCovariance {
  int obj_id = 0;
  bool known = false;
  Matrix6d cov = Matrix6d::Zero();
};
using SceneGtCovariance = std::map<int, std::vector<GtCovariance>>;
void WriteSceneGtCovariance(const std::string& path, const SceneGtCovariance& covariances);

struct RecordingDatasetOptions {
  std::string recording_dir;    // captures.json of `dlppf collect` (with its protocol and per-frame fields)
  std::string calibration_dir;  // hand_eye_result.json, turntable_result.json (+ top_camera_result.json for top views)
  std::string models_dir;       // a BOP models folder: models_info.json and obj_NNNNNN.ply of every object
  double depth_scale = 0.1;     // of the written depth PNGs (mm per unit)
  // The placement calibration: measured points within this radius of the disc's axis and above it
  // (1 mm) are the object's; the solve's first inlier distance.
  double disc_radius_mm = 200.0;
  double placement_max_distance_mm = 20.0;
  // The robot's repeatability (1-sigma per axis), part of each eye-in-hand GT pose's uncertainty: the
  // recorded flange pose is what the controller reports, not where the flange was. 0 leaves it out.
  double robot_sigma_mm = 0.0, robot_sigma_deg = 0.0;
  uint64_t seed = 1;            // of the model's surface sample
  std::string Check() const;
};

struct RecordingDatasetSummary {
  std::vector<std::string> splits;  // test_top, test_hand200, ...
  size_t images = 0;
  std::map<int, PlacementResult> placements;  // per object: T_table_obj, its 1-sigma, the residual
};

// The placement of each recorded object on the disc, calibrated from the recording's own eye-in-hand
// views (the first repeat of every step at every distance) with the hand-eye's and turntable's
// covariances propagated, as from-recording makes it (`dlppf calibrate placement --recording`). Needs
// the recording, calibration_dir (hand_eye_result.json, turntable_result.json) and models_dir.
std::map<int, PlacementResult> CalibratePlacementsFromRecording(const RecordingDatasetOptions& options);

// The BOP half of the dataset (see above) under `out_dir` (a folder that must not hold a dataset
// already); the recording is checked whole before anything is written.
RecordingDatasetSummary WriteDatasetFromRecording(const std::string& out_dir, const RecordingDatasetOptions& options);

}  // namespace dlppf

#endif  // DLPPF_SRC_RIG_RECORDING_DATASET_H_
