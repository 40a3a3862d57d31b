#include "src/rig/recording_dataset.h"

#include <cmath>
#include <filesystem>
#include <set>

#include "calibration/io.h"
#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/mesh.h"
#include "src/core/ply.h"
#include "src/core/point_cloud.h"
#include "src/rig/protocol.h"
#include "src/rig/recorded.h"

namespace dlppf {

namespace fs = std::filesystem;

std::string RecordingDatasetOptions::Check() const {
  if (recording_dir.empty() || calibration_dir.empty() || models_dir.empty())
    return "the recording, calibration and models folders are required";
  if (!(depth_scale > 0 && depth_scale <= 10)) return "depth_scale must be in (0, 10] mm per unit";
  if (!(disc_radius_mm > 10 && disc_radius_mm < 2000)) return "disc_radius_mm must be in (10, 2000)";
  if (!(placement_max_distance_mm > 0 && placement_max_distance_mm <= 100))
    return "placement_max_distance_mm must be in (0, 100]";
  return "";
}

namespace {

// The split a frame goes to: the top view, or the eye-in-hand view at its distance.
std::string SplitOf(const RecordedFrameInfo& f) {
  return f.camera == "top" ? std::string("test_top") : HandSplitName(*f.distance_mm);
}

}  // namespace

PlacementView PlacementViewOnDisc(const RgbdFrame& frame, const Pose& T_base_flange, double reading_rad,
                                  const Pose& T_flange_cam, const Pose& T_base_table, double encoder_offset_rad,
                                  double disc_radius_mm) {
  PlacementView v;
  v.T_base_flange = T_base_flange;
  v.reading_rad = reading_rad;
  const PointCloud cloud = DepthToPointCloud(frame.depth, DepthIntrinsics(frame), /*organized=*/false);
  const Pose T_table_cam = TableToBase(T_base_table, reading_rad, encoder_offset_rad).inverse() * T_base_flange * T_flange_cam;
  for (const Eigen::Vector3f& p : cloud.points) {
    const Eigen::Vector3d q = T_table_cam * p.cast<double>();
    if (q.head<2>().norm() < disc_radius_mm && q.z() > 1.0) v.cloud_cam.points.push_back(p);
  }
  return v;
}

RecordingDatasetSummary WriteDatasetFromRecording(const std::string& out_dir, const RecordingDatasetOptions& o) {
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "from-recording options", e);
  const std::shared_ptr<RecordedSession> rec = RecordedSession::Open(o.recording_dir);
  const std::string captures = (fs::path(o.recording_dir) / "captures.json").string();
  if (!rec->protocol())
    ThrowError(captures, "protocol", "not a recording of dlppf collect (no protocol): the frames' objects and steps are unknown");
  const RecordingProtocol& p = *rec->protocol();
  if (!p.complete) ThrowError(captures, "protocol.complete", "the collection was interrupted: finish it with dlppf collect --resume");

  // Every frame is checked before anything is written.
  bool has_top = false;
  for (size_t i = 0; i < rec->frames().size(); ++i) {
    const RecordedFrameInfo& f = rec->frames()[i];
    const std::string w = "frames[" + std::to_string(i) + "]";
    if (f.camera != "top" && f.camera != "hand") ThrowError(captures, w + ".camera", "expected top or hand, got '" + f.camera + "'");
    if (!f.obj_id || !f.step || !f.repeat) ThrowError(captures, w, "obj_id, step and repeat are required");
    if (!f.turntable_angle_rad) ThrowError(captures, w + ".turntable_angle_deg", "the encoder reading is required");
    if (*f.step >= p.steps || *f.repeat >= p.repeats) ThrowError(captures, w, "step or repeat outside the protocol's");
    if (f.camera == "hand" && (!f.T_base_flange || !f.distance_mm))
      ThrowError(captures, w, "an eye-in-hand frame needs T_base_flange and distance_mm");
    has_top = has_top || f.camera == "top";
  }
  const fs::path cal(o.calibration_dir);
  const Pose T_flange_cam = ReadHandEyeCalibration((cal / "hand_eye_result.json").string());
  Pose T_base_table;
  double offset = 0.0;
  ReadTurntableCalibration((cal / "turntable_result.json").string(), &T_base_table, &offset);
  const Pose T_base_cam_top = has_top ? ReadTopCameraCalibration((cal / "top_camera_result.json").string()) : Pose::Identity();
  // models_dir is the folder of models_info.json and the PLYs, as --models is everywhere.
  const std::string info_path = (fs::path(o.models_dir) / "models_info.json").string();
  const ModelsInfo infos = ReadModelsInfo(info_path);
  std::map<int, TriangleMesh> meshes;
  for (int obj : p.objects) {
    if (!infos.count(obj)) ThrowError(info_path, "", "object " + std::to_string(obj) + " of the recording is not in models_info.json");
    const std::string ply = (fs::path(o.models_dir) / ("obj_" + Id6(obj) + ".ply")).string();
    if (!FileExists(ply)) ThrowError(ply, "", "the model of object " + std::to_string(obj) + " is missing");
    meshes[obj] = ReadPly(ply);
  }

