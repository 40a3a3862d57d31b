#include "src/rig/protocol.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "datasets/json_util.h"
#include "datasets/visibility.h"
#include "calibration/calibration.h"
#include "calibration/rig_calibration.h"
#include "src/core/mesh.h"
#include "src/core/error.h"
#include "src/core/pose_json.h"
#include "src/core/file_io.h"
#include "src/rig/protocol_rig.h"
#include "src/rig/recording_dataset.h"

namespace dlppf {
namespace fs = std::filesystem;
namespace {

namespace ju = json_util;
using ju::Json;

struct SplitState {
  std::string name;
  double distance_mm = 0.0;  // 0: the top view
  PinholeIntrinsics K;
  int depth_decimation = 1;  // of the camera's depth stream (camera_<split>.json's depth_decimation)
  std::map<int, SceneAnnotations> scenes;
  std::vector<TestTarget> targets;
  Json images = Json::array();
  std::map<int, std::pair<double, int>> target_points;  // obj -> (sum, count)
};

}  // namespace

std::string TurntableProtocolOptions::Check() const {
  if (objects.empty()) return "objects: at least one object is needed";
  if (!(placement_sigma_mm >= 0) || !(placement_sigma_deg >= 0)) return "placement noise must be >= 0";
  std::set<int> set_ids;
  try {
    for (int id : ObjectSet::Get(object_set).Ids()) set_ids.insert(id);
  } catch (const Error& e) {
    return std::string("object_set: ") + e.what();
  }
  std::set<int> seen;
  for (int id : objects) {
    if (!set_ids.count(id)) {
      std::string valid;
      for (int v : set_ids) valid += (valid.empty() ? "" : ", ") + std::to_string(v);
      return "objects: id " + std::to_string(id) + " is not in the " + object_set + " set (" + valid + ")";
    }
    if (!seen.insert(id).second) return "objects: duplicate id " + std::to_string(id);
  }
  if (steps < 1 || steps > 360) return "steps must be in [1, 360]";
  if (!(std::isfinite(step_deg) && step_deg > 0 && step_deg <= 360)) return "step_deg must be in (0, 360]";
  if (repeats < 1 || repeats > 1000) return "repeats must be in [1, 1000]";
  for (double d : distances_mm) {
    if (!(std::isfinite(d) && d >= 100 && d <= 3000)) return "distances must be in [0.1, 3] m";
  }
  if (occluders < 0 || occluders > 4) return "occluders must be in [0, 4]";
  if (!(depth_scale > 0 && depth_scale <= 10)) return "depth_scale must be in (0, 10]";
  if (!(gt_delta_mm > 0)) return "gt_delta_mm must be positive";
  if (!(far_view_tilt_deg >= 0 && far_view_tilt_deg < 80)) return "far_view_tilt_deg must be in [0, 80)";
  if (!(mesh_cell_mm >= 0.5 && mesh_cell_mm <= 10)) return "mesh_cell_mm must be in [0.5, 10]";
  std::string e = layout.Check();
  if (!e.empty()) return e;
  return noise.Check();
}

std::string HandSplitName(double distance_mm) {
  return "test_hand" + std::to_string(static_cast<int>(std::lround(distance_mm)));
}

namespace {
TurntableDatasetSummary CollectInto(const std::string& out_dir, const TurntableProtocolOptions& opt,
                                    const std::function<void(const ProtocolProgress&)>& progress);

// Measured points on an object: the valid depth pixels on the sensor's own grid (every simulated camera
// keeps depth there) whose centre falls inside `mask`, a mask on the colour grid.
double MeasuredPointsInMask(const RgbdFrame& frame, const MaskImage& mask) {
  const MaskImage on_depth = MaskOnDepthGrid(mask, frame.K, DepthIntrinsics(frame));
  size_t n = 0;
  for (size_t i = 0; i < frame.depth.data.size(); ++i) n += on_depth.data[i] && frame.depth.data[i] > 0;
  return static_cast<double>(n);
}
}  // namespace

TurntableDatasetSummary CollectTurntableDataset(const std::string& out_dir, const TurntableProtocolOptions& opt,
                                                const std::function<void(const ProtocolProgress&)>& progress) {
  const std::string problem = opt.Check();
  if (!problem.empty()) ThrowError("", "turntable protocol", problem);
  const auto t0 = std::chrono::steady_clock::now();
  // Everything is written into a temporary sibling folder that replaces `out_dir` only when the whole
  // dataset is complete: an interrupted or failed run never leaves a half-written dataset behind.
  const fs::path final_dir = fs::path(out_dir).lexically_normal();
  const fs::path work_dir = final_dir.string() + ".partial";
  std::error_code ec;
  fs::remove_all(work_dir, ec);
  MakeDirectories(work_dir.string());
  try {
    TurntableDatasetSummary summary = CollectInto(work_dir.string(), opt, progress);
    if (fs::exists(final_dir)) {
      const fs::path old = final_dir.string() + ".old";
      fs::remove_all(old, ec);
      fs::rename(final_dir, old);
      fs::rename(work_dir, final_dir);
      fs::remove_all(old, ec);
    } else {
      fs::rename(work_dir, final_dir);
    }
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return summary;
  } catch (...) {
    fs::remove_all(work_dir, ec);
    throw;
  }
}

namespace {

// The turntable protocol on the simulated rig, written as a BOP dataset into out_dir: one job per method.
// Per object: place it (and its occluders), then per step, repeat and split capture one image with its GT
// (CaptureImage); with a calibration, the target's placement is calibrated from its eye-in-hand views and
// every GT replaced by the calibrated chain's (CalibrateObjectGt); then the object's scenes are written
// (WriteObjectScenes). rig.json, the cameras and the targets files come last (WriteRig).
class TurntableCollector {
 public:
  TurntableCollector(const std::string& out_dir, const TurntableProtocolOptions& opt,
                     const std::function<void(const ProtocolProgress&)>& progress)
      : out_dir_(out_dir),
        opt_(opt),
        progress_(progress),
        paths_(out_dir),
        rig_(RigOptions(opt)) {
    SetUpSplits();
    calibrated_ = !opt.calibration_dir.empty();
    if (calibrated_) LoadCalibration();
  }

