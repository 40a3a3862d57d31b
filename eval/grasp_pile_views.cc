// Top views of grasp piles as a BOP split (eval/grasp_trials.h, WritePileViews): the detector's training
// piles and Table 6's own piles, held out.
#include <algorithm>
#include <atomic>
#include <exception>
#include <filesystem>
#include <mutex>
#include <random>
#include <thread>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "datasets/objects/object_set.h"
#include "eval/grasp_rig.h"
#include "eval/grasp_trials.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/seed.h"

namespace dlppf {
namespace fs = std::filesystem;

namespace {

constexpr int kImagesPerScene = 1000;  // BOP's scene folders
constexpr int kRandomPile = 0;          // TrialSeed's object slot for the random piles

// The pile of view i: the trial's (object, trial) or a random draw.
struct PileDraw {
  int obj = 0, trial = 0;
  std::vector<int> pile;
};

std::vector<PileDraw> Draws(const PileViewsOptions& o, const ObjectSet& set) {
  std::vector<PileDraw> out;
  if (o.trial_piles) {
    for (int obj : o.objects)
      for (int t = 0; t < o.piles; ++t) out.push_back({obj, t, TrialPile(o.objects, obj, o.pile_size)});
    return out;
  }
  std::vector<int> rest = set.Ids();  // the set and its extras, less `objects`
  rest.insert(rest.end(), o.extra_objects.begin(), o.extra_objects.end());
  rest.erase(std::remove_if(rest.begin(), rest.end(),
                            [&](int id) { return std::find(o.objects.begin(), o.objects.end(), id) != o.objects.end(); }),
             rest.end());
  std::mt19937_64 rng(SeedOf(o.seed, {0x70696c65ULL}));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int t = 0; t < o.piles; ++t) {
    PileDraw d{kRandomPile, t, {}};
    const int n = 1 + static_cast<int>(o.max_pile * u(rng) * 0.9999);
    for (int k = 0; k < n; ++k) {
      const std::vector<int>& from = rest.empty() || u(rng) < o.objects_weight ? o.objects : rest;
      d.pile.push_back(from[static_cast<size_t>(from.size() * u(rng) * 0.9999)]);
    }
    out.push_back(d);
  }
  return out;
}

// One view's annotations: camera, GT and gt_info of every pile object, and its masks (into `paths`).
void Annotate(GraspRig* rig, const RgbdFrame& top, const BopPaths& paths, const std::string& split, int scene_id,
              int im_id, SceneAnnotations* scene) {
  const Pose T_top_base = rig->layout().T_base_cam_top.inverse();
  SceneCamera sc;
  sc.cam_K = top.K.K();
  sc.depth_scale = 1.0;
  sc.cam_R_w2c = T_top_base.linear();
  sc.cam_t_w2c = T_top_base.translation();
  scene->cameras[im_id] = sc;
  for (const PlacedGt& g : rig->TopViewGt(top)) {
    scene->gt[im_id].push_back(GtInstance::FromPose(g.obj_id, g.T_cam_obj));
    scene->gt_info[im_id].push_back(g.info);
    WriteMask(paths.MaskPath(split, scene_id, im_id, g.gt_index), g.mask);
    WriteMask(paths.MaskVisibPath(split, scene_id, im_id, g.gt_index), g.mask_visib);
  }
}

}  // namespace

std::string PileViewsOptions::Check() const {
  if (piles < 1) return "piles must be >= 1";
  if (objects.empty()) return "objects: give at least one";
  if (pile_size < 1 || pile_size > 20) return "pile_size must be in 1..20";
  if (max_pile < 1 || max_pile > 20) return "max_pile must be in 1..20";
  if (!(objects_weight >= 0 && objects_weight <= 1)) return "objects_weight must be in [0, 1]";
  if (split.empty() || split.find('/') != std::string::npos) return "split: a folder name, got '" + split + "'";
  if (first_scene < 0 || first_scene > 999999) return "first_scene must be in 0..999999";
  if (threads < 1 || threads > 64) return "threads must be in 1..64";
  try {
    const ObjectSet& set = ObjectSet::Get(object_set);
    for (int id : objects) set.Lookup(id);
    for (int id : extra_objects) set.Lookup(id);
  } catch (const Error& e) {
    return std::string("objects: ") + e.what();
  }
  return "";
}

