// dlppf dataset check
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/preview.h"
#include "eval/gt_info.h"
#include "src/rig/recording_dataset.h"
#include "src/core/error.h"
#include "src/core/pose_json.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"
#include "tools/dlppf/server_args.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf dataset check --dataset DIR [--split test] [--models-type TYPE]\n"
    "       dlppf dataset preview DIR --out PNG [--splits a,b] [--thumb-width PX] [--im-id N]\n"
    "       dlppf dataset gt-info --dataset DIR --split S [--delta MM] [--no-masks] [--overwrite]\n"
    "       dlppf dataset from-recording --recording DIR --calibration DIR --models DIR --out DATASET\n"
    "                                    [--depth-scale MM] [--disc-radius MM] [--delta MM] [--no-masks]\n"
    "                                    [--robot-repeatability MM,DEG]\n\n"
    "Reads and validates a BOP dataset: camera.json (if present), models[_TYPE]/models_info.json and every\n"
    "model PLY it lists, and scene_camera/scene_gt/scene_gt_info of every scene of the split. Prints a\n"
    "summary; the first problem found is reported as an error (exit code 2).\n"
    "preview draws a contact sheet: one row per split, one column per scene, the first image of each\n"
    "scene with its visible masks outlined (the target green, others yellow).\n"
    "gt-info writes what a split with scene_gt but without masks lacks, as bop_toolkit's calc_gt_info.py and\n"
    "calc_gt_masks.py make it: scene_gt_info.json, mask/ and mask_visib/ (each GT instance's full model\n"
    "rendered alone at bop_toolkit's pixel centres against the image's depth; --delta: the visibility\n"
    "tolerance, 15 mm as BOP's, 5 for ITODD and PBR splits).\n"
    "from-recording makes a recording of `dlppf collect` a BOP dataset with calibrated ground truth: one\n"
    "split per camera and distance (test_top, test_hand200, ...), scene = object, image = step x repeats +\n"
    "repeat; scene_camera from the recorded flange pose x the calibrated hand-eye (or the top camera's\n"
    "calibration); scene_gt from the turntable's calibrated axis and encoder reading x the object's\n"
    "placement, calibrated from the recording's own eye-in-hand views (recording_gt.json: each placement,\n"
    "its 1-sigma and residual); scene_gt_cov.json: each GT pose's covariance from the calibrations'\n"
    "(--robot-repeatability: the arm's 1-sigma per axis, added to the eye-in-hand views'; default 0);\n"
    "masks and scene_gt_info as gt-info makes them; the targets files\n"
    "test_targets_bop19_<split>.json and test_targets_turntable_<split>.json. --calibration: the folder of\n"
    "`dlppf calibrate all`; --models: a BOP models folder of the recorded objects. Written whole or not at\n"
    "all (DATASET.partial until the end); DATASET must not exist.\n";

int FromRecording(const std::vector<std::string>& argv) {
  namespace fs = std::filesystem;
  const Args a(argv, {"recording", "calibration", "models", "out", "depth-scale", "disc-radius", "delta", "robot-repeatability"},
               {"no-masks"});
  RecordingDatasetOptions o = RecordingOptionsFromArgs(a);
  const std::string out = a.RequiredString("out");
  o.depth_scale = a.Double("depth-scale", o.depth_scale);
  o.disc_radius_mm = a.Double("disc-radius", o.disc_radius_mm);
  const std::vector<double> rep = a.DoubleList("robot-repeatability");
  if (!rep.empty()) {
    if (rep.size() != 2) ThrowError("", "--robot-repeatability", "expected MM,DEG (two numbers)");
    o.robot_sigma_mm = rep[0];
    o.robot_sigma_deg = rep[1];
  }
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "--depth-scale/--disc-radius/--robot-repeatability", e);
  GtInfoOptions g;
  g.delta_mm = a.Double("delta", g.delta_mm);
  g.write_masks = !a.Flag("no-masks");
  if (const std::string e = g.Check(); !e.empty()) ThrowError("", "--delta", e);
  if (fs::exists(out)) ThrowError(out, "--out", "exists already: choose a new folder");
  const std::string work = fs::path(out).lexically_normal().string() + ".partial";
  std::error_code ec;
  fs::remove_all(work, ec);
  try {
    const RecordingDatasetSummary s = WriteDatasetFromRecording(work, o);
    const BopPaths paths(work);
    std::vector<std::vector<TestTarget>> all_targets;
    for (const std::string& split : s.splits) {
      const GtInfoReport r = WriteSplitGtInfo(work, split, g);
      std::vector<TestTarget> targets;
      for (int scene : paths.ListScenes(split)) {
        const SceneAnnotations ann = ReadScene(paths, split, scene);
        const std::vector<TestTarget> t = EnumerateTestTargets(scene, ann.gt, ann.gt_info);
        targets.insert(targets.end(), t.begin(), t.end());
      }
      // One annotated instance per image (the turntable's target): both files hold the same targets,
      // the names dlppf estimate / eval and the sweep look for.
      WriteTestTargets((fs::path(work) / ("test_targets_bop19_" + split + ".json")).string(), targets);
      WriteTestTargets((fs::path(work) / ("test_targets_turntable_" + split + ".json")).string(), targets);
      all_targets.push_back(targets);
      std::printf("%s: %zu images of %zu scenes, %zu targets, mean visib_fract %.3f\n", split.c_str(), r.images, r.scenes,
                  targets.size(), r.mean_visib_fract);
    }
    if (WriteDefaultTestTargets(work, all_targets))
      std::printf("test_targets_bop19.json: BOP's default targets file (every split has the same targets)\n");
    nlohmann::json gt = {{"format", "dlppf-recording-gt-1"},
                         {"recording", o.recording_dir},
                         {"calibration", o.calibration_dir},
                         {"frames", "T_table_obj: the object in the disc's frame (calibration's turntable_result); mm"}};
    for (const auto& [obj, pl] : s.placements) {
      gt["placements"][std::to_string(obj)] = {
          {"T_table_obj", PoseToJson(pl.T_table_obj)},
          {"sigma_translation_mm", {pl.sigma_translation_mm.x(), pl.sigma_translation_mm.y(), pl.sigma_translation_mm.z()}},
          {"sigma_rotation_deg", {pl.sigma_rotation_deg.x(), pl.sigma_rotation_deg.y(), pl.sigma_rotation_deg.z()}},
          {"rms_mm", pl.stats.rms}};
      std::printf("object %d: placement t = (%.2f, %.2f, %.2f) mm, residual %.3f mm RMS\n", obj,
                  pl.T_table_obj.translation().x(), pl.T_table_obj.translation().y(), pl.T_table_obj.translation().z(),
                  pl.stats.rms);
    }
    WriteFileAtomic((fs::path(work) / "recording_gt.json").string(), gt.dump(1) + "\n");
    fs::rename(work, out);
  } catch (...) {
    fs::remove_all(work, ec);
    throw;
  }
  std::printf("wrote the BOP dataset %s\n", out.c_str());
  return 0;
}

}  // namespace