  TurntableDatasetSummary Run();

 private:
  // Per image of one object: what the calibrated GT chain needs.
  struct ImageRecord {
    size_t split;
    int im_id;
    Pose T_base_flange_commanded;
    double reading;
  };
  // Per object: its images' records and the views for its placement's calibration.
  struct ObjectRecords {
    std::vector<ImageRecord> images;
    std::vector<PlacementView> placement_views;
  };
  // Per split: the true GT, the calibrated chain's error and covariance (calibrated runs only).
  struct ObjectGt {
    std::map<size_t, SceneGt> true_gt;
    std::map<size_t, Json> errors;
    std::map<size_t, SceneGtCovariance> covariances;
  };

  void SetUpSplits();
  void LoadCalibration();
  static ProtocolRigOptions RigOptions(const TurntableProtocolOptions& opt);
  void CaptureImage(int obj, int step, int rep, size_t si, ObjectRecords* records);
  ObjectGt CalibrateObjectGt(int obj, const std::vector<SimWorld::PlacedObject>& placed, const ObjectRecords& records);
  void WriteObjectScenes(int obj, const ObjectGt& gt);
  TurntableDatasetSummary WriteRig();

  const std::string out_dir_;
  const TurntableProtocolOptions& opt_;
  const std::function<void(const ProtocolProgress&)>& progress_;
  const BopPaths paths_;
  ProtocolRig rig_;
  std::vector<SplitState> splits_;  // the top view, then one per working distance
  // The calibrated rig, when the GT is to come from calibration, with the calibrations' covariances for
  // each GT pose's (scene_gt_cov.json); the robot's repeatability is the simulator's own (its reported
  // flange pose is what the chain uses).
  bool calibrated_ = false;
  GtChainUncertainty chain_;
  Json calibration_json_ = Json::object();
  std::map<std::string, std::pair<TurntableDatasetSummary::GtError, int>> gt_error_;
  size_t done_ = 0, total_ = 0;
};

// The rig the protocol runs on: its sensors drop depths beyond what a 16-bit PNG holds at depth_scale
// (rather than write them wrong).
ProtocolRigOptions TurntableCollector::RigOptions(const TurntableProtocolOptions& opt) {
  ProtocolRigOptions r;
  r.rig.layout = opt.layout;
  r.rig.noise = opt.noise;
  r.rig.hand_mode = opt.hand_mode;
  r.rig.top_mode = opt.top_mode;
  r.rig.seed = opt.seed;
  r.rig.mesh_cell_mm = opt.mesh_cell_mm;
  r.rig.object_set = opt.object_set;
  r.rig.sgbm_top = r.rig.sgbm_hand = opt.sgbm_stereo;
  r.rig.max_range_mm = 65535.0 * opt.depth_scale;
  r.occluders = opt.occluders;
  r.placement_sigma_mm = opt.placement_sigma_mm;
  r.placement_sigma_deg = opt.placement_sigma_deg;
  r.step_deg = opt.step_deg;
  r.far_view_tilt_deg = opt.far_view_tilt_deg;
  r.close_distance_mm = opt.close_distance_mm;
  r.randomize_light = opt.randomize_light;
  return r;
}

void TurntableCollector::SetUpSplits() {
  splits_.resize(1 + opt_.distances_mm.size());
  splits_[0].name = "test_top";
  splits_[0].K = rig_.top().RgbIntrinsics();
  for (size_t i = 0; i < opt_.distances_mm.size(); ++i) {
    splits_[i + 1].name = HandSplitName(opt_.distances_mm[i]);
    splits_[i + 1].distance_mm = opt_.distances_mm[i];
    splits_[i + 1].K = rig_.hand().RgbIntrinsics();
    splits_[i + 1].depth_decimation = D435Depth(opt_.hand_mode).decimation;
  }
  for (size_t i = 0; i < splits_.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (splits_[i].name == splits_[j].name) ThrowError("", "distances", "two distances give split " + splits_[i].name);
    }
  }
}

void TurntableCollector::LoadCalibration() {
  chain_ = RigCalibration::Load(opt_.calibration_dir, RigCalibration::kAll)
               .Chain(RobotRepeatabilityCovariance(opt_.noise.robot_rotation_sigma_deg, opt_.noise.robot_translation_sigma_mm));
  if (splits_.size() < 2) ThrowError("", "calibration_dir", "the calibrated GT needs an eye-in-hand split (a distance)");
}

TurntableDatasetSummary TurntableCollector::Run() {
  // Objects used: the targets and, per target, its occluders (other catalogue ids, chosen per seed).
  std::map<int, std::vector<int>> occluders_of;
  std::set<int> used(opt_.objects.begin(), opt_.objects.end());
  for (int obj : opt_.objects) {
    const std::vector<int> others = ProtocolOccluders(opt_.seed, obj, opt_.occluders, opt_.object_set);
    occluders_of[obj] = others;
    used.insert(others.begin(), others.end());
  }
  CatalogueOptions cat;
  cat.cell_size_mm = opt_.mesh_cell_mm;
  rig_.world().object_set().Export(out_dir_, cat, std::vector<int>(used.begin(), used.end()));
  total_ = opt_.objects.size() * opt_.steps * opt_.repeats * splits_.size();
  for (int obj : opt_.objects) {
    ObjectRecords records;
    for (int step = 0; step < opt_.steps; ++step) {
      rig_.SetSample(obj, step);
      for (int rep = 0; rep < opt_.repeats; ++rep) {
        for (size_t si = 0; si < splits_.size(); ++si) CaptureImage(obj, step, rep, si, &records);
      }
    }
    const ObjectGt gt = calibrated_ ? CalibrateObjectGt(obj, rig_.placed(), records) : ObjectGt();
    WriteObjectScenes(obj, gt);
  }
  return WriteRig();
}

// One image of split `si`: the camera placed (the eye-in-hand camera at the working distance from the
// target's nominal highest point), the capture, its BOP files and annotations, and its record in rig.json.
void TurntableCollector::CaptureImage(int obj, int step, int rep, size_t si, ObjectRecords* records) {
  const int im_id = step * opt_.repeats + rep;
  SplitState& split = splits_[si];
  const std::vector<SimWorld::PlacedObject>& placed = rig_.placed();
  Json record = {{"scene_id", obj}, {"im_id", im_id}};
  RgbdFrame frame;
  Pose T_base_cam;
  if (si > 0) {
    const double d = opt_.distances_mm[si - 1];
    frame = rig_.CaptureHand(rep, si, rig_.HandView(obj, d) * opt_.layout.T_flange_cam_hand.inverse());
    T_base_cam = rig_.hand().CurrentPose();
    record["T_base_flange_commanded"] = PoseToJson(rig_.robot().CurrentPose());
    record["T_base_flange_true"] = PoseToJson(rig_.robot().TruePose());
    record["working_distance_mm"] = d;
  } else {
    frame = rig_.CaptureTop(rep);
    T_base_cam = rig_.top().CurrentPose();
  }
  const Pose T_cam_base = T_base_cam.inverse();
  // BOP holds one K per image: depth registered to colour, as librealsense's align gives it.
  const DepthImage depth_on_rgb = DepthOnColorGrid(frame);
  WriteRgb(paths_.RgbPath(split.name, obj, im_id), frame.rgb);
  WriteDepthPng(paths_.DepthPath(split.name, obj, im_id), depth_on_rgb, opt_.depth_scale);
  SceneAnnotations& scene = split.scenes[obj];
  SceneCamera sc;
  sc.cam_K = frame.K.K();
  sc.depth_scale = opt_.depth_scale;
  sc.cam_R_w2c = T_cam_base.linear();
  sc.cam_t_w2c = T_cam_base.translation();
  scene.cameras[im_id] = sc;
  std::vector<GtInstance>& gts = scene.gt[im_id];
  std::vector<GtInfo>& infos = scene.gt_info[im_id];
  for (const PlacedGt& g : PlacedObjectsGt(rig_.world(), frame, T_base_cam, opt_.gt_delta_mm)) {
    gts.push_back(GtInstance::FromPose(g.obj_id, g.T_cam_obj));
    infos.push_back(g.info);
    if (opt_.write_masks) {
      WriteMask(paths_.MaskPath(split.name, obj, im_id, g.gt_index), g.mask);
      WriteMask(paths_.MaskVisibPath(split.name, obj, im_id, g.gt_index), g.mask_visib);
    }
    if (g.gt_index == 0) {
      // Measured points on the target: depth pixels on the sensor's own grid whose centre falls in the
      // visible mask.
      auto& tp = split.target_points[obj];
      tp.first += MeasuredPointsInMask(frame, g.mask_visib);
      tp.second += 1;
    }
  }
  if (calibrated_) {
    records->images.push_back({si, im_id, si > 0 ? rig_.robot().CurrentPose() : Pose::Identity(), rig_.turntable().Angle()});
    if (si > 0 && rep == 0) {
      // The measured points near the turntable, for the placement calibration.
      records->placement_views.push_back(PlacementViewOnDisc(frame, rig_.robot().CurrentPose(), rig_.turntable().Angle(),
                                                             chain_.T_flange_cam, chain_.T_base_table,
                                                             chain_.encoder_offset_rad, opt_.layout.turntable_radius_mm));
    }
  }
  record["T_base_cam_true"] = PoseToJson(T_base_cam);
  record["turntable_reading_deg"] = rig_.turntable().Angle() * 180.0 / M_PI;
  record["turntable_true_deg"] = rig_.world().turntable_angle() * 180.0 / M_PI;
  Json objs = Json::array();
  for (const SimWorld::PlacedObject& o : placed) {
    objs.push_back({{"gt_index", o.gt_index}, {"obj_id", o.obj_id}, {"on_turntable", o.on_turntable},
                    {"T_base_obj_true", PoseToJson(rig_.world().T_base_obj(o))}});
  }
  record["objects"] = objs;
  split.images.push_back(record);
  if (progress_) progress_({++done_, total_});
}

// The calibrated GT: the target's placement from its eye-in-hand views, then every instance's GT from the
// calibrated chain (objects other than the target keep their true placement: only the target is
// calibrated), the true GT, the error and the covariance kept beside it.
TurntableCollector::ObjectGt TurntableCollector::CalibrateObjectGt(int obj, const std::vector<SimWorld::PlacedObject>& placed,
                                                                   const ObjectRecords& records) {
  const CatalogueEntry& entry = rig_.world().object_set().Lookup(obj);
  const PointCloud model =
      SampleSurfaceUniform(rig_.world().Model(obj).mesh, 20000, ProtocolSeed(opt_.seed, RigStream::kModelSample, obj));
  // The placement's prior: upright at the disc's centre (where the person meant to put it).
  const Pose T_table_target_nominal = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0.5 * entry.size_mm.z()});
  const PlacementResult pl = CalibratePlacement(
      records.placement_views, model, T_table_target_nominal, chain_.T_flange_cam, chain_.T_base_table,
      chain_.encoder_offset_rad, 20.0, PlacementUpstreamCovariance(chain_.hand_eye_covariance, chain_.turntable_covariance));
  GtChainUncertainty target_chain = chain_;
  target_chain.T_table_obj = pl.T_table_obj;
  target_chain.placement_covariance_measurement = pl.covariance_measurement;
  target_chain.placement_d_upstream = pl.d_upstream;
  const PoseError pe = ComparePoses(pl.T_table_obj, placed[0].T_placement);
  calibration_json_[std::to_string(obj)] = {{"T_table_obj_calibrated", PoseToJson(pl.T_table_obj)},
                                            {"T_table_obj_true", PoseToJson(placed[0].T_placement)},
                                            {"placement_error_mm", pe.translation_mm},
                                            {"placement_error_deg", pe.rotation_deg},
                                            {"placement_rms_mm", pl.stats.rms}};
  ObjectGt out;
  for (const ImageRecord& r : records.images) {
    SplitState& split = splits_[r.split];
    std::vector<GtInstance>& gts = split.scenes[obj].gt[r.im_id];
    out.true_gt[r.split][r.im_id] = gts;
    Json errs = Json::array();
    std::vector<GtCovariance> covs;
    const Pose T_base_cam = r.split == 0 ? chain_.T_base_cam_top : r.T_base_flange_commanded * chain_.T_flange_cam;
    for (size_t k = 0; k < placed.size(); ++k) {
      const SimWorld::PlacedObject& o = placed[k];
      const Pose T_base_obj =
          o.on_turntable ? TableToBase(chain_.T_base_table, r.reading, chain_.encoder_offset_rad) *
                               (o.gt_index == 0 ? pl.T_table_obj : o.T_placement)
                         : o.T_placement;
      const Pose T_cam_obj = T_base_cam.inverse() * T_base_obj;
      const PoseError e = ComparePoses(T_cam_obj, gts[k].T_cam_obj());
      errs.push_back({{"te_mm", e.translation_mm}, {"re_deg", e.rotation_deg}});
      // Only the target's GT is calibrated: the others keep their true placement (no covariance).
      GtCovariance gc;
      gc.obj_id = o.obj_id;
      gc.known = o.gt_index == 0;
      if (gc.known)
        gc.cov = r.split == 0 ? TopGtCovariance(target_chain, r.reading)
                              : HandGtCovariance(target_chain, r.T_base_flange_commanded, r.reading);
      covs.push_back(gc);
      if (o.gt_index == 0) {
        auto& ge = gt_error_[split.name];
        ge.first.mean_te_mm += e.translation_mm;
        ge.first.mean_re_deg += e.rotation_deg;
        ge.first.max_te_mm = std::max(ge.first.max_te_mm, e.translation_mm);
        ge.first.max_re_deg = std::max(ge.first.max_re_deg, e.rotation_deg);
        ++ge.second;
      }
      gts[k] = GtInstance::FromPose(o.obj_id, T_cam_obj);
    }
    out.errors[r.split][std::to_string(r.im_id)] = errs;
    out.covariances[r.split][r.im_id] = covs;
  }
  return out;
}