PileViewsResult WritePileViews(const std::string& dataset_dir, const PileViewsOptions& o,
                               const std::function<void(int, int)>& progress) {
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "pile views options", e);
  const ObjectSet& set = ObjectSet::Get(o.object_set);
  const std::vector<PileDraw> draws = Draws(o, set);
  const int scenes = (static_cast<int>(draws.size()) + kImagesPerScene - 1) / kImagesPerScene;
  const BopPaths final_paths(dataset_dir);
  for (int s = 0; s < scenes; ++s)
    if (fs::exists(final_paths.SceneDir(o.split, o.first_scene + s)))
      ThrowError(final_paths.SceneDir(o.split, o.first_scene + s), "scene", "exists already (pile views add scenes, never overwrite)");
  // Built in a work dataset beside the target, each scene folder renamed into place when done.
  const std::string work = (fs::path(dataset_dir) / (".piles_" + o.split + ".partial")).string();
  std::error_code ec;
  fs::remove_all(work, ec);
  MakeDirectories(work);
  const BopPaths paths(work);
  GraspTrialsOptions go;
  go.object_set = o.object_set;
  go.bin = o.bin;
  go.seed = o.seed;
  PileViewsResult result;
  double visib_sum = 0.0;
  try {
    // Views in `threads` workers, each with a rig of its own; every view's draws come from its own seeds,
    // so the files do not depend on the threads.
    std::map<int, SceneAnnotations> annotations;  // by scene id
    std::mutex mutex;
    std::atomic<size_t> next{0}, done{0};
    std::exception_ptr failure;
    CameraInfo ci;
    auto worker = [&]() {
      try {
        GraspRig rig(go);
        for (size_t i; (i = next++) < draws.size();) {
          const PileDraw& d = draws[i];
          // The trials' seeds for a trial pile (eval/grasp_rig.h: the pile 1, the top camera 4, its light
          // 6); the random piles' their own (11, 14, 16), under object slot 0, which no trial uses.
          const uint64_t pile_seed = TrialSeed(o.seed, o.trial_piles ? 1 : 11, d.obj, d.trial);
          PhysicsWorld physics(PhysicsOptions(), rig.support());
          DropAndPlace(&rig, &physics, d.pile, pile_seed);
          const RgbdFrame top = CaptureTop(&rig, TrialSeed(o.seed, o.trial_piles ? 4 : 14, d.obj, d.trial),
                                           TrialSeed(o.seed, o.trial_piles ? 6 : 16, d.obj, d.trial));
          const int scene_id = o.first_scene + static_cast<int>(i) / kImagesPerScene;
          const int im_id = static_cast<int>(i) % kImagesPerScene;
          WriteRgb(paths.RgbPath(o.split, scene_id, im_id), top.rgb);
          SceneAnnotations view;
          Annotate(&rig, top, paths, o.split, scene_id, im_id, &view);
          std::lock_guard<std::mutex> lock(mutex);
          ci.intrinsics = top.K;
          ci.depth_scale = 1.0;
          SceneAnnotations& scene = annotations[scene_id];
          scene.cameras[im_id] = view.cameras.at(im_id);
          scene.gt[im_id] = view.gt.at(im_id);
          scene.gt_info[im_id] = view.gt_info.at(im_id);
          ++result.images;
          for (const GtInfo& info : view.gt_info.at(im_id)) visib_sum += info.visib_fract;
          for (const GtInstance& g : view.gt.at(im_id)) ++result.instances_per_object[g.obj_id];
          result.instances += static_cast<int>(view.gt.at(im_id).size());
          if (progress) progress(static_cast<int>(++done), static_cast<int>(draws.size()));
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        next = draws.size();
      }
    };
    std::vector<std::thread> pool;
    for (int k = 0; k < std::max(1, o.threads); ++k) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
    for (const auto& [scene_id, scene] : annotations) WriteScene(paths, o.split, scene_id, scene);
    MakeDirectories(dataset_dir);
    const std::string camera = (fs::path(dataset_dir) / ("camera_" + o.split + ".json")).string();
    if (!fs::exists(camera)) WriteCameraInfo(camera, ci);
    if (!fs::exists(fs::path(dataset_dir) / "models" / "models_info.json")) {
      std::vector<int> ids = o.objects;
      for (const PileDraw& d : draws) ids.insert(ids.end(), d.pile.begin(), d.pile.end());
      std::sort(ids.begin(), ids.end());
      ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
      set.Export(work, CatalogueOptions(), ids);
      fs::rename(fs::path(work) / "models", fs::path(dataset_dir) / "models");
      fs::rename(fs::path(work) / "models_eval", fs::path(dataset_dir) / "models_eval");
      if (fs::exists(fs::path(work) / "objects.json") && !fs::exists(fs::path(dataset_dir) / "objects.json"))
        fs::rename(fs::path(work) / "objects.json", fs::path(dataset_dir) / "objects.json");
    }
    MakeDirectories((fs::path(dataset_dir) / o.split).string());
    for (int s = 0; s < scenes; ++s) fs::rename(paths.SceneDir(o.split, o.first_scene + s), final_paths.SceneDir(o.split, o.first_scene + s));
  } catch (...) {
    fs::remove_all(work, ec);
    throw;
  }
  fs::remove_all(work, ec);
  result.mean_visib_fract = result.instances ? visib_sum / result.instances : 0.0;
  return result;
}

}  // namespace dlppf
