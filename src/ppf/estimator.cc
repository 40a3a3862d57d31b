#include "src/ppf/estimator.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <filesystem>
#include <limits>
#include <tuple>
#include <thread>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "src/core/depth_filter.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/normals.h"
#include "src/core/ply.h"

namespace dlppf {
namespace fs = std::filesystem;

PpfEstimator::PpfEstimator(std::string models_dir, PpfModelOptions model_options, PpfMatchOptions match_options,
                           std::string name)
    : models_dir_(std::move(models_dir)), model_options_(model_options), match_options_(match_options),
      name_(std::move(name)) {
  std::string problem = model_options_.Check();
  if (problem.empty()) problem = match_options_.Check();
  if (!problem.empty()) ThrowError("", "PpfEstimator", problem);
}

const PpfModel& PpfEstimator::Model(int obj_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = models_.find(obj_id);
  if (it == models_.end()) {
    const std::string path = (fs::path(models_dir_) / ("obj_" + Id6(obj_id) + ".ply")).string();
    it = models_.emplace(obj_id, std::make_unique<PpfModel>(BuildPpfModel(ReadPly(path), model_options_))).first;
  }
  return *it->second;
}

EstimateOutput PpfEstimator::Estimate(const PointCloud& scene, int obj_id) const {
  const PpfModel& model = Model(obj_id);
  const auto t0 = std::chrono::steady_clock::now();
  const PpfResult r = MatchPpf(model, scene, match_options_);
  EstimateOutput out;
  out.poses = r.poses;
  out.timing = r.timing;
  out.total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::string EstimateSplitOptions::Check() const {
  if (threads < 0) return "threads must be >= 0";
  if (shard_count < 0 || (shard_count > 0 && (shard_index < 0 || shard_index >= shard_count)))
    return "shard must be K/N with 0 <= K < N";
  const bool detection_crop = IsDetectionCrop(crop);
  if (detection_crop && detections_file.empty()) return "the detection crops need a detections file";
  if (!detection_crop && !detections.empty()) return "detections are used only by the detection crops";
  return "";
}

double ModelBuildTimes::Total() const {
  double total = 0.0;
  for (const auto& kv : seconds) total += kv.second;
  return total;
}

namespace {

// What every target of one EstimateSplit call shares.
struct SplitContext {
  const BopPaths* paths;
  std::string split;
  const EstimateSplitOptions* opt;
  ModelsInfo info;
  int decimation = 1;
  bool gt_crop = false, detection_crop = false;
  std::map<int, SceneAnnotations> scenes;
  // Detections per (scene, image, class), best first, and each image's detection time.
  std::map<std::tuple<int, int, int>, std::vector<const Detection2D*>> detections_of;
  std::map<std::pair<int, int>, double> detection_time;
};

// The split's targets (the targets file), every N-th for max_targets, this shard's.
std::vector<TestTarget> SelectTargets(const BopPaths& paths, const std::string& dataset_dir, const std::string& split,
                                      const EstimateSplitOptions& opt) {
  const std::string targets_path = opt.targets_file.empty() ? paths.FindTestTargets(split) : opt.targets_file;
  if (targets_path.empty()) ThrowError(dataset_dir, "targets", "no test_targets_bop19 file; pass one with --targets");
  std::vector<TestTarget> targets = ReadTestTargets(targets_path);
  if (opt.max_targets > 0 && targets.size() > opt.max_targets) {
    std::vector<TestTarget> subset;
    for (size_t k = 0; k < opt.max_targets; ++k) subset.push_back(targets[k * targets.size() / opt.max_targets]);
    targets = subset;
  }
  if (opt.shard_count > 0) {
    std::vector<TestTarget> mine;
    for (size_t k = 0; k < targets.size(); ++k)
      if (k % size_t(opt.shard_count) == size_t(opt.shard_index)) mine.push_back(targets[k]);
    targets = mine;
  }
  return targets;
}

// The GT is needed by the GT crops only: a test split whose GT is withheld (BOP's newer datasets) runs
// with detections or whole images from its cameras alone.
SceneAnnotations ReadTargetScene(const SplitContext& c, int scene_id) {
  if (c.gt_crop || FileExists(c.paths->SceneGtJson(c.split, scene_id))) return ReadScene(*c.paths, c.split, scene_id);
  SceneAnnotations s;
  s.cameras = ReadSceneCameras(c.paths->SceneCameraJson(c.split, scene_id));
  return s;
}

// The detections indexed per (scene, image, class), each checked against the split it claims; with a
// detection crop every detected image must exist (a detections file of another split would silently
// match nothing).
void IndexDetections(SplitContext* c, ModelBuildTimes* built) {
  const EstimateSplitOptions& opt = *c->opt;
  for (size_t k = 0; k < opt.detections.size(); ++k) {
    const Detection2D& d = opt.detections[k];
    const std::string where = "[" + std::to_string(k) + "]";
    if (!c->info.count(d.category_id)) {
      if (opt.skip_unknown_classes) {
        ++built->skipped_detections;
        continue;
      }
      ThrowError(opt.detections_file, where + ".category_id",
                 "class " + std::to_string(d.category_id) + " is not an object of " + c->paths->ModelsInfo() +
                     " (--skip-unknown-classes skips such detections)");
    }
    if (!FileExists(c->paths->SceneCameraJson(c->split, d.scene_id)))
      ThrowError(opt.detections_file, where + ".scene_id", "scene " + std::to_string(d.scene_id) + " is not in split " + c->split);
    c->detections_of[{d.scene_id, d.image_id, d.category_id}].push_back(&d);
    if (d.time >= 0) c->detection_time[{d.scene_id, d.image_id}] = d.time;
  }
  for (auto& kv : c->detections_of)
    std::stable_sort(kv.second.begin(), kv.second.end(),
                     [](const Detection2D* a, const Detection2D* b) { return a->score > b->score; });
  if (!c->detection_crop) return;
  for (const auto& kv : c->detections_of) {
    const int scene_id = std::get<0>(kv.first), im_id = std::get<1>(kv.first);
    if (!c->scenes.count(scene_id)) c->scenes[scene_id] = ReadTargetScene(*c, scene_id);
    if (!c->scenes[scene_id].cameras.count(im_id))
      ThrowError(opt.detections_file, "image_id " + std::to_string(im_id),
                 "no such image in scene " + std::to_string(scene_id) + " of split " + c->split);
  }
}

// A detection's mask on the colour grid: its segmentation (--crop detection-mask) or its box, which covers
// the pixels whose centres lie inside it.
MaskImage DetectionMask(const SplitContext& c, const TestTarget& t, const Detection2D& d, int width, int height) {
  const EstimateSplitOptions& opt = *c.opt;
  MaskImage mask_color(width, height);
  if (opt.crop == CropMode::kDetectionMask) {
    if (!d.segmentation)
      ThrowError(opt.detections_file, "detection of obj " + std::to_string(d.category_id) + " in image " +
                 std::to_string(t.scene_id) + "/" + std::to_string(t.im_id), "no segmentation for --crop detection-mask");
    if (d.segmentation->width != width || d.segmentation->height != height)
      ThrowError(opt.detections_file, "segmentation.size", "[" + std::to_string(d.segmentation->height) + ", " +
                 std::to_string(d.segmentation->width) + "] is not the image's [" + std::to_string(height) + ", " +
                 std::to_string(width) + "]");
    return RleToMask(*d.segmentation);
  }
  const int x0 = std::max(0, static_cast<int>(std::ceil(d.bbox[0] - 0.5)));
  const int y0 = std::max(0, static_cast<int>(std::ceil(d.bbox[1] - 0.5)));
  const int x1 = std::min(width, static_cast<int>(std::ceil(d.bbox[0] + d.bbox[2] - 0.5)));
  const int y1 = std::min(height, static_cast<int>(std::ceil(d.bbox[1] + d.bbox[3] - 0.5)));
  for (int v = y0; v < y1; ++v)
    for (int u = x0; u < x1; ++u) mask_color.at(u, v) = 255;
  return mask_color;
}

// The target's crops of the organized cloud (its points and their normals, from their neighbours on the
// whole grid: SamplingScaledPcaNormals, as the pipeline's): the whole image, each of the inst_count best
// detections, or each GT instance's visible mask or bounding sphere.
std::vector<PointCloud> TargetCrops(const SplitContext& c, const TestTarget& t, const SceneAnnotations& s,
                                    const PointCloud& cloud, const PinholeIntrinsics& K_color, const PinholeIntrinsics& K) {
  const EstimateSplitOptions& opt = *c.opt;
  std::vector<PointCloud> crops;
  auto crop_of = [&](const std::function<bool(size_t)>& inside) {
    std::vector<size_t> sel;
    for (size_t i = 0; i < cloud.points.size(); ++i)
      if (cloud.points[i].allFinite() && inside(i)) sel.push_back(i);
    crops.push_back(SelectWithPcaNormals(cloud, K, sel, SamplingScaledPcaNormals()));
  };
  if (opt.crop == CropMode::kNone) {
    crop_of([](size_t) { return true; });
    return crops;
  }
  if (c.detection_crop) {
    const auto dets = c.detections_of.find({t.scene_id, t.im_id, t.obj_id});
    const size_t n = dets == c.detections_of.end() ? 0 : std::min<size_t>(dets->second.size(), t.inst_count);
    for (size_t k = 0; k < n; ++k) {
      const MaskImage mask = MaskOnDepthGrid(DetectionMask(c, t, *dets->second[k], K_color.width, K_color.height), K_color, K);
      crop_of([&](size_t i) { return mask.data[i] != 0; });
    }
    return crops;
  }
  // The GT crops: the GT instances of the target's object.
  const auto gt_it = s.gt.find(t.im_id);
  if (gt_it == s.gt.end()) ThrowError(c.paths->SceneGtJson(c.split, t.scene_id), std::to_string(t.im_id), "image of a target has no GT");
  for (size_t g = 0; g < gt_it->second.size(); ++g) {
    if (gt_it->second[g].obj_id != t.obj_id) continue;
    if (opt.crop == CropMode::kGtMask) {
      // The mask is on the colour grid: measurement (u, v) sits at colour pixel (d u, d v).
      const MaskImage mask =
          MaskOnDepthGrid(ReadMask(c.paths->MaskVisibPath(c.split, t.scene_id, t.im_id, static_cast<int>(g))), K_color, K);
      crop_of([&](size_t i) { return mask.data[i] != 0; });
    } else {
      const Eigen::Vector3f centre = gt_it->second[g].cam_t_m2c.cast<float>();  // model origin = box centre
      const float r = static_cast<float>(0.5 * c.info.at(t.obj_id).diameter);
      crop_of([&](size_t i) { return (cloud.points[i] - centre).norm() <= r; });
    }
    if (static_cast<int>(crops.size()) >= t.inst_count) break;
  }
  return crops;
}

struct Job {
  TargetRun run;
  std::vector<PoseEstimate> estimates;
};

// One target: its depth on the measured grid, its crops, the estimator on each (the best pose of each
// becomes an estimate), timed from the cloud on.
void EstimateTarget(const SplitContext& c, const PoseEstimator& estimator, Job* job) {
  const TestTarget& t = job->run.target;
  const SceneAnnotations& s = c.scenes.at(t.scene_id);
  const auto cam_it = s.cameras.find(t.im_id);
  if (cam_it == s.cameras.end())
    ThrowError(c.paths->SceneCameraJson(c.split, t.scene_id), "[\"" + std::to_string(t.im_id) + "\"]", "image of a target missing");
  const SceneCamera& cam = cam_it->second;
  const DepthImage aligned = ReadDepth(c.paths->FindDepthPath(c.split, t.scene_id, t.im_id), cam.depth_scale);
  const DepthImage depth = SubsampleAlignedDepth(aligned, c.decimation);
  const PinholeIntrinsics K_color = PinholeIntrinsics::FromK(cam.cam_K, aligned.width, aligned.height);
  const PinholeIntrinsics K = DecimatedIntrinsics(K_color, c.decimation);
  const auto t0 = std::chrono::steady_clock::now();
  const PointCloud cloud = DepthToPointCloud(depth, K, /*organized=*/true);
  for (const PointCloud& crop : TargetCrops(c, t, s, cloud, K_color, K)) {
    const EstimateOutput out = estimator.Estimate(crop, t.obj_id);
    job->run.crop_points.push_back(crop.size());
    job->run.outputs.push_back(out);
    if (!out.poses.empty()) {
      PoseEstimate e;
      e.scene_id = t.scene_id;
      e.im_id = t.im_id;
      e.obj_id = t.obj_id;
      e.score = out.poses[0].score;
      e.R = out.poses[0].T_cam_obj.linear();
      e.t = out.poses[0].T_cam_obj.translation();
      job->estimates.push_back(e);
    }
  }
  job->run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (c.detection_crop && !job->run.outputs.empty()) {
    const auto dt = c.detection_time.find({t.scene_id, t.im_id});
    if (dt != c.detection_time.end()) job->run.detection_seconds = dt->second;
  }
}

}  // namespace

std::vector<PoseEstimate> EstimateSplit(const std::string& dataset_dir, const std::string& split,
                                        const PoseEstimator& estimator, const EstimateSplitOptions& opt,
                                        std::vector<TargetRun>* runs, ModelBuildTimes* build_times) {
  const std::string problem = opt.Check();
  if (!problem.empty()) ThrowError("", "EstimateSplitOptions", problem);
  const BopPaths paths(dataset_dir);
  paths.RequireSplit(split);
  const std::vector<TestTarget> targets = SelectTargets(paths, dataset_dir, split, opt);
  SplitContext c;
  c.paths = &paths;
  c.split = split;
  c.opt = &opt;
  c.info = ReadModelsInfo(paths.ModelsInfo());
  // A split written from a decimated depth stream: the estimator works on the measured grid (every
  // depth_decimation-th pixel of the colour-registered PNGs), not on rs2::align's rectangles.
  if (FileExists(paths.SplitCameraJson(split))) {
    const CameraInfo ci = ReadCameraInfo(paths.SplitCameraJson(split));
    if (ci.depth_decimation) c.decimation = *ci.depth_decimation;
  }
  c.gt_crop = opt.crop == CropMode::kGtMask || opt.crop == CropMode::kGtSphere;
  c.detection_crop = IsDetectionCrop(opt.crop);
  for (const TestTarget& t : targets)
    if (!c.scenes.count(t.scene_id)) c.scenes[t.scene_id] = ReadTargetScene(c, t.scene_id);
  ModelBuildTimes built;
  IndexDetections(&c, &built);
  // The models, once the inputs are known good, each timed alone: none of it belongs to an image's time.
  for (const TestTarget& t : targets) {
    if (built.seconds.count(t.obj_id)) continue;
    const auto t0 = std::chrono::steady_clock::now();
    estimator.Prepare(t.obj_id);
    built.seconds[t.obj_id] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  if (build_times) *build_times = built;

  std::vector<Job> jobs(targets.size());
  for (size_t j = 0; j < targets.size(); ++j) jobs[j].run.target = targets[j];
  std::atomic<size_t> next{0};
  std::mutex failure_mutex;  // also serialises the progress calls
  std::string failure;
  size_t finished = 0;
  auto worker = [&]() {
    for (size_t j = next++; j < jobs.size(); j = next++) {
      try {
        EstimateTarget(c, estimator, &jobs[j]);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (failure.empty()) failure = e.what();
      }
      if (opt.progress) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        opt.progress(++finished, jobs.size());
      }
    }
  };
  const int n = opt.threads > 0 ? opt.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int k = 0; k < n; ++k) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  if (!failure.empty()) throw Error(failure);
  // BOP: the time of an image is the total time of its estimates, shared by all of them.
  std::map<std::pair<int, int>, double> image_time;
  std::map<std::pair<int, int>, double> image_detection_time;
  for (const Job& j : jobs) {
    const std::pair<int, int> image{j.run.target.scene_id, j.run.target.im_id};
    image_time[image] += j.run.seconds;
    image_detection_time[image] = std::max(image_detection_time[image], j.run.detection_seconds);
  }
  for (auto& kv : image_time) kv.second += image_detection_time[kv.first];  // once per image
  std::vector<PoseEstimate> out;
  for (const Job& j : jobs) {
    for (PoseEstimate e : j.estimates) {
      e.time = image_time.at({e.scene_id, e.im_id});
      out.push_back(e);
    }
  }
  if (runs) {
    runs->clear();
    for (Job& j : jobs) runs->push_back(std::move(j.run));
  }
  return out;
}

}  // namespace dlppf
