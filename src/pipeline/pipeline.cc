#include "src/pipeline/pipeline.h"

#include <chrono>

#include "datasets/bop.h"
#include "src/core/error.h"
#include "src/core/normals.h"

namespace dlppf {

namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string PipelineOptions::Check() const {
  if (std::string e = mapping.Check(); !e.empty()) return "mapping: " + e;
  if (std::string e = move.Check(); !e.empty()) return "move: " + e;
  if (std::string e = removal.Check(); !e.empty()) return "removal: " + e;
  if (mask_dilate_px < 0 || mask_dilate_px > 100) return "mask_dilate_px must be in [0, 100]";
  if (std::string e = normals.Check(); !e.empty()) return "normals: " + e;
  if (std::string e = planes.Check(); !e.empty()) return "planes: " + e;
  if (remove_support_planes && remove_outside) return "remove_support_planes is for the whole capture (remove_outside false)";
  if (active_distance)
    if (std::string e = active_distance->Check(); !e.empty()) return "active_distance: " + e;
  return "";
}

DetectionSource DetectorSource(const Detector2D* detector, const DetectOptions& options) {
  return [detector, options](const RgbdFrame& top) { return detector->Detect(top.rgb, options); };
}

DetectionSource FixedSource(std::vector<Detection2D> detections, int scene_id, int im_id) {
  std::vector<Detection2D> mine;
  for (const Detection2D& d : detections)
    if (d.scene_id == scene_id && d.image_id == im_id) mine.push_back(d);
  return [mine](const RgbdFrame&) { return mine; };
}

std::map<int, double> DiametersFromModelsInfo(const std::string& models_info_path) {
  std::map<int, double> d;
  for (const auto& [id, info] : ReadModelsInfo(models_info_path)) d[id] = info.diameter;
  return d;
}

HybridPipeline::HybridPipeline(Robot* robot, Camera* top_camera, Camera* hand_camera, const PoseEstimator* estimator,
                               std::map<int, double> diameters_mm, RigCalibration calibration, PipelineOptions options)
    : robot_(robot), top_camera_(top_camera), hand_camera_(hand_camera), estimator_(estimator),
      diameters_(std::move(diameters_mm)), calibration_(std::move(calibration)), options_(std::move(options)) {
  if (const std::string e = options_.Check(); !e.empty()) ThrowError("", "pipeline options", e);
  Require(robot_ && top_camera_ && hand_camera_ && estimator_, "", "pipeline", "robot, cameras and estimator are required");
  if (calibration_.support_z_mm && !options_.removal.support_z_mm) options_.removal.support_z_mm = calibration_.support_z_mm;
}

const RgbdFrame& HybridPipeline::CaptureTop(StepTiming* timing) {
  const auto t0 = std::chrono::steady_clock::now();
  top_ = top_camera_->Capture();
  has_top_ = true;
  if (timing) timing->capture_top_ms = MsSince(t0);
  return top_;
}

TargetLocation HybridPipeline::Locate(const BoxQuery& query, StepTiming* timing) const {
  if (!has_top_) {
    TargetLocation loc;
    loc.error = "no top-view capture yet";
    return loc;
  }
  return LocateIn(top_, query, timing);
}

TargetLocation HybridPipeline::LocateIn(const RgbdFrame& top, const BoxQuery& query, StepTiming* timing) const {
  const auto t0 = std::chrono::steady_clock::now();
  // The stereo camera's disparity (eq. 2) where the capture has it, else its registered depth (a recording).
  const TargetLocation loc =
      !top.disparity.empty() ? LocateTarget(top.disparity, top.K_disparity, top.baseline_mm, top.K, query, options_.mapping)
                             : LocateTargetInDepth(top.depth, DepthIntrinsics(top), top.K, query, options_.mapping);
  if (timing) timing->mapping_ms = MsSince(t0);
  return loc;
}

double HybridPipeline::WorkingDistanceFor(int obj_id) const {
  if (!options_.active_distance) return options_.move.working_distance_mm;
  const auto it = diameters_.find(obj_id);
  if (it == diameters_.end())
    ThrowError("", "class_id", "the working distance is chosen from the class's size (active distance): unknown class id " +
                                   std::to_string(obj_id));
  return ActiveWorkingDistance(it->second, *options_.active_distance).distance_mm;
}

MovePlan HybridPipeline::PlanMove(const TargetLocation& location, int obj_id) const {
  MovePlan p;
  if (!location.ok) {
    p.error = "no target location: " + location.error;
    return p;
  }
  MoveOptions move = options_.move;
  try {
    move.working_distance_mm = WorkingDistanceFor(obj_id);
  } catch (const Error& e) {
    p.error = e.what();
    return p;
  }
  return PlanOneStageMove(location.A_cam, calibration_.T_base_cam_top, calibration_.T_flange_cam_hand, move);
}

void HybridPipeline::Move(const MovePlan& plan, StepTiming* timing) {
  Require(plan.ok, "", "move", "refusing to execute a failed plan: " + plan.error);
  const auto t0 = std::chrono::steady_clock::now();
  robot_->MoveTo(plan.T_base_flange);
  if (timing) timing->move_ms = MsSince(t0);
}

QueryOutcome HybridPipeline::Estimate(int obj_id, const Eigen::Vector3d& A_base, const MaskImage* mask) {
  QueryOutcome q;
  q.query.obj_id = obj_id;
  const auto it = diameters_.find(obj_id);
  if (it == diameters_.end()) {
    q.error = "estimate: unknown class id " + std::to_string(obj_id);
    return q;
  }
  auto t0 = std::chrono::steady_clock::now();
  const RgbdFrame frame = hand_camera_->Capture();
  q.timing.capture_hand_ms = MsSince(t0);
  t0 = std::chrono::steady_clock::now();
  // The camera's pose from the calibrated chain: the flange pose the controller reports x hand-eye.
  q.T_base_cam_hand = robot_->CurrentPose() * calibration_.T_flange_cam_hand;
  // The cloud and its normals on the grid the sensor delivered (the D435's decimated 320x240), not on
  // the colour grid: neighbouring points are neighbouring measurements.
  const PinholeIntrinsics& K_depth = DepthIntrinsics(frame);
  const PointCloud cloud = DepthToPointCloud(frame.depth, K_depth, /*organized=*/true);
  // Step 6 first, then the normals of the kept points only (from their neighbours on the whole grid).
  CloudRemovalStats stats;
  std::vector<size_t> kept;
  const bool mask_crop = options_.mask_crop && mask;
  const bool whole_capture = !mask_crop && !options_.remove_outside;
  if (mask_crop) {
    const bool on_depth_grid = mask->width == K_depth.width && mask->height == K_depth.height;
    KeepInsideMask(cloud, on_depth_grid ? *mask : MaskOnDepthGrid(*mask, frame.K, K_depth), options_.mask_dilate_px,
                   &stats, &kept);
  } else if (options_.remove_outside) {
    RemoveOutsideTarget(cloud, q.T_base_cam_hand, A_base, it->second, options_.removal, &stats, &kept);
  } else {
    for (size_t i = 0; i < cloud.points.size(); ++i)
      if (cloud.points[i].allFinite()) kept.push_back(i);
    stats.input_points = stats.kept_points = kept.size();
  }
  PointCloud cut = SelectWithPcaNormals(cloud, K_depth, kept, options_.normals);
  if (whole_capture && options_.remove_support_planes) {
    cut = RemoveLargestPlanes(cut, options_.planes).kept;  // planes by normal too: after the normals
    stats.kept_points = cut.points.size();
  }
  q.cloud_points = stats.input_points;
  q.kept_points = stats.kept_points;
  q.timing.removal_ms = MsSince(t0);
  if (cut.points.size() < 10) {
    q.error = "cloud removal: " + std::to_string(cut.points.size()) + " points left of " +
              std::to_string(stats.input_points) + " (the target is not where Step 4 located it)";
    return q;
  }
  t0 = std::chrono::steady_clock::now();
  const EstimateOutput out = estimator_->Estimate(cut, obj_id);
  q.timing.ppf_ms = MsSince(t0);
  if (out.poses.empty()) {
    q.error = "ppf: no pose found";
    return q;
  }
  q.estimated = true;
  q.T_cam_obj = out.poses.front().T_cam_obj;
  q.score = out.poses.front().score;
  q.T_base_obj = q.T_base_cam_hand * q.T_cam_obj;  // Step 7
  return q;
}

CycleOutcome HybridPipeline::RunCycle(const DetectionSource& detections) {
  CycleOutcome c;
  const auto t_cycle = std::chrono::steady_clock::now();
  CaptureTop(&c.timing);
  auto t0 = std::chrono::steady_clock::now();
  c.detections = detections(top_);
  c.timing.detect_ms = MsSince(t0);
  c.query_list = BuildQueryList(c.detections, options_.query_classes);
  for (const PoseQuery& pq : c.query_list.queries) {
    const auto t_query = std::chrono::steady_clock::now();
    StepTiming timing;
    BoxQuery box{pq.u, pq.v, std::hypot(pq.bbox[2], pq.bbox[3])};
    const TargetLocation loc = Locate(box, &timing);
    QueryOutcome q;
    if (!loc.ok) {
      q.error = "locate: " + loc.error;
    } else {
      const MovePlan plan = PlanMove(loc, pq.obj_id);
      if (!plan.ok) {
        q.error = "move: " + plan.error;
        q.move = plan;
      } else {
        Move(plan, &timing);
        q = Estimate(pq.obj_id, plan.A_base);
        q.move = plan;
        timing.capture_hand_ms = q.timing.capture_hand_ms;
        timing.removal_ms = q.timing.removal_ms;
        timing.ppf_ms = q.timing.ppf_ms;
      }
    }
    q.query = pq;
    q.location = loc;
    timing.total_ms = MsSince(t_query);
    q.timing = timing;
    c.queries.push_back(std::move(q));
  }
  c.timing.total_ms = MsSince(t_cycle);
  return c;
}

}  // namespace dlppf
