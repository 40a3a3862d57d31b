#include "src/rig/protocol.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "datasets/json_util.h"
#include "datasets/visibility.h"
#include "calibration/calibration.h"
#include "calibration/io.h"
#include "src/core/mesh.h"
#include "src/core/error.h"
#include "src/core/pose_json.h"
#include "src/core/file_io.h"
#include "src/rig/collect.h"
#include "src/rig/recording_dataset.h"

namespace dlppf {
namespace fs = std::filesystem;
namespace {

namespace ju = json_util;
using ju::Json;

uint64_t Mix(uint64_t a, uint64_t b) {
  uint64_t z = a + 0x9E3779B97F4A7C15ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// A seed per (what, object, step, repeat, camera), independent of the order of the loops.
uint64_t SampleSeed(uint64_t seed, int what, int obj, int step, int repeat, int camera) {
  uint64_t s = Mix(seed, static_cast<uint64_t>(what));
  for (int v : {obj, step, repeat, camera}) s = Mix(s, static_cast<uint64_t>(v + 1000));
  return s;
}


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

std::vector<int> ProtocolOccluders(uint64_t seed, int obj, int count, const std::string& object_set) {
  std::vector<int> others;
  for (int id : ObjectSet::Get(object_set).Ids())
    if (id != obj) others.push_back(id);
  std::mt19937_64 rng(SampleSeed(seed, 1, obj, 0, 0, 0));
  std::shuffle(others.begin(), others.end(), rng);
  others.resize(std::min<size_t>(others.size(), static_cast<size_t>(std::max(0, count))));
  return others;
}

std::vector<SimWorld::PlacedObject> PlaceTurntableScene(SimWorld* world_ptr, int obj, const std::vector<int>& occluders,
                                                        uint64_t seed, double placement_sigma_mm, double placement_sigma_deg) {
  SimWorld& world = *world_ptr;
  world.RemoveObjects();
  const CatalogueEntry& entry = world.object_set().Lookup(obj);
  const double disc_r = world.layout().turntable_radius_mm;
  // The target stands upright at the turntable's centre (its box bottom on the disc), as well as the
  // person placing it manages.
  const Pose T_table_target_nominal = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0.5 * entry.size_mm.z()});
  std::mt19937_64 noise_rng(SampleSeed(seed, 7, obj, 0, 0, 0));
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double yaw = placement_sigma_deg * M_PI / 180.0 * gauss(noise_rng);
  const double dx = placement_sigma_mm * gauss(noise_rng), dy = placement_sigma_mm * gauss(noise_rng);
  world.AddObject(obj, T_table_target_nominal * MakePose(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(), {dx, dy, 0}),
                  true, 0);
  const double r_target = 0.5 * std::hypot(entry.size_mm.x(), entry.size_mm.y());
  std::mt19937_64 place_rng(SampleSeed(seed, 2, obj, 0, 0, 0));
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (size_t k = 0; k < occluders.size(); ++k) {
    const int occ = occluders[k];
    const CatalogueEntry& oe = world.object_set().Lookup(occ);
    const double r_occ = 0.5 * std::hypot(oe.size_mm.x(), oe.size_mm.y());
    // Towards the far camera (the robot side, -x) and spread around it, just clear of the target.
    const double a = M_PI + (k - 0.5 * (occluders.size() - 1)) * 1.1 + 0.3 * (uni(place_rng) - 0.5);
    const double r = r_target + r_occ + 10.0;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(2 * M_PI * uni(place_rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const bool on_disc = r + r_occ <= disc_r + 0.25 * r_occ;
    if (on_disc) {
      world.AddObject(occ, MakePose(R, {r * std::cos(a), r * std::sin(a), 0.5 * oe.size_mm.z()}), true, static_cast<int>(k) + 1);
    } else {  // on the table, beside the turntable
      const Eigen::Vector3d c = world.layout().T_base_table.translation();
      const double rr = disc_r + r_occ + 10.0;
      world.AddObject(occ, MakePose(R, {c.x() + rr * std::cos(a), c.y() + rr * std::sin(a), 0.5 * oe.size_mm.z()}),
                      false, static_cast<int>(k) + 1);
    }
  }
  std::vector<SimWorld::PlacedObject> placed = world.objects();
  std::sort(placed.begin(), placed.end(), [](const auto& a, const auto& b) { return a.gt_index < b.gt_index; });
  return placed;
}

LightOptions RandomizedLight(uint64_t seed) {
  LightOptions light;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  light.position_world += Eigen::Vector3d(400 * u(rng), 400 * u(rng), 300 * u(rng));
  light.ambient = 0.3 + 0.1 * u(rng);
  light.diffuse = 0.75 + 0.15 * u(rng);
  return light;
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

TurntableDatasetSummary CollectInto(const std::string& out_dir, const TurntableProtocolOptions& opt,
                                    const std::function<void(const ProtocolProgress&)>& progress) {
  const BopPaths paths(out_dir);

  SimWorld world(opt.layout, opt.mesh_cell_mm, opt.object_set);
  SimRobot robot(opt.noise, opt.seed);
  SimTurntable turntable(&world, opt.noise, opt.seed);
  SimStereoCamera top("top", &world, RcVisardDepth(opt.top_mode), 2, [&]() { return opt.layout.T_base_cam_top; });
  const Pose T_flange_cam = opt.layout.T_flange_cam_hand;
  SimStereoCamera hand("hand", &world, D435Depth(opt.hand_mode), 2, [&]() { return robot.TruePose() * T_flange_cam; });
  // Depths beyond what a 16-bit PNG holds at depth_scale are dropped by the sensors (not written wrong).
  for (SimStereoCamera* cam : {&top, &hand}) cam->ClampMaxRange(65535.0 * opt.depth_scale);
  top.SetUseSgbm(opt.sgbm_stereo);
  hand.SetUseSgbm(opt.sgbm_stereo);

  // Splits: the top view, then one per working distance.
  std::vector<SplitState> splits(1 + opt.distances_mm.size());
  splits[0].name = "test_top";
  splits[0].K = top.RgbIntrinsics();
  for (size_t i = 0; i < opt.distances_mm.size(); ++i) {
    splits[i + 1].name = HandSplitName(opt.distances_mm[i]);
    splits[i + 1].distance_mm = opt.distances_mm[i];
    splits[i + 1].K = hand.RgbIntrinsics();
    splits[i + 1].depth_decimation = D435Depth(opt.hand_mode).decimation;
  }
  for (size_t i = 0; i < splits.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (splits[i].name == splits[j].name) ThrowError("", "distances", "two distances give split " + splits[i].name);
    }
  }

  // The calibrated rig, when the GT is to come from calibration.
  const bool calibrated = !opt.calibration_dir.empty();
  Pose cal_T_flange_cam, cal_T_base_table, cal_T_base_cam_top;
  double cal_offset = 0.0;
  // The calibrations' covariances, for each GT pose's (scene_gt_cov.json); the robot's repeatability is
  // the simulator's own (its reported flange pose is what the chain uses).
  GtChainUncertainty chain;
  if (calibrated) {
    const fs::path d(opt.calibration_dir);
    cal_T_flange_cam = ReadHandEyeCalibration((d / "hand_eye_result.json").string());
    ReadTurntableCalibration((d / "turntable_result.json").string(), &cal_T_base_table, &cal_offset);
    cal_T_base_cam_top = ReadTopCameraCalibration((d / "top_camera_result.json").string());
    chain.T_flange_cam = cal_T_flange_cam;
    chain.hand_eye_covariance = ReadCalibrationCovariance((d / "hand_eye_result.json").string(), "hand-eye");
    chain.T_base_table = cal_T_base_table;
    chain.encoder_offset_rad = cal_offset;
    chain.turntable_covariance = ReadCalibrationCovariance((d / "turntable_result.json").string(), "turntable");
    chain.T_base_cam_top = cal_T_base_cam_top;
    chain.top_camera_covariance = ReadCalibrationCovariance((d / "top_camera_result.json").string(), "top-camera");
    chain.flange_covariance = RobotRepeatabilityCovariance(opt.noise.robot_rotation_sigma_deg, opt.noise.robot_translation_sigma_mm);
    if (splits.size() < 2) ThrowError("", "calibration_dir", "the calibrated GT needs an eye-in-hand split (a distance)");
  }
  Json calibration_json = Json::object();

  // Objects used: the targets and, per target, its occluders (other catalogue ids, chosen per seed).
  std::map<int, std::vector<int>> occluders_of;
  std::set<int> used(opt.objects.begin(), opt.objects.end());
  for (int obj : opt.objects) {
    const std::vector<int> others = ProtocolOccluders(opt.seed, obj, opt.occluders, opt.object_set);
    occluders_of[obj] = others;
    used.insert(others.begin(), others.end());
  }
  CatalogueOptions cat;
  cat.cell_size_mm = opt.mesh_cell_mm;
  world.object_set().Export(out_dir, cat, std::vector<int>(used.begin(), used.end()));

  const size_t total = opt.objects.size() * opt.steps * opt.repeats * splits.size();
  std::map<std::string, std::pair<TurntableDatasetSummary::GtError, int>> summary_gt_error;
  size_t done = 0;

  for (int obj : opt.objects) {
    const CatalogueEntry& entry = world.object_set().Lookup(obj);
    const std::vector<SimWorld::PlacedObject> placed =
        PlaceTurntableScene(&world, obj, occluders_of[obj], opt.seed, opt.placement_sigma_mm, opt.placement_sigma_deg);
    // Per image of this object: what the calibrated GT chain needs, and the placement views.
    struct ImageRecord {
      size_t split;
      int im_id;
      Pose T_base_flange_commanded;
      double reading;
    };
    std::vector<ImageRecord> image_records;
    std::vector<PlacementView> placement_views;

    for (int step = 0; step < opt.steps; ++step) {
      turntable.Reseed(SampleSeed(opt.seed, 3, obj, step, 0, 0));
      turntable.RotateTo(step * opt.step_deg * M_PI / 180.0);
      const Pose T_base_target = world.T_base_obj(placed[0]);
      const double z_top = T_base_target.translation().z() + 0.5 * entry.size_mm.z();
      const Eigen::Vector3d top_point(T_base_target.translation().x(), T_base_target.translation().y(), z_top);
      for (int rep = 0; rep < opt.repeats; ++rep) {
        const int im_id = step * opt.repeats + rep;
        for (size_t si = 0; si < splits.size(); ++si) {
          SplitState& split = splits[si];
          const uint64_t cam_seed = SampleSeed(opt.seed, 4, obj, step, rep, static_cast<int>(si));
          SimStereoCamera& cam = si == 0 ? top : hand;
          Json record = {{"scene_id", obj}, {"im_id", im_id}};
          if (si > 0) {
            // The eye-in-hand camera at the working distance, measured to the target's highest point.
            const double d = opt.distances_mm[si - 1];
            const Eigen::Vector3d c = opt.layout.T_base_table.translation();
            const Pose T_base_cam_desired = ProtocolHandView(Eigen::Vector3d(c.x(), c.y(), z_top), top_point, d,
                                                             opt.far_view_tilt_deg, opt.close_distance_mm);
            robot.Reseed(SampleSeed(opt.seed, 5, obj, step, rep, static_cast<int>(si)));
            robot.MoveTo(T_base_cam_desired * T_flange_cam.inverse());
            record["T_base_flange_commanded"] = PoseToJson(robot.CurrentPose());
            record["T_base_flange_true"] = PoseToJson(robot.TruePose());
            record["working_distance_mm"] = d;
          }
          cam.SetSeed(cam_seed);
          LightOptions light;
          if (opt.randomize_light) {
            light = RandomizedLight(SampleSeed(opt.seed, 6, obj, step, rep, static_cast<int>(si)));
          }
          cam.SetLight(light);
          const Pose T_base_cam = cam.CurrentPose();
          const RgbdFrame frame = cam.Capture();
          const Pose T_cam_base = T_base_cam.inverse();
          // BOP holds one K per image: depth registered to colour, as librealsense's align gives it.
          const DepthImage depth_on_rgb = DepthOnColorGrid(frame);

          WriteRgb(paths.RgbPath(split.name, obj, im_id), frame.rgb);
          WriteDepthPng(paths.DepthPath(split.name, obj, im_id), depth_on_rgb, opt.depth_scale);
          SceneAnnotations& scene = split.scenes[obj];
          SceneCamera sc;
          sc.cam_K = frame.K.K();
          sc.depth_scale = opt.depth_scale;
          sc.cam_R_w2c = T_cam_base.linear();
          sc.cam_t_w2c = T_cam_base.translation();
          scene.cameras[im_id] = sc;
          const PinholeIntrinsics big = BigCanvasIntrinsics(frame.K);
          std::vector<GtInstance>& gts = scene.gt[im_id];
          std::vector<GtInfo>& infos = scene.gt_info[im_id];
          for (const SimWorld::PlacedObject& o : placed) {
            const Pose T_cam_obj = T_cam_base * world.T_base_obj(o);
            gts.push_back(GtInstance::FromPose(o.obj_id, T_cam_obj));
            const ObjectModel& model = world.Model(o.obj_id);
            const auto window = ProjectedWindow(model.info.min, model.info.min + model.info.size, T_cam_obj, big);
            const DepthImage depth_big = RenderInstanceDepth(world.scene(), o.instance, big, T_base_cam, window);
            MaskImage mask, mask_visib;
            infos.push_back(ComputeGtInfo(depth_on_rgb, depth_big, frame.K, opt.gt_delta_mm, &mask, &mask_visib));
            if (opt.write_masks) {
              WriteMask(paths.MaskPath(split.name, obj, im_id, o.gt_index), mask);
              WriteMask(paths.MaskVisibPath(split.name, obj, im_id, o.gt_index), mask_visib);
            }
            if (o.gt_index == 0) {
              // Measured points on the target: depth pixels on the sensor's own grid whose centre falls
              // in the visible mask.
              auto& tp = split.target_points[obj];
              tp.first += MeasuredPointsInMask(frame, mask_visib);
              tp.second += 1;
            }
          }
          if (calibrated) {
            image_records.push_back({si, im_id, si > 0 ? robot.CurrentPose() : Pose::Identity(), turntable.Angle()});
            if (si > 0 && rep == 0) {
              // The measured points near the turntable, for the placement calibration.
              placement_views.push_back(PlacementViewOnDisc(frame, robot.CurrentPose(), turntable.Angle(), cal_T_flange_cam,
                                                            cal_T_base_table, cal_offset, opt.layout.turntable_radius_mm));
            }
          }
          record["T_base_cam_true"] = PoseToJson(T_base_cam);
          record["turntable_reading_deg"] = turntable.Angle() * 180.0 / M_PI;
          record["turntable_true_deg"] = world.turntable_angle() * 180.0 / M_PI;
          Json objs = Json::array();
          for (const SimWorld::PlacedObject& o : placed) {
            objs.push_back({{"gt_index", o.gt_index}, {"obj_id", o.obj_id}, {"on_turntable", o.on_turntable},
                            {"T_base_obj_true", PoseToJson(world.T_base_obj(o))}});
          }
          record["objects"] = objs;
          split.images.push_back(record);
          if (progress) progress({++done, total});
        }
      }
    }
    // The calibrated GT: the target's placement from its eye-in-hand views, then every instance's GT
    // from the calibrated chain (objects other than the target keep their true placement: only the
    // target is calibrated), the true GT and the error kept beside it.
    std::map<size_t, SceneGt> true_gt;
    std::map<size_t, Json> gt_errors;
    std::map<size_t, SceneGtCovariance> gt_covs;
    if (calibrated) {
      const PointCloud model = SampleSurfaceUniform(world.Model(obj).mesh, 20000, SampleSeed(opt.seed, 8, obj, 0, 0, 0));
      // The placement's prior: upright at the disc's centre (where the person meant to put it).
      const Pose T_table_target_nominal = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0.5 * entry.size_mm.z()});
      const PlacementResult pl =
          CalibratePlacement(placement_views, model, T_table_target_nominal, cal_T_flange_cam, cal_T_base_table, cal_offset,
                             20.0, PlacementUpstreamCovariance(chain.hand_eye_covariance, chain.turntable_covariance));
      GtChainUncertainty target_chain = chain;
      target_chain.T_table_obj = pl.T_table_obj;
      target_chain.placement_covariance_measurement = pl.covariance_measurement;
      target_chain.placement_d_upstream = pl.d_upstream;
      const PoseError pe = ComparePoses(pl.T_table_obj, placed[0].T_placement);
      calibration_json[std::to_string(obj)] = {{"T_table_obj_calibrated", PoseToJson(pl.T_table_obj)},
                                               {"T_table_obj_true", PoseToJson(placed[0].T_placement)},
                                               {"placement_error_mm", pe.translation_mm},
                                               {"placement_error_deg", pe.rotation_deg},
                                               {"placement_rms_mm", pl.stats.rms}};
      for (const ImageRecord& r : image_records) {
        SplitState& split = splits[r.split];
        std::vector<GtInstance>& gts = split.scenes[obj].gt[r.im_id];
        true_gt[r.split][r.im_id] = gts;
        Json errs = Json::array();
        std::vector<GtCovariance> covs;
        for (size_t k = 0; k < placed.size(); ++k) {
          const SimWorld::PlacedObject& o = placed[k];
          const Pose T_base_cam = r.split == 0 ? cal_T_base_cam_top : r.T_base_flange_commanded * cal_T_flange_cam;
          Pose T_base_obj;
          if (o.on_turntable) {
            T_base_obj = TableToBase(cal_T_base_table, r.reading, cal_offset) * (o.gt_index == 0 ? pl.T_table_obj : o.T_placement);
          } else {
            T_base_obj = o.T_placement;
          }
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
            auto& ge = summary_gt_error[split.name];
            ge.first.mean_te_mm += e.translation_mm;
            ge.first.mean_re_deg += e.rotation_deg;
            ge.first.max_te_mm = std::max(ge.first.max_te_mm, e.translation_mm);
            ge.first.max_re_deg = std::max(ge.first.max_re_deg, e.rotation_deg);
            ++ge.second;
          }
          gts[k] = GtInstance::FromPose(o.obj_id, T_cam_obj);
        }
        gt_errors[r.split][std::to_string(r.im_id)] = errs;
        gt_covs[r.split][r.im_id] = covs;
      }
    }
    // The object's scene is complete in every split: write its annotations.
    for (size_t si = 0; si < splits.size(); ++si) {
      SplitState& split = splits[si];
      WriteScene(paths, split.name, obj, split.scenes[obj]);
      if (calibrated) {
        const fs::path scene_dir = fs::path(paths.SceneGtJson(split.name, obj)).parent_path();
        WriteSceneGt((scene_dir / "scene_gt_true.json").string(), true_gt[si]);
        WriteFileAtomic((scene_dir / "scene_gt_error.json").string(), gt_errors[si].dump(1) + "\n");
        WriteSceneGtCovariance((scene_dir / "scene_gt_cov.json").string(), gt_covs[si]);
      }
      const std::vector<TestTarget> t = EnumerateTestTargets(obj, split.scenes[obj].gt, split.scenes[obj].gt_info);
      split.targets.insert(split.targets.end(), t.begin(), t.end());
      split.scenes.erase(obj);
    }
  }

