#include "eval/gt_info.h"

#include <cmath>
#include <map>
#include <memory>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "datasets/visibility.h"
#include "eval/scoring.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/mesh.h"
#include "src/core/ply.h"
#include "src/sim/render_scene.h"

namespace dlppf {

std::string GtInfoOptions::Check() const {
  if (!(delta_mm > 0) || !std::isfinite(delta_mm)) return "delta_mm must be a positive number";
  return "";
}

struct ModelDepthCache::Impl {
  BopPaths paths;
  ModelsInfo models_info;
  struct Model {
    std::unique_ptr<RenderScene> scene;
    Aabb box;
  };
  mutable std::map<int, Model> models;
  explicit Impl(const std::string& dir) : paths(dir), models_info(ReadModelsInfo(paths.ModelsInfo())) {}
};

ModelDepthCache::ModelDepthCache(const std::string& dataset_dir) : impl_(std::make_unique<Impl>(dataset_dir)) {}
ModelDepthCache::~ModelDepthCache() = default;

bool ModelDepthCache::Has(int obj_id) const { return impl_->models_info.count(obj_id) > 0; }

DepthImage ModelDepthCache::Render(int obj_id, const Pose& T_cam_obj, const PinholeIntrinsics& K,
                                   const std::string& where) const {
  auto it = impl_->models.find(obj_id);
  if (it == impl_->models.end()) {
    if (!Has(obj_id)) ThrowError(where, "obj_id " + std::to_string(obj_id), "not in " + impl_->paths.ModelsInfo());
    const TriangleMesh mesh = ReadPly(impl_->paths.ModelPly(obj_id));
    Impl::Model& m = impl_->models[obj_id];
    m.box = ComputeAabb(mesh.vertices);
    m.scene = std::make_unique<RenderScene>(/*high_quality_bvh=*/false);
    m.scene->AddInstance(m.scene->AddMesh(mesh), Pose::Identity(), 0);
    m.scene->Commit();
    it = impl_->models.find(obj_id);
  }
  return BopDepthRenderer(*it->second.scene, it->second.box)(T_cam_obj, K);
}

GtInfoReport WriteSplitGtInfo(const std::string& dataset_dir, const std::string& split, const GtInfoOptions& opt) {
  const std::string problem = opt.Check();
  if (!problem.empty()) ThrowError("", "GtInfoOptions", problem);
  const BopPaths paths(dataset_dir);
  paths.RequireSplit(split);
  const ModelDepthCache models(dataset_dir);
  GtInfoReport report;
  double visib_sum = 0.0;
  for (const int scene_id : paths.ListScenes(split)) {
    const std::string info_path = paths.SceneGtInfoJson(split, scene_id);
    if (FileExists(info_path) && !opt.overwrite) ThrowError(info_path, "", "exists already (pass --overwrite to replace it)");
    const std::string gt_path = paths.SceneGtJson(split, scene_id);
    const SceneGt gt = ReadSceneGt(gt_path);
    const SceneCameras cameras = ReadSceneCameras(paths.SceneCameraJson(split, scene_id));
    SceneGtInfo infos;
    for (const auto& [im_id, instances] : gt) {
      const auto cam = cameras.find(im_id);
      if (cam == cameras.end()) {
        ThrowError(paths.SceneCameraJson(split, scene_id), "[\"" + std::to_string(im_id) + "\"]", "missing image listed in " + gt_path);
      }
      const DepthImage depth = ReadDepth(paths.FindDepthPath(split, scene_id, im_id), cam->second.depth_scale);
      const PinholeIntrinsics K = PinholeIntrinsics::FromK(cam->second.cam_K, depth.width, depth.height);
      const PinholeIntrinsics big = BigCanvasIntrinsics(K);
      std::vector<GtInfo>& image_infos = infos[im_id];
      for (size_t g = 0; g < instances.size(); ++g) {
        const DepthImage depth_big = models.Render(instances[g].obj_id, instances[g].T_cam_obj(), big, gt_path);
        MaskImage mask, mask_visib;
        image_infos.push_back(ComputeGtInfo(depth, depth_big, K, opt.delta_mm, &mask, &mask_visib));
        if (opt.write_masks) {
          WriteMask(paths.MaskPath(split, scene_id, im_id, static_cast<int>(g)), mask);
          WriteMask(paths.MaskVisibPath(split, scene_id, im_id, static_cast<int>(g)), mask_visib);
        }
        visib_sum += image_infos.back().visib_fract;
        ++report.instances;
      }
      ++report.images;
    }
    WriteSceneGtInfo(info_path, infos);
    ++report.scenes;
  }
  report.mean_visib_fract = report.instances ? visib_sum / report.instances : 0.0;
  return report;
}

}  // namespace dlppf
