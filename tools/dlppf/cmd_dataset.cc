// dlppf dataset check
#include <cstdio>
#include <string>
#include <vector>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf dataset check --dataset DIR [--split test] [--models-type TYPE]\n\n"
    "Reads and validates a BOP dataset: camera.json (if present), models[_TYPE]/models_info.json and every\n"
    "model PLY it lists, and scene_camera/scene_gt/scene_gt_info of every scene of the split. Prints a\n"
    "summary; the first problem found is reported as an error (exit code 2).\n";

}  // namespace

int RunDataset(const std::vector<std::string>& argv) {
  if (argv.empty() || argv[0] == "--help" || argv[0] == "-h") {
    std::fputs(kHelp, argv.empty() ? stderr : stdout);
    return argv.empty() ? 2 : 0;
  }
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  for (const std::string& s : rest) {
    if (s == "--help" || s == "-h") {
      std::fputs(kHelp, stdout);
      return 0;
    }
  }
  if (argv[0] != "check") ThrowError("", argv[0], "unknown dataset action, expected check");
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
  if (!split.empty()) {
    for (int scene_id : paths.ListScenes(split)) {
      const SceneAnnotations s = ReadScene(paths, split, scene_id);
      ++scenes;
      images += s.cameras.size();
      for (const auto& kv : s.gt) instances += kv.second.size();
    }
  }
  std::printf("%s: %zu models (%zu vertices); split '%s': %zu scenes, %zu images, %zu GT instances: OK\n",
              paths.root().c_str(), models, vertices, split.c_str(), scenes, images, instances);
  return 0;
}

}  // namespace dlppf