// The object's scene is complete in every split: its annotations (and, calibrated, the true GT, the error
// and the covariance beside them) are written and its targets kept.
void TurntableCollector::WriteObjectScenes(int obj, const ObjectGt& gt) {
  for (size_t si = 0; si < splits_.size(); ++si) {
    SplitState& split = splits_[si];
    WriteScene(paths_, split.name, obj, split.scenes[obj]);
    if (calibrated_) {
      const fs::path scene_dir = fs::path(paths_.SceneGtJson(split.name, obj)).parent_path();
      WriteSceneGt((scene_dir / "scene_gt_true.json").string(), gt.true_gt.at(si));
      WriteFileAtomic((scene_dir / "scene_gt_error.json").string(), gt.errors.at(si).dump(1) + "\n");
      WriteSceneGtCovariance((scene_dir / "scene_gt_cov.json").string(), gt.covariances.at(si));
    }
    const std::vector<TestTarget> t = EnumerateTestTargets(obj, split.scenes[obj].gt, split.scenes[obj].gt_info);
    split.targets.insert(split.targets.end(), t.begin(), t.end());
    split.scenes.erase(obj);
  }
}

// rig.json (the layout, the noise, the protocol, the sensors, every image's record, the calibration), the
// cameras and the targets files of every split.
TurntableDatasetSummary TurntableCollector::WriteRig() {
  TurntableDatasetSummary summary;
  Json rig = Json::object();
  rig["format"] = "dlppf-rig-1";
  rig["frames"] = "base = robot base (world), z up; T_a_b maps points from b to a; mm; 4x4 row-major";
  rig["T_base_table"] = PoseToJson(opt_.layout.T_base_table);
  rig["T_base_cam_top"] = PoseToJson(opt_.layout.T_base_cam_top);
  rig["T_flange_cam_hand"] = PoseToJson(opt_.layout.T_flange_cam_hand);
  rig["turntable_radius_mm"] = opt_.layout.turntable_radius_mm;
  rig["noise"] = {{"robot_translation_sigma_mm", opt_.noise.robot_translation_sigma_mm},
                  {"robot_rotation_sigma_deg", opt_.noise.robot_rotation_sigma_deg},
                  {"turntable_offset_deg", opt_.noise.turntable_offset_deg},
                  {"turntable_sigma_deg", opt_.noise.turntable_sigma_deg}};
  rig["placement_noise"] = {{"sigma_mm", opt_.placement_sigma_mm}, {"sigma_deg", opt_.placement_sigma_deg}};
  rig["protocol"] = {{"object_set", opt_.object_set}, {"objects", opt_.objects}, {"steps", opt_.steps},
                     {"step_deg", opt_.step_deg}, {"repeats", opt_.repeats}, {"distances_mm", opt_.distances_mm},
                     {"occluders", opt_.occluders}, {"seed", opt_.seed}};
  rig["sensors"] = {{"top", RcVisardDepth(opt_.top_mode).name}, {"hand", D435Depth(opt_.hand_mode).name},
                    {"depth_model", opt_.sgbm_stereo ? "ir-pair+sgbm" : "analytic"}};
  Json split_json = Json::object();
  std::vector<std::vector<TestTarget>> all_targets;
  for (SplitState& split : splits_) {
    std::sort(split.targets.begin(), split.targets.end(), [](const TestTarget& a, const TestTarget& b) {
      return std::tie(a.scene_id, a.im_id, a.obj_id) < std::tie(b.scene_id, b.im_id, b.obj_id);
    });
    WriteTestTargets((fs::path(out_dir_) / ("test_targets_bop19_" + split.name + ".json")).string(), split.targets);
    all_targets.push_back(split.targets);
    // The paper's protocol scores the turntable's target only (one instance per image): a second
    // targets file without the occluders, for `dlppf eval --targets`.
    std::vector<TestTarget> turntable;
    for (const TestTarget& t : split.targets)
      if (t.obj_id == t.scene_id) turntable.push_back({t.scene_id, t.im_id, t.obj_id, 1});
    WriteTestTargets((fs::path(out_dir_) / ("test_targets_turntable_" + split.name + ".json")).string(), turntable);
    CameraInfo ci;
    ci.intrinsics = split.K;
    ci.depth_scale = opt_.depth_scale;
    if (split.depth_decimation > 1) ci.depth_decimation = split.depth_decimation;
    WriteCameraInfo(paths_.SplitCameraJson(split.name), ci);
    split_json[split.name] = {{"images", split.images}};
    summary.splits.push_back(split.name);
    for (const auto& [obj, tp] : split.target_points) summary.target_points[split.name][obj] = tp.first / tp.second;
  }
  rig["splits"] = split_json;
  WriteDefaultTestTargets(out_dir_, all_targets);
  if (calibrated_) {
    rig["calibration"] = {{"dir", opt_.calibration_dir},
                          {"T_flange_cam_hand", PoseToJson(chain_.T_flange_cam)},
                          {"T_base_table", PoseToJson(chain_.T_base_table)},
                          {"encoder_offset_deg", chain_.encoder_offset_rad * 180.0 / M_PI},
                          {"T_base_cam_top", PoseToJson(chain_.T_base_cam_top)},
                          {"placements", calibration_json_}};
    for (auto& [name, acc] : gt_error_) {
      TurntableDatasetSummary::GtError e = acc.first;
      e.mean_te_mm /= std::max(1, acc.second);
      e.mean_re_deg /= std::max(1, acc.second);
      summary.gt_error[name] = e;
    }
  }
  WriteFileAtomic((fs::path(out_dir_) / "rig.json").string(), rig.dump(1) + "\n");
  summary.samples_per_split = opt_.objects.size() * opt_.steps * opt_.repeats;
  return summary;
}

TurntableDatasetSummary CollectInto(const std::string& out_dir, const TurntableProtocolOptions& opt,
                                    const std::function<void(const ProtocolProgress&)>& progress) {
  TurntableCollector collector(out_dir, opt, progress);
  return collector.Run();
}

}  // namespace

}  // namespace dlppf
