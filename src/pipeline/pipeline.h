// The hybrid pipeline of Le et al. (Fig. 1, Section 3.3, Steps 1-7) on any rig backend: a top-view
// capture, 2D detections grouped by OoIDH into a pose query list, and for every query the 2D->3D mapping
// (eq. 2, min-Z), the one-stage move of the eye-in-hand camera to the working distance, a capture, the
// point-cloud removal and PPF with the known class id, the pose expressed in the robot base.
//
// The steps are public one by one: the XML-RPC server (src/server) drives them message by message for a
// remote client; RunCycle drives them all for one top-view image.
#ifndef DLPPF_SRC_PIPELINE_PIPELINE_H_
#define DLPPF_SRC_PIPELINE_PIPELINE_H_

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "calibration/rig_calibration.h"
#include "datasets/results.h"
#include "src/detect/detector.h"
#include "src/detect/ooidh.h"
#include "src/core/normals.h"
#include "src/core/planes.h"
#include "src/pipeline/cloud_removal.h"
#include "src/pipeline/mapping.h"
#include "src/pipeline/move.h"
#include "src/pipeline/working_distance.h"
#include "src/ppf/estimator.h"
#include "src/rig/interfaces.h"

namespace dlppf {

struct PipelineOptions {
  MappingOptions mapping;
  MoveOptions move;
  CloudRemovalOptions removal;
  // Step 6 by the detection's mask instead of the object's size: only where the capture comes from the
  // camera the detector saw (no move); the one-stage move's captures use the size crop.
  bool mask_crop = false;
  int mask_dilate_px = 4;
  // false: Step 6 is skipped and the whole capture goes to PPF (the baseline of Vidal et al. and the
  // sweep's move-without-crop ablation).
  bool remove_outside = true;
  // With remove_outside false: the largest planes of the capture (the table, the turntable's disc) are
  // removed before PPF (RemoveLargestPlanes), the whole-scene baseline's optional support-plane removal.
  bool remove_support_planes = false;
  PlaneRemovalOptions planes;
  // The kept points' normals: PCA on the delivered grid over a neighbourhood tied to the sampling
  // step (SamplingScaledPcaNormals), for the crop's points only.
  OrganizedPcaNormalOptions normals = SamplingScaledPcaNormals();
  std::vector<int> query_classes;  // OoIDH: the classes to query (empty: every detected class)
  // Set: Step 5 moves to the target class's ActiveWorkingDistance (the paper's future work #1) instead
  // of move.working_distance_mm; PlanMove then needs the class.
  std::optional<ActiveDistanceOptions> active_distance;
  std::string Check() const;
};

// Milliseconds per step (the paper's Table 5 split): detection is measured by the detection source.
struct StepTiming {
  double capture_top_ms = 0, detect_ms = 0, mapping_ms = 0, move_ms = 0, capture_hand_ms = 0, removal_ms = 0,
         ppf_ms = 0, total_ms = 0;
};

struct QueryOutcome {
  PoseQuery query;
  TargetLocation location;
  MovePlan move;
  bool estimated = false;
  std::string error;                  // the step that failed and why, when !estimated
  Pose T_cam_obj = Pose::Identity();  // eye-in-hand camera frame
  Pose T_base_obj = Pose::Identity(); // Step 7: robot base frame (reported flange pose x hand-eye)
  Pose T_base_cam_hand = Pose::Identity();  // the chain used for Step 7
  double score = 0.0;
  size_t cloud_points = 0, kept_points = 0;
  StepTiming timing;
};

struct CycleOutcome {
  std::vector<Detection2D> detections;
  OoidhResult query_list;
  std::vector<QueryOutcome> queries;
  StepTiming timing;  // capture_top_ms, detect_ms for the image; total for the cycle
};

// Detections of one top-view capture: a detector run on the image, or a precomputed file.
using DetectionSource = std::function<std::vector<Detection2D>(const RgbdFrame& top)>;
DetectionSource DetectorSource(const Detector2D* detector, const DetectOptions& options);
// The detections of image (scene_id, im_id) of a BOP detections file (all of them: `detections`).
DetectionSource FixedSource(std::vector<Detection2D> detections, int scene_id, int im_id);

class HybridPipeline {
 public:
  // Nothing is owned; all must outlive the pipeline. diameters_mm: models_info diameter per class.
  HybridPipeline(Robot* robot, Camera* top_camera, Camera* hand_camera, const PoseEstimator* estimator,
                 std::map<int, double> diameters_mm, RigCalibration calibration, PipelineOptions options);

  // Steps 1-2: a new top-view capture (kept for Step 4).
  const RgbdFrame& CaptureTop(StepTiming* timing = nullptr);
  bool has_top_frame() const { return has_top_; }
  const RgbdFrame& top_frame() const { return top_; }
  // Step 4 on the last top-view capture: A(X, Y, Zmin) in the top camera.
  TargetLocation Locate(const BoxQuery& query, StepTiming* timing = nullptr) const;
  // Step 4 on a given top-view capture (a server keeps one per client session).
  TargetLocation LocateIn(const RgbdFrame& top, const BoxQuery& query, StepTiming* timing = nullptr) const;
  // Step 5: the one-stage move plan (not executed), at the preset working distance or, with
  // options.active_distance, at the distance chosen for class obj_id (required then).
  MovePlan PlanMove(const TargetLocation& location, int obj_id = 0) const;
  // The working distance Step 5 uses for class obj_id (the preset one without active_distance); throws
  // for an unknown class when the distance depends on it.
  double WorkingDistanceFor(int obj_id) const;
  // Step 5: executes a plan on the robot.
  void Move(const MovePlan& plan, StepTiming* timing = nullptr);
  // Steps 6-7 after the move: capture, cloud removal around A_base, PPF for obj_id, pose in base. A mask
  // (hand camera pixels) switches to the mask crop when options.mask_crop is set.
  QueryOutcome Estimate(int obj_id, const Eigen::Vector3d& A_base, const MaskImage* mask = nullptr);
  // Every step for one top-view image.
  CycleOutcome RunCycle(const DetectionSource& detections);

  const RigCalibration& calibration() const { return calibration_; }
  const PipelineOptions& options() const { return options_; }
  bool KnowsClass(int obj_id) const { return diameters_.count(obj_id) > 0; }
  Robot* robot() { return robot_; }

 private:
  Robot* robot_;
  Camera* top_camera_;
  Camera* hand_camera_;
  const PoseEstimator* estimator_;
  std::map<int, double> diameters_;
  RigCalibration calibration_;
  PipelineOptions options_;
  RgbdFrame top_;
  bool has_top_ = false;
};

// The diameters of a BOP models_info.json, per obj_id.
std::map<int, double> DiametersFromModelsInfo(const std::string& models_info_path);

}  // namespace dlppf

#endif  // DLPPF_SRC_PIPELINE_PIPELINE_H_
