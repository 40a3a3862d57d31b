// The BOP directory layout (bop_toolkit's dataset_params.py path templates) and whole-scene I/O.
#ifndef DLPPF_DATASETS_BOP_DATASET_H_
#define DLPPF_DATASETS_BOP_DATASET_H_

#include <string>
#include <vector>

#include "datasets/bop.h"

namespace dlppf {

// Paths inside one BOP dataset root. `model_type` selects models[_TYPE]/ ("" for models/, "eval" for
// models_eval/, "cad" for models_cad/).
class BopPaths {
 public:
  explicit BopPaths(std::string root) : root_(std::move(root)) {}
  const std::string& root() const { return root_; }

  std::string CameraJson() const;                                 // camera.json
  std::string ModelsDir(const std::string& model_type = "") const;  // models[_TYPE]
  std::string ModelPly(int obj_id, const std::string& model_type = "") const;  // obj_000001.ply
  std::string ModelsInfo(const std::string& model_type = "") const;
  std::string TestTargetsBop19() const;                           // test_targets_bop19.json
  std::string TestTargetsBop24() const;
  // The BOP19 targets of a split: test_targets_bop19_<split>.json if present, else
  // test_targets_bop19.json if present, else "".
  std::string FindTestTargets(const std::string& split) const;
  // camera_<type>.json of a split, type = the split name without a leading "test_" (BOP's
  // camera[_CAMTYPE].json), e.g. camera_hand200.json for test_hand200.
  std::string SplitCameraJson(const std::string& split) const;
  std::string SplitDir(const std::string& split) const;
  std::string SceneDir(const std::string& split, int scene_id) const;  // split/000001
  std::string SceneCameraJson(const std::string& split, int scene_id) const;
  std::string SceneGtJson(const std::string& split, int scene_id) const;
  std::string SceneGtInfoJson(const std::string& split, int scene_id) const;
  std::string RgbPath(const std::string& split, int scene_id, int im_id, const std::string& ext = ".png") const;
  std::string DepthPath(const std::string& split, int scene_id, int im_id, const std::string& ext = ".png") const;
  // The depth image that exists, in BOP's formats: .png, else .tif/.tiff (ITODD), else .exr; the .png
  // path when none does (for the error).
  std::string FindDepthPath(const std::string& split, int scene_id, int im_id) const;
  std::string MaskPath(const std::string& split, int scene_id, int im_id, int gt_id) const;
  std::string MaskVisibPath(const std::string& split, int scene_id, int im_id, int gt_id) const;

  // Scene ids present in a split (folders named with 6 digits), sorted.
  std::vector<int> ListScenes(const std::string& split) const;
  // The dataset's splits: folders of the root that hold at least one scene folder, sorted.
  std::vector<std::string> ListSplits() const;
  // Throws an error naming the split and the splits the dataset has when `split` is not one of them.
  void RequireSplit(const std::string& split) const;

 private:
  std::string root_;
};

// Zero-padded id, as bop_toolkit's "{:06d}".
std::string Id6(int id);

// The annotations of one scene: scene_camera.json, scene_gt.json and (if present) scene_gt_info.json.
struct SceneAnnotations {
  SceneCameras cameras;
  SceneGt gt;
  SceneGtInfo gt_info;  // empty if the file is absent
};

// Reads a scene's JSON files and checks they agree (the same image ids; gt_info aligned with gt).
SceneAnnotations ReadScene(const BopPaths& paths, const std::string& split, int scene_id);
// Writes the scene's JSON files (gt_info only if non-empty), each atomically.
void WriteScene(const BopPaths& paths, const std::string& split, int scene_id, const SceneAnnotations& scene);

}  // namespace dlppf

#endif  // DLPPF_DATASETS_BOP_DATASET_H_