  RecordingDatasetSummary summary;
  // The placement of each object on the disc, from its eye-in-hand views (the first repeat of every
  // step, at every distance).
  for (int obj : p.objects) {
    std::vector<PlacementView> views;
    for (size_t i = 0; i < rec->frames().size(); ++i) {
      const RecordedFrameInfo& f = rec->frames()[i];
      if (f.camera != "hand" || *f.obj_id != obj || *f.repeat != 0) continue;
      PlacementView v = PlacementViewOnDisc(rec->LoadFrame(i), *f.T_base_flange, *f.turntable_angle_rad, T_flange_cam,
                                            T_base_table, offset, o.disc_radius_mm);
      if (!v.cloud_cam.points.empty()) views.push_back(std::move(v));
    }
    if (views.empty())
      ThrowError(captures, "object " + std::to_string(obj),
                 "no eye-in-hand view sees anything above the disc: the placement cannot be calibrated");
    const ModelInfo& mi = infos.at(obj);
    // The prior: upright at the disc's centre (where the person meant to put it), the box's bottom on
    // the disc.
    const Eigen::Vector3d centre = mi.min + 0.5 * mi.size;
    const Pose nominal = MakePose(Eigen::Matrix3d::Identity(), {-centre.x(), -centre.y(), -mi.min.z()});
    const PointCloud model = SampleSurfaceUniform(meshes.at(obj), 20000, o.seed + static_cast<uint64_t>(obj));
    summary.placements[obj] =
        CalibratePlacement(views, model, nominal, T_flange_cam, T_base_table, offset, o.placement_max_distance_mm);
  }

  // The dataset: models, then every frame into its split, with the calibrated GT.
  const BopPaths paths(out_dir);
  MakeDirectories(paths.ModelsDir());
  for (int obj : p.objects) fs::copy_file(fs::path(o.models_dir) / ("obj_" + Id6(obj) + ".ply"), paths.ModelPly(obj));
  ModelsInfo used;
  for (int obj : p.objects) used[obj] = infos.at(obj);
  WriteModelsInfo(paths.ModelsInfo(), used);
  // BOP's eval models (models_eval/ beside models/), where the objects' folder has them: each
  // recorded object's PLY and its own models_info entry.
  const fs::path eval_dir = fs::path(o.models_dir).parent_path() / "models_eval";
  if (fs::exists(eval_dir / "models_info.json")) {
    const ModelsInfo eval_infos = ReadModelsInfo((eval_dir / "models_info.json").string());
    ModelsInfo eval_used;
    for (int obj : p.objects) {
      const fs::path ply = eval_dir / ("obj_" + Id6(obj) + ".ply");
      if (!eval_infos.count(obj) || !fs::exists(ply)) continue;
      MakeDirectories(paths.ModelsDir("eval"));
      fs::copy_file(ply, paths.ModelPly(obj, "eval"));
      eval_used[obj] = eval_infos.at(obj);
    }
    if (!eval_used.empty()) WriteModelsInfo(paths.ModelsInfo("eval"), eval_used);
  }

  std::map<std::string, std::map<int, SceneAnnotations>> scenes;  // split -> scene (object) -> annotations
  std::map<std::string, CameraInfo> cameras;
  for (size_t i = 0; i < rec->frames().size(); ++i) {
    const RecordedFrameInfo& f = rec->frames()[i];
    const std::string split = SplitOf(f);
    const int obj = *f.obj_id, im_id = *f.step * p.repeats + *f.repeat;
    const RgbdFrame frame = rec->LoadFrame(i);
    const Pose T_base_cam = f.camera == "top" ? T_base_cam_top : *f.T_base_flange * T_flange_cam;
    const Pose T_base_obj = TableToBase(T_base_table, *f.turntable_angle_rad, offset) * summary.placements.at(obj).T_table_obj;
    const Pose T_cam_base = T_base_cam.inverse();
    WriteRgb(paths.RgbPath(split, obj, im_id), frame.rgb);
    WriteDepthPng(paths.DepthPath(split, obj, im_id), DepthOnColorGrid(frame), o.depth_scale);
    SceneAnnotations& scene = scenes[split][obj];
    SceneCamera sc;
    sc.cam_K = frame.K.K();
    sc.depth_scale = o.depth_scale;
    sc.cam_R_w2c = T_cam_base.linear();
    sc.cam_t_w2c = T_cam_base.translation();
    scene.cameras[im_id] = sc;
    scene.gt[im_id] = {GtInstance::FromPose(obj, T_cam_base * T_base_obj)};
    CameraInfo ci;
    ci.intrinsics = frame.K;
    ci.depth_scale = o.depth_scale;
    const PinholeIntrinsics& Kd = DepthIntrinsics(frame);
    if (Kd.width != frame.K.width && Kd.width > 0 && frame.K.width % Kd.width == 0)
      ci.depth_decimation = frame.K.width / Kd.width;
    cameras[split] = ci;
    ++summary.images;
  }
  for (const auto& [split, by_scene] : scenes) {
    for (const auto& [obj, scene] : by_scene) WriteScene(paths, split, obj, scene);
    WriteCameraInfo(paths.SplitCameraJson(split), cameras.at(split));
    summary.splits.push_back(split);
  }
  return summary;
}

}  // namespace dlppf