  TurntableDatasetSummary summary;
  Json rig = Json::object();
  rig["format"] = "dlppf-rig-1";
  rig["frames"] = "base = robot base (world), z up; T_a_b maps points from b to a; mm; 4x4 row-major";
  rig["T_base_table"] = PoseToJson(opt.layout.T_base_table);
  rig["T_base_cam_top"] = PoseToJson(opt.layout.T_base_cam_top);
  rig["T_flange_cam_hand"] = PoseToJson(opt.layout.T_flange_cam_hand);
  rig["turntable_radius_mm"] = opt.layout.turntable_radius_mm;
  rig["noise"] = {{"robot_translation_sigma_mm", opt.noise.robot_translation_sigma_mm},
                  {"robot_rotation_sigma_deg", opt.noise.robot_rotation_sigma_deg},
                  {"turntable_offset_deg", opt.noise.turntable_offset_deg},
                  {"turntable_sigma_deg", opt.noise.turntable_sigma_deg}};
  rig["placement_noise"] = {{"sigma_mm", opt.placement_sigma_mm}, {"sigma_deg", opt.placement_sigma_deg}};
  rig["protocol"] = {{"object_set", opt.object_set}, {"objects", opt.objects}, {"steps", opt.steps}, {"step_deg", opt.step_deg},
                     {"repeats", opt.repeats}, {"distances_mm", opt.distances_mm}, {"occluders", opt.occluders},
                     {"seed", opt.seed}};
  rig["sensors"] = {{"top", RcVisardDepth(opt.top_mode).name}, {"hand", D435Depth(opt.hand_mode).name},
                    {"depth_model", opt.sgbm_stereo ? "ir-pair+sgbm" : "analytic"}};
  Json split_json = Json::object();
  std::vector<std::vector<TestTarget>> all_targets;
  for (SplitState& split : splits) {
    std::sort(split.targets.begin(), split.targets.end(), [](const TestTarget& a, const TestTarget& b) {
      return std::tie(a.scene_id, a.im_id, a.obj_id) < std::tie(b.scene_id, b.im_id, b.obj_id);
    });
    WriteTestTargets((fs::path(out_dir) / ("test_targets_bop19_" + split.name + ".json")).string(),
                     split.targets);
    all_targets.push_back(split.targets);
    // The paper's protocol scores the turntable's target only (one instance per image): a second
    // targets file without the occluders, for `dlppf eval --targets`.
    std::vector<TestTarget> turntable;
    for (const TestTarget& t : split.targets)
      if (t.obj_id == t.scene_id) turntable.push_back({t.scene_id, t.im_id, t.obj_id, 1});
    WriteTestTargets((fs::path(out_dir) / ("test_targets_turntable_" + split.name + ".json")).string(), turntable);
    CameraInfo ci;
    ci.intrinsics = split.K;
    ci.depth_scale = opt.depth_scale;
    if (split.depth_decimation > 1) ci.depth_decimation = split.depth_decimation;
    WriteCameraInfo(paths.SplitCameraJson(split.name), ci);
    split_json[split.name] = {{"images", split.images}};
    summary.splits.push_back(split.name);
    for (const auto& [obj, tp] : split.target_points) summary.target_points[split.name][obj] = tp.first / tp.second;
  }
  rig["splits"] = split_json;
  WriteDefaultTestTargets(out_dir, all_targets);
  if (calibrated) {
    rig["calibration"] = {{"dir", opt.calibration_dir},
                          {"T_flange_cam_hand", PoseToJson(cal_T_flange_cam)},
                          {"T_base_table", PoseToJson(cal_T_base_table)},
                          {"encoder_offset_deg", cal_offset * 180.0 / M_PI},
                          {"T_base_cam_top", PoseToJson(cal_T_base_cam_top)},
                          {"placements", calibration_json}};
    for (auto& [name, acc] : summary_gt_error) {
      TurntableDatasetSummary::GtError e = acc.first;
      e.mean_te_mm /= std::max(1, acc.second);
      e.mean_re_deg /= std::max(1, acc.second);
      summary.gt_error[name] = e;
    }
  }
  WriteFileAtomic((fs::path(out_dir) / "rig.json").string(), rig.dump(1) + "\n");
  summary.samples_per_split = opt.objects.size() * opt.steps * opt.repeats;
  return summary;
}

}  // namespace

}  // namespace dlppf