int RunDataset(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] == "preview") {
    if (rest.empty() || rest[0].rfind("--", 0) == 0) ThrowError("", "preview", "expected the dataset folder: dlppf dataset preview DIR --out PNG");
    const std::vector<std::string> opts(rest.begin() + 1, rest.end());
    const Args a(opts, {"out", "splits", "thumb-width", "im-id"}, {});
    PreviewOptions o;
    if (a.Has("splits")) {
      std::stringstream ss(a.String("splits", ""));
      for (std::string s; std::getline(ss, s, ',');) o.splits.push_back(s);
    }
    o.thumb_width = static_cast<int>(a.Double("thumb-width", o.thumb_width));
    o.im_id = static_cast<int>(a.Double("im-id", -1));
    const std::string problem = o.Check();
    if (!problem.empty()) ThrowError("", "--thumb-width", problem);
    const std::string out = a.RequiredString("out");
    WriteDatasetPreview(rest[0], out, o);
    std::printf("wrote %s\n", out.c_str());
    return 0;
  }
  if (argv[0] == "gt-info") {
    const Args a(rest, {"dataset", "split", "delta"}, {"no-masks", "overwrite"});
    const std::string dataset = a.RequiredString("dataset");
    if (!DirectoryExists(dataset)) ThrowError(dataset, "--dataset", "not a directory");
    GtInfoOptions o;
    o.delta_mm = a.Double("delta", o.delta_mm);
    o.write_masks = !a.Flag("no-masks");
    o.overwrite = a.Flag("overwrite");
    const std::string problem = o.Check();
    if (!problem.empty()) ThrowError("", "--delta", problem);
    const std::string split = a.RequiredString("split");
    const GtInfoReport r = WriteSplitGtInfo(dataset, split, o);
    std::printf("%s/%s: scene_gt_info%s of %zu instances in %zu images of %zu scenes, mean visib_fract %.3f\n",
                dataset.c_str(), split.c_str(), o.write_masks ? " and masks" : "", r.instances, r.images, r.scenes,
                r.mean_visib_fract);
    return 0;
  }
  if (argv[0] == "from-recording") return FromRecording(rest);
  if (argv[0] != "check")
    ThrowError("", argv[0], "unknown dataset action, expected check, preview, gt-info or from-recording");
  const Args a(rest, {"dataset", "split", "models-type"}, {});
  const BopPaths paths(a.RequiredString("dataset"));
  if (!DirectoryExists(paths.root())) ThrowError(paths.root(), "--dataset", "not a directory");
  if (FileExists(paths.CameraJson())) ReadCameraInfo(paths.CameraJson());
  const std::string type = a.String("models-type", "");
  size_t models = 0, vertices = 0;
  if (FileExists(paths.ModelsInfo(type))) {
    const ModelsInfo info = ReadModelsInfo(paths.ModelsInfo(type));
    for (const auto& kv : info) {
      const TriangleMesh mesh = ReadPly(paths.ModelPly(kv.first, type));
      vertices += mesh.vertices.size();
      ++models;
    }
  }
  size_t scenes = 0, images = 0, instances = 0;
  const std::string split = a.String("split", "");
  if (models == 0 && split.empty())
    ThrowError(paths.ModelsInfo(type), "", "missing: nothing to check (no models; name a split with --split)");
  if (!split.empty()) {
    const std::vector<int> listed = paths.ListScenes(split);
    if (listed.empty()) ThrowError((std::filesystem::path(paths.root()) / split).string(), "--split", "no scenes in this split");
    for (int scene_id : listed) {
      const SceneAnnotations s = ReadScene(paths, split, scene_id);
      ++scenes;
      images += s.cameras.size();
      for (const auto& kv : s.gt) instances += kv.second.size();
    }
  }
  std::printf("%s: %zu models (%zu vertices)", paths.root().c_str(), models, vertices);
  if (!split.empty()) std::printf("; split '%s': %zu scenes, %zu images, %zu GT instances", split.c_str(), scenes, images, instances);
  std::printf(": OK\n");
  return 0;
}

}  // namespace dlppf
