#include "datasets/bop_dataset.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace fs = std::filesystem;

std::string Id6(int id) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06d", id);
  return buf;
}

namespace {
std::string Join(const std::string& a, const std::string& b) { return (fs::path(a) / b).string(); }
std::string ModelsName(const std::string& type) { return type.empty() ? "models" : "models_" + type; }
}  // namespace

std::string BopPaths::CameraJson() const { return Join(root_, "camera.json"); }
std::string BopPaths::ModelsDir(const std::string& t) const { return Join(root_, ModelsName(t)); }
std::string BopPaths::ModelPly(int obj_id, const std::string& t) const {
  return Join(ModelsDir(t), "obj_" + Id6(obj_id) + ".ply");
}
std::string BopPaths::ModelsInfo(const std::string& t) const { return Join(ModelsDir(t), "models_info.json"); }
std::string BopPaths::TestTargetsBop19() const { return Join(root_, "test_targets_bop19.json"); }
std::string BopPaths::TestTargetsBop24() const { return Join(root_, "test_targets_bop24.json"); }
std::string BopPaths::FindTestTargets(const std::string& split) const {
  for (const std::string& name : {"test_targets_bop19_" + split + ".json", std::string("test_targets_bop19.json")}) {
    const std::string path = Join(root_, name);
    if (FileExists(path)) return path;
  }
  return "";
}
std::string BopPaths::SplitCameraJson(const std::string& split) const {
  return Join(root_, "camera_" + (split.rfind("test_", 0) == 0 ? split.substr(5) : split) + ".json");
}
std::string BopPaths::SplitDir(const std::string& split) const { return Join(root_, split); }
std::string BopPaths::SceneDir(const std::string& split, int scene_id) const {
  return Join(SplitDir(split), Id6(scene_id));
}
std::string BopPaths::SceneCameraJson(const std::string& s, int sc) const { return Join(SceneDir(s, sc), "scene_camera.json"); }
std::string BopPaths::SceneGtJson(const std::string& s, int sc) const { return Join(SceneDir(s, sc), "scene_gt.json"); }
std::string BopPaths::SceneGtInfoJson(const std::string& s, int sc) const { return Join(SceneDir(s, sc), "scene_gt_info.json"); }
std::string BopPaths::RgbPath(const std::string& s, int sc, int im, const std::string& ext) const {
  return Join(Join(SceneDir(s, sc), "rgb"), Id6(im) + ext);
}
std::string BopPaths::DepthPath(const std::string& s, int sc, int im, const std::string& ext) const {
  return Join(Join(SceneDir(s, sc), "depth"), Id6(im) + ext);
}
std::string BopPaths::FindDepthPath(const std::string& s, int sc, int im) const {
  for (const char* ext : {".png", ".tif", ".tiff", ".exr"}) {
    const std::string path = DepthPath(s, sc, im, ext);
    if (FileExists(path)) return path;
  }
  return DepthPath(s, sc, im);
}
std::string BopPaths::MaskPath(const std::string& s, int sc, int im, int gt) const {
  return Join(Join(SceneDir(s, sc), "mask"), Id6(im) + "_" + Id6(gt) + ".png");
}
std::string BopPaths::MaskVisibPath(const std::string& s, int sc, int im, int gt) const {
  return Join(Join(SceneDir(s, sc), "mask_visib"), Id6(im) + "_" + Id6(gt) + ".png");
}

std::vector<int> BopPaths::ListScenes(const std::string& split) const {
  const std::string dir = SplitDir(split);
  if (!DirectoryExists(dir)) ThrowError(dir, "", "split directory not found");
  std::vector<int> ids;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && name.size() == 6 && std::all_of(name.begin(), name.end(), ::isdigit)) {
      ids.push_back(std::stoi(name));
    }
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::vector<std::string> BopPaths::ListSplits() const {
  std::vector<std::string> splits;
  if (!DirectoryExists(root_)) return splits;
  for (const auto& entry : fs::directory_iterator(root_)) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    std::error_code ec;
    for (const auto& sub : fs::directory_iterator(entry.path(), ec)) {
      const std::string s = sub.path().filename().string();
      if (sub.is_directory() && s.size() == 6 && std::all_of(s.begin(), s.end(), ::isdigit)) {
        splits.push_back(name);
        break;
      }
    }
  }
  std::sort(splits.begin(), splits.end());
  return splits;
}

void BopPaths::RequireSplit(const std::string& split) const {
  if (!split.empty() && split.find('/') == std::string::npos && DirectoryExists(SplitDir(split))) return;
  const std::vector<std::string> splits = ListSplits();
  std::string have;
  for (const std::string& s : splits) have += (have.empty() ? "" : ", ") + s;
  // dlppf named its eye-in-hand splits test_hand_<mm> until their split type had to survive bop_toolkit's
  // result file names, which end the split type at the first '_'.
  std::string renamed;
  const std::string old_prefix = "test_hand_";
  if (split.rfind(old_prefix, 0) == 0) {
    const std::string now = "test_hand" + split.substr(old_prefix.size());
    if (std::find(splits.begin(), splits.end(), now) != splits.end()) {
      renamed = " (dlppf names it " + now + " now: bop_toolkit's result file names end a split type at '_')";
    }
  }
  ThrowError(root_, "split '" + split + "'", "not found; " +
                                                 (splits.empty() ? std::string("the folder holds no BOP split")
                                                                 : "the dataset's splits are " + have) + renamed);
}

SceneAnnotations ReadScene(const BopPaths& paths, const std::string& split, int scene_id) {
  SceneAnnotations s;
  const std::string cam_path = paths.SceneCameraJson(split, scene_id);
  const std::string gt_path = paths.SceneGtJson(split, scene_id);
  s.cameras = ReadSceneCameras(cam_path);
  s.gt = ReadSceneGt(gt_path);
  for (const auto& kv : s.gt) {
    if (!s.cameras.count(kv.first)) {
      ThrowError(cam_path, "[\"" + std::to_string(kv.first) + "\"]", "missing image listed in " + gt_path);
    }
  }
  const std::string info_path = paths.SceneGtInfoJson(split, scene_id);
  if (FileExists(info_path)) {
    s.gt_info = ReadSceneGtInfo(info_path);
    for (const auto& [im_id, list] : s.gt) {
      auto it = s.gt_info.find(im_id);
      if (it == s.gt_info.end() || it->second.size() != list.size()) {
        ThrowError(info_path, "[\"" + std::to_string(im_id) + "\"]",
                   "expected " + std::to_string(list.size()) + " entries aligned with scene_gt.json");
      }
    }
  }
  return s;
}

void WriteScene(const BopPaths& paths, const std::string& split, int scene_id, const SceneAnnotations& s) {
  WriteSceneCameras(paths.SceneCameraJson(split, scene_id), s.cameras);
  WriteSceneGt(paths.SceneGtJson(split, scene_id), s.gt);
  if (!s.gt_info.empty()) WriteSceneGtInfo(paths.SceneGtInfoJson(split, scene_id), s.gt_info);
}

}  // namespace dlppf
