// The paper's turntable protocol (Le et al., Section 4.2): for each object O, each rotation step R of the
// turntable and each repeat P, one top-view capture and one eye-in-hand capture per working distance,
// written as BOP datasets (one split per camera and distance).
#ifndef DLPPF_SRC_RIG_PROTOCOL_H_
#define DLPPF_SRC_RIG_PROTOCOL_H_

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "src/rig/protocol_rig.h"
#include "src/rig/sim_rig.h"

namespace dlppf {

struct TurntableProtocolOptions {
  std::string object_set = "paper";     // "paper" (Table 1's nine, procedural) or "lmo" (LM-O's scans)
  std::vector<int> objects = {1, 2, 3, 4, 5, 6, 7, 8, 9};  // ids of the set
  int steps = 12;                       // R: rotation steps ...
  double step_deg = 30.0;               // ... of 30 degrees
  int repeats = 25;                     // P
  std::vector<double> distances_mm = {1000.0, 850.0, 200.0};  // eye-in-hand working distances
  int occluders = 0;                    // other catalogue objects placed on the turntable
  uint64_t seed = 1;
  D435Mode hand_mode = D435Mode::k320x240;       // the paper's depth resolution
  RcVisardMode top_mode = RcVisardMode::k640x480;
  // Far captures (distance > close_distance_mm) look at the target from a fixed viewpoint tilted by this
  // angle from the vertical, towards the robot; close ones look straight down from above the target.
  double far_view_tilt_deg = 35.0;
  double close_distance_mm = 400.0;
  double depth_scale = 0.1;             // BOP depth PNG unit (0.1 mm: up to 6.5 m)
  double gt_delta_mm = 15.0;            // visibility tolerance of scene_gt_info (calc_gt_info.py)
  bool write_masks = true;
  bool randomize_light = true;
  bool sgbm_stereo = false;             // depth from a rendered IR pair + SGBM instead of the analytic model
  double mesh_cell_mm = 2.0;
  // How far the target really stands from where it was meant to be (upright at the disc's centre):
  // a person places it. Normal noise on x, y (mm) and on the turn about the axis (deg).
  double placement_sigma_mm = 0.0;
  double placement_sigma_deg = 0.0;
  // The calibrated ground truth (issue: calibration): a folder of `dlppf calibrate all` results
  // (hand_eye_result.json, turntable_result.json, top_camera_result.json). When set, scene_gt.json
  // holds the GT chain of the calibrated transforms, the commanded robot poses and the encoder
  // readings, with each target's placement calibrated from its eye-in-hand clouds (first repeat of
  // every step at every distance: the oblique far views see what the close top-down ones hide, e.g.
  // a drill's handle); scene_gt_true.json holds the simulator's true GT and
  // scene_gt_error.json the error between them per instance (te_mm, re_deg).
  std::string calibration_dir;
  RigLayout layout;
  SimNoiseOptions noise;
  std::string Check() const;
};

struct ProtocolProgress {
  size_t done = 0;
  size_t total = 0;
};

struct TurntableDatasetSummary {
  std::vector<std::string> splits;      // test_top, test_hand1000, ...
  size_t samples_per_split = 0;         // R * O * P
  double seconds = 0.0;
  // Mean number of measured depth points on the visible target, per split and object (native depth
  // resolution): what the pose estimator gets to work with.
  std::map<std::string, std::map<int, double>> target_points;
  // With calibration_dir: the GT error of the turntable's target (calibrated vs true), per split.
  struct GtError {
    double mean_te_mm = 0, max_te_mm = 0, mean_re_deg = 0, max_re_deg = 0;
  };
  std::map<std::string, GtError> gt_error;
};

// Split name of the eye-in-hand captures at `distance_mm` ("test_hand1000").
std::string HandSplitName(double distance_mm);

// Runs the protocol on the simulated rig and writes the dataset under `out_dir`: the splits, a
// models/ + models_eval/ folder of the objects used, camera_<split>.json, test_targets_bop19_<split>.json
// (every visible instance) and test_targets_turntable_<split>.json (the turntable's target only),
// and rig.json (every true transform, commanded robot pose and turntable reading per image).
// Deterministic: the same options give byte-identical files.
TurntableDatasetSummary CollectTurntableDataset(const std::string& out_dir, const TurntableProtocolOptions& options,
                                                const std::function<void(const ProtocolProgress&)>& progress = {});

}  // namespace dlppf

#endif  // DLPPF_SRC_RIG_PROTOCOL_H_
