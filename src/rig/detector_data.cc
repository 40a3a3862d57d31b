#include "src/rig/detector_data.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "datasets/objects/catalogue.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/seed.h"
#include "src/sim/renderer.h"
#include "src/sim/sensors.h"

namespace dlppf {
namespace fs = std::filesystem;

std::string DetectorDataOptions::Check() const {
  if (images < 1) return "images must be >= 1";
  if (images_per_world < 1) return "images_per_world must be >= 1";
  size_t set_size = 0;
  try {
    const ObjectSet& set = ObjectSet::Get(object_set);
    const std::vector<int> ids = set.Ids();
    set_size = ids.size();
    for (int id : extra_objects) {
      if (std::find(ids.begin(), ids.end(), id) != ids.end())
        return "extra_objects: " + std::to_string(id) + " is one of the set's own objects";
      set.Lookup(id);
      ++set_size;
    }
  } catch (const Error& e) {
    return std::string(extra_objects.empty() ? "object_set: " : "object_set / extra_objects: ") + e.what();
  }
  if (min_objects < 1 || max_objects < min_objects || max_objects > static_cast<int>(set_size))
    return "need 1 <= min_objects <= max_objects <= " + std::to_string(set_size) + " (the set's objects)";
  if (!(scale > 0.1 && scale <= 1.0)) return "scale must be in (0.1, 1]";
  if (heldout_steps < 1 || heldout_occluders > 8) return "heldout_steps must be >= 1 and heldout_occluders <= 8";
  if (!(protocol_fraction >= 0 && protocol_fraction <= 1)) return "protocol_fraction must be in [0, 1]";
  return "";
}

namespace {

constexpr int kImagesPerScene = 1000;  // BOP train_pbr: scene folders of 1000 images

// Draws of the training set: one generator, uniform [0, 1) values.
struct Uniform {
  explicit Uniform(uint64_t seed) : rng(seed) {}
  std::mt19937_64 rng;
  std::uniform_real_distribution<double> dist{0.0, 1.0};
  double operator()() { return dist(rng); }
};

// A new world for image i: its clutter, the table's colours and checker.
std::unique_ptr<SimWorld> NewWorld(const DetectorDataOptions& o, int i, Uniform* u) {
  RigLayout layout;
  layout.clutter_seed = o.seed * 100003 + i;
  layout.clutter_objects = 3 + static_cast<int>(8 * (*u)());
  const Eigen::Vector3d c(0.2 + 0.7 * (*u)(), 0.2 + 0.7 * (*u)(), 0.2 + 0.7 * (*u)());
  layout.table_color = c;
  layout.table_color2 = (c * (0.75 + 0.2 * (*u)())).cwiseMin(1.0);
  layout.table_checker_mm = 20 + 100 * (*u)();
  return std::make_unique<SimWorld>(layout, 2.0, o.object_set);
}

// n objects of `ids` (in that order), upright at random places on the disc or around it on the table,
// their footprints apart (occlusion from the top view's perspective still happens).
void ScatterObjects(SimWorld* world, const ObjectSet& set, const std::vector<int>& ids, int n, Uniform* u) {
  std::vector<std::pair<Eigen::Vector2d, double>> placed;  // base xy, radius
  const Eigen::Vector3d c = world->layout().T_base_table.translation();
  int gt = 0;
  for (int k = 0; k < n; ++k) {
    const CatalogueEntry& e = set.Lookup(ids[k]);
    const double r = 0.5 * std::hypot(e.size_mm.x(), e.size_mm.y());
    for (int attempt = 0; attempt < 30; ++attempt) {
      const double a = 2 * M_PI * (*u)(), d = 330.0 * std::sqrt((*u)());
      const Eigen::Vector2d xy(c.x() + d * std::cos(a), c.y() + d * std::sin(a));
      bool clear = true;
      for (const auto& [q, rq] : placed) clear = clear && (q - xy).norm() > 0.7 * (r + rq);
      if (!clear) continue;
      const Eigen::Matrix3d R = Eigen::AngleAxisd(2 * M_PI * (*u)(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const bool on_disc = d + r < world->layout().turntable_radius_mm;
      if (on_disc) {
        const Pose T_base_table = world->T_base_table_rotated();
        const Eigen::Vector3d p_table = T_base_table.inverse() * Eigen::Vector3d(xy.x(), xy.y(), c.z());
        world->AddObject(ids[k], MakePose(R, {p_table.x(), p_table.y(), 0.5 * e.size_mm.z()}), true, gt++);
      } else {
        world->AddObject(ids[k], MakePose(R, {xy.x(), xy.y(), 0.5 * e.size_mm.z()}), false, gt++);
      }
      placed.push_back({xy, r});
      break;
    }
  }
}

// The image's annotations: scene_camera, every object's GT pose, amodal and visible masks (the visible
// ones from the render's labels: no sensor here) and gt_info.
void AnnotateImage(SimWorld* world_ptr, const RenderedFrame& f, const PinholeIntrinsics& K, const BopPaths& paths,
                   const std::string& split, int scene_id, int im_id, SceneAnnotations* scene) {
  SimWorld& world = *world_ptr;
  const Pose T_base_cam = world.layout().T_base_cam_top;
  SceneCamera sc;
  sc.cam_K = K.K();
  sc.depth_scale = 1.0;
  const Pose T_cam_base = T_base_cam.inverse();
  sc.cam_R_w2c = T_cam_base.linear();
  sc.cam_t_w2c = T_cam_base.translation();
  scene->cameras[im_id] = sc;
  std::vector<SimWorld::PlacedObject> objs = world.objects();
  std::sort(objs.begin(), objs.end(), [](const auto& a, const auto& b) { return a.gt_index < b.gt_index; });
  for (const SimWorld::PlacedObject& ob : objs) {
    const Pose T_cam_obj = T_cam_base * world.T_base_obj(ob);
    scene->gt[im_id].push_back(GtInstance::FromPose(ob.obj_id, T_cam_obj));
    const ObjectModel& model = world.Model(ob.obj_id);
    const auto window = ProjectedWindow(model.info.min, model.info.min + model.info.size, T_cam_obj, K);
    const DepthImage amodal = RenderInstanceDepth(world.scene(), ob.instance, K, T_base_cam, window);
    MaskImage mask(K.width, K.height), visib(K.width, K.height);
    GtInfo info;
    int x0 = K.width, y0 = K.height, x1 = -1, y1 = -1, vx0 = K.width, vy0 = K.height, vx1 = -1, vy1 = -1;
    for (int v = 0; v < K.height; ++v)
      for (int uu = 0; uu < K.width; ++uu) {
        const size_t p = static_cast<size_t>(v) * K.width + uu;
        if (amodal.data[p] > 0) {
          mask.data[p] = 255;
          ++info.px_count_all;
          x0 = std::min(x0, uu), y0 = std::min(y0, v), x1 = std::max(x1, uu), y1 = std::max(y1, v);
        }
        if (f.label.data[p] == ob.gt_index && f.instance.data[p] == ob.instance) {
          visib.data[p] = 255;
          ++info.px_count_visib;
          ++info.px_count_valid;
          vx0 = std::min(vx0, uu), vy0 = std::min(vy0, v), vx1 = std::max(vx1, uu), vy1 = std::max(vy1, v);
        }
      }
    if (x1 >= 0) info.bbox_obj = {x0, y0, x1 - x0, y1 - y0};
    if (vx1 >= 0) info.bbox_visib = {vx0, vy0, vx1 - vx0, vy1 - vy0};
    info.visib_fract = info.px_count_all ? static_cast<double>(info.px_count_visib) / info.px_count_all : 0.0;
    scene->gt_info[im_id].push_back(info);
    WriteMask(paths.MaskPath(split, scene_id, im_id, ob.gt_index), mask);
    WriteMask(paths.MaskVisibPath(split, scene_id, im_id, ob.gt_index), visib);
  }
}

void WriteInto(const std::string& dir, const DetectorDataOptions& o, const std::function<void(const ProtocolProgress&)>& progress) {
  const BopPaths paths(dir);
  const ObjectSet& set = ObjectSet::Get(o.object_set);
  const std::vector<int> set_ids = set.Ids();
  std::vector<int> shown = set_ids;  // the random subsets' pool: the set and its extras
  shown.insert(shown.end(), o.extra_objects.begin(), o.extra_objects.end());
  CatalogueOptions cat;
  set.Export(dir, cat, shown);
  const std::string split = "train_pbr";
  const PinholeIntrinsics K = RcVisardColor().Scaled(o.scale);
  Uniform u(o.seed);
  std::unique_ptr<SimWorld> world;
  std::map<int, SceneAnnotations> scenes;
  const size_t total = static_cast<size_t>(o.images) + (o.heldout_occluders >= 0 ? 1 : 0);
  for (int i = 0; i < o.images; ++i) {
    if (i % o.images_per_world == 0) world = NewWorld(o, i, &u);
    world->RemoveObjects();
    world->SetTurntableAngle(2 * M_PI * u());
    const bool protocol_scene = u() < o.protocol_fraction;
    if (protocol_scene) {
      // The protocol's layout (the held-out split's and the sweep's), with this image's own seed: any
      // target, 0-3 occluders on the disc or beside it.
      const int obj = set_ids[static_cast<size_t>(set_ids.size() * u() * 0.9999)];
      const int occluders = static_cast<int>(4 * u() * 0.9999);
      const uint64_t scene_seed = SeedOf(o.seed * 2 + 1, {static_cast<uint64_t>(i)});
      PlaceTurntableScene(world.get(), obj, ProtocolOccluders(scene_seed, obj, occluders, o.object_set), scene_seed,
                          5.0, 5.0);
    }
    std::vector<int> ids = shown;
    std::shuffle(ids.begin(), ids.end(), u.rng);
    const int n = protocol_scene ? 0 : o.min_objects + static_cast<int>((o.max_objects - o.min_objects + 1) * u() * 0.9999);
    ScatterObjects(world.get(), set, ids, n, &u);
    RenderOptions ro;
    ro.light.position_world += Eigen::Vector3d(800 * (u() - 0.5), 800 * (u() - 0.5), 600 * (u() - 0.5));
    ro.light.ambient = 0.2 + 0.25 * u();
    ro.light.diffuse = 0.55 + 0.4 * u();
    ro.light.color = Eigen::Vector3d(0.85 + 0.15 * u(), 0.85 + 0.15 * u(), 0.85 + 0.15 * u());
    const RenderedFrame f = Render(world->scene(), K, world->layout().T_base_cam_top, ro);
    const int scene_id = i / kImagesPerScene, im_id = i % kImagesPerScene;
    WriteRgb(paths.RgbPath(split, scene_id, im_id), f.rgb);
    AnnotateImage(world.get(), f, K, paths, split, scene_id, im_id, &scenes[scene_id]);
    if (im_id == kImagesPerScene - 1 || i == o.images - 1) {
      WriteScene(paths, split, scene_id, scenes[scene_id]);
      scenes.erase(scene_id);
    }
    if (progress) progress({static_cast<size_t>(i + 1), total});
  }
  CameraInfo ci;
  ci.intrinsics = K;
  ci.depth_scale = 1.0;
  WriteCameraInfo((fs::path(dir) / "camera_train_pbr.json").string(), ci);
  if (o.heldout_occluders >= 0) {
    // The held-out split: the turntable protocol's top view (each object with up to 3 occluders).
    TurntableProtocolOptions p;
    p.object_set = o.object_set;
    p.objects = set_ids;
    p.steps = o.heldout_steps;
    p.step_deg = 360.0 / o.heldout_steps;
    p.repeats = 1;
    p.distances_mm = {1000.0};
    p.occluders = o.heldout_occluders;
    p.seed = o.seed + 7919;
    CollectTurntableDataset((fs::path(dir) / "heldout").string(), p);
    if (progress) progress({total, total});
  }
}

}  // namespace

void WriteDetectorTrainingSet(const std::string& out_dir, const DetectorDataOptions& o,
                              const std::function<void(const ProtocolProgress&)>& progress) {
  const std::string problem = o.Check();
  if (!problem.empty()) ThrowError("", "DetectorDataOptions", problem);
  const std::string work = out_dir + ".partial";
  std::error_code ec;
  fs::remove_all(work, ec);
  MakeDirectories(work);
  try {
    WriteInto(work, o, progress);
    fs::remove_all(out_dir, ec);
    fs::rename(work, out_dir);
  } catch (...) {
    fs::remove_all(work, ec);
    throw;
  }
}

}  // namespace dlppf
