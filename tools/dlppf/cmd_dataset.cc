// dlppf dataset check
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/preview.h"
#include "eval/gt_info.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf dataset check --dataset DIR [--split test] [--models-type TYPE]\n"
    "       dlppf dataset preview DIR --out PNG [--splits a,b] [--thumb-width PX] [--im-id N]\n"
    "       dlppf dataset gt-info --dataset DIR --split S [--delta MM] [--no-masks] [--overwrite]\n\n"
    "Reads and validates a BOP dataset: camera.json (if present), models[_TYPE]/models_info.json and every\n"
    "model PLY it lists, and scene_camera/scene_gt/scene_gt_info of every scene of the split. Prints a\n"
    "summary; the first problem found is reported as an error (exit code 2).\n"
    "preview draws a contact sheet: one row per split, one column per scene, the first image of each\n"
    "scene with its visible masks outlined (the target green, others yellow).\n"
    "gt-info writes what a split with scene_gt but without masks lacks, as bop_toolkit's calc_gt_info.py and\n"
    "calc_gt_masks.py make it: scene_gt_info.json, mask/ and mask_visib/ (each GT instance's full model\n"
    "rendered alone at bop_toolkit's pixel centres against the image's depth; --delta: the visibility\n"
    "tolerance, 15 mm as BOP's, 5 for ITODD and PBR splits).\n";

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
  if (argv[0] != "check") ThrowError("", argv[0], "unknown dataset action, expected check, preview or gt-info");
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
