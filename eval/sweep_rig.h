// The sweep's simulated rig, one per worker thread: a sample (object, step, repeat) through the
// configurations on the protocol rig, its top view's GT boxes, the GT calibration's views and the failure
// views' re-render (sweep_rig.cc); and the per-object GT calibration (sweep_gt.cc). Internal to the sweep.
#ifndef DLPPF_EVAL_SWEEP_RIG_H_
#define DLPPF_EVAL_SWEEP_RIG_H_

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "calibration/calibration.h"
#include "calibration/rig_calibration.h"
#include "eval/sweep_internal.h"
#include "src/detect/detector.h"
#include "src/pipeline/pipeline.h"
#include "src/rig/protocol_rig.h"

namespace dlppf {

// The calibrated rig the sweep runs with: the layout's own ("nominal") or a `dlppf calibrate all` folder
// (all three parts: the GT chain needs the turntable).
RigCalibration LoadSweepCalibration(const SweepConfig& config, const RigLayout& layout);

// The sample's index layout: objects x steps x repeats (the largest repeat count of any configuration).
struct SampleKey {
  int obj, step, rep;
};

// Whether configuration c takes sample k (its repeats and step stride in the mode).
bool Applies(const SweepConfiguration& c, const SampleKey& k, bool quick);

// One worker's rig: the protocol's rig (src/rig/protocol_rig.h) with the sweep's configurations, the
// calibration the pipeline plans with and the detector. Every draw takes its seed from the sample, so
// the work can be split any way.
class SweepRig {
 public:
  SweepRig(const SweepConfig& config, const RigCalibration& cal, const std::map<std::string, const PoseEstimator*>& estimators,
           const std::map<int, double>& diameters)
      : config_(config), cal_(cal), estimators_(estimators), diameters_(diameters), rig_(RigOptions(config)) {}

  static ProtocolRigOptions RigOptions(const SweepConfig& config) {
    ProtocolRigOptions o;
    o.rig.noise.robot_translation_sigma_mm = config.robot_translation_sigma_mm;
    o.rig.noise.robot_rotation_sigma_deg = config.robot_rotation_sigma_deg;
    o.rig.noise.turntable_offset_deg = config.turntable_offset_deg;
    o.rig.noise.turntable_sigma_deg = config.turntable_sigma_deg;
    o.rig.hand_mode = config.hand_mode;
    o.rig.sgbm_hand = config.hand_stereo == HandStereo::kSgbm;
    o.rig.seed = config.seed;
    o.rig.object_set = config.object_set;
    o.occluders = config.occluders;
    o.placement_sigma_mm = config.placement_sigma_mm;
    o.placement_sigma_deg = config.placement_sigma_deg;
    o.step_deg = config.step_deg;
    o.far_view_tilt_deg = config.far_view_tilt_deg;
    return o;
  }

  void LoadDetector(const std::string& model_dir) {
    if (!detector_) detector_ = LoadCompactDetector(model_dir);
  }

  // The protocol's far view (Fig. 19a-b) at `distance_mm` from the target's nominal highest point, and
  // the view straight above it (the GT calibration's close views): the flange commanded through the
  // calibrated hand-eye.
  Pose FarViewFlange(int obj, double distance_mm) const { return rig_.FarView(obj, distance_mm) * cal_.T_flange_cam_hand.inverse(); }
  Pose CloseViewFlange(int obj, double distance_mm) const {
    return rig_.CloseView(obj, distance_mm) * cal_.T_flange_cam_hand.inverse();
  }

  // One sample through `configs`; `seconds` gets the wall time of each configuration (for the ETA).
  SweepSample Process(size_t index, const SampleKey& k, const std::vector<const SweepConfiguration*>& configs,
                      const std::map<std::string, std::vector<Detection2D>>& detection_files, int im_id,
                      std::map<std::string, double>* seconds);

  // The top view of sample k (its seeds), with the placed objects' GT boxes, poses and GT info.
  RgbdFrame CaptureTop(const SampleKey& k, std::vector<Detection2D>* gt_boxes, std::vector<GtInstance>* gts = nullptr,
                       std::vector<GtInfo>* infos = nullptr);
  // The eye-in-hand views of the per-object GT calibration (rep 0 of every step, far and close).
  std::vector<PlacementView> PlacementViews(int obj);
  RgbImage RenderView(const SweepSample& s, const SweepConfiguration& c, PinholeIntrinsics* K, Pose* T_base_cam);
  const std::vector<SimWorld::PlacedObject>& placed() const { return rig_.placed(); }
  // The target's true placement on the disc (T_table_obj) in its scene.
  Pose TruePlacement(int obj) { return rig_.SetSample(obj, 0).at(0).T_placement; }
  SimWorld& world() { return rig_.world(); }

 private:
  SweepResult RunConfiguration(const SweepConfiguration& c, const SampleKey& k, const RgbdFrame* top, SweepSample* s);

  const SweepConfig& config_;
  RigCalibration cal_;
  std::map<std::string, const PoseEstimator*> estimators_;
  std::map<int, double> diameters_;
  ProtocolRig rig_;
  std::unique_ptr<Detector2D> detector_;
};

// The GT of each object: its placement calibrated from eye-in-hand views, cached per object in gt/ (with
// the config hash, the rig calibration and the true placement it belongs to), computed on `options.threads`
// rigs where missing.
std::map<int, SweepGt> CalibrateSweepGt(const SweepConfig& config, const SweepOptions& options, const RigCalibration& cal);

}  // namespace dlppf

#endif  // DLPPF_EVAL_SWEEP_RIG_H_
