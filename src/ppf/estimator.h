// Pose estimators behind one interface, and running one over the targets of a BOP split.
#ifndef DLPPF_SRC_PPF_ESTIMATOR_H_
#define DLPPF_SRC_PPF_ESTIMATOR_H_

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "datasets/bop.h"
#include "datasets/results.h"
#include "src/core/point_cloud.h"
#include "src/ppf/ppf.h"

namespace dlppf {

struct EstimateOutput {
  std::vector<PoseHypothesis> poses;  // T_cam_obj, best first
  PpfTiming timing;
  double total_ms = 0.0;
};

class PoseEstimator {
 public:
  virtual ~PoseEstimator() = default;
  virtual std::string Name() const = 0;
  // Builds (or loads) the model of `obj_id`, so that Estimate's time is the method's run time alone, as
  // BOP's `time` column is defined (models are built before the images). Estimate builds a model on first
  // use if it was not prepared. Thread-safe.
  virtual void Prepare(int obj_id) const = 0;
  // Finds object `obj_id` in a scene cloud (camera frame, normals facing the camera). Thread-safe.
  virtual EstimateOutput Estimate(const PointCloud& scene_cam, int obj_id) const = 0;
};

// dlppf's PPF (ppf.h) with one model per object, built from the dataset's models/ meshes on first use.
// `name` is what results and reports call it ("ppf": a crop's settings; "ppf-scene": the whole-scene
// settings, WholeSceneMatchOptions).
class PpfEstimator : public PoseEstimator {
 public:
  PpfEstimator(std::string models_dir, PpfModelOptions model_options = {}, PpfMatchOptions match_options = {},
               std::string name = "ppf");
  std::string Name() const override { return name_; }
  void Prepare(int obj_id) const override { Model(obj_id); }
  EstimateOutput Estimate(const PointCloud& scene_cam, int obj_id) const override;
  const PpfModel& Model(int obj_id) const;

 private:
  std::string models_dir_;
  PpfModelOptions model_options_;
  PpfMatchOptions match_options_;
  std::string name_;
  mutable std::mutex mutex_;
  mutable std::map<int, std::unique_ptr<PpfModel>> models_;
};

// The estimators by name: "ppf" (dlppf's PPF for a crop), "ppf-scene" (the same for a whole scene: the
// Vidal et al. baseline), "opencv-ppf", "pcl-ppf"; models from a BOP models/ folder.
std::vector<std::string> PoseEstimatorMethods();
std::unique_ptr<PoseEstimator> MakePoseEstimator(const std::string& method, const std::string& models_dir);

// kNone: the whole image. kGtMask / kGtSphere: the GT's visible mask, or the points within the object's
// radius of its GT centre (the estimator measured before a detector exists). kDetectionMask /
// kDetectionBox: a detection's modal mask (RLE) or its box, BOP's "6D localisation with default detections".
enum class CropMode { kNone, kGtMask, kGtSphere, kDetectionMask, kDetectionBox };
inline bool IsDetectionCrop(CropMode c) { return c == CropMode::kDetectionMask || c == CropMode::kDetectionBox; }

struct EstimateSplitOptions {
  std::string targets_file;   // empty: test_targets_bop19_<split>.json, else test_targets_bop19.json
  CropMode crop = CropMode::kNone;
  // For the detection crops: 2D detections (BOP/COCO JSON, datasets/results.h) of this split. For each
  // target the inst_count highest-scored detections of its class in its image are estimated, one pose
  // each; a target without detections gets no estimate. The detections' own per-image time (if >= 0) is
  // added to the image's time, as BOP counts the whole method.
  std::vector<Detection2D> detections;
  std::string detections_file;  // where `detections` came from, for error messages
  // A detection of a class without a model in models_info.json is an error (a detections file of another
  // dataset), unless this is set (a detector trained on more objects than the dataset holds): then it is
  // skipped and counted in EstimateSplitStats.
  bool skip_unknown_classes = false;
  int threads = 0;            // over targets; each target single-threaded
  size_t max_targets = 0;     // 0: every target; else this many, evenly spaced over the targets file
  // Sharding (a cluster's job array): shard_count > 0 keeps the targets whose index (after max_targets)
  // is shard_index modulo shard_count; `dlppf results merge` joins the shards' files.
  int shard_index = 0, shard_count = 0;
  // Called after each target (done of total, models built), from one thread at a time: the CLI's
  // progress bar.
  std::function<void(size_t done, size_t total)> progress;
  std::string Check() const;
};

// What one target's estimation took: the estimator's own time per cropped instance (the BOP `time`
// also counts reading the depth image, the cloud and its normals).
struct TargetRun {
  TestTarget target;
  std::vector<size_t> crop_points;       // per instance
  std::vector<EstimateOutput> outputs;   // per instance
  double seconds = 0.0;                  // everything after reading the depth image
  double detection_seconds = 0.0;        // the detections' own time for the image, if they gave one
};

// The model building that EstimateSplit did before timing the images (seconds per obj_id), and the
// detections it skipped (skip_unknown_classes).
struct ModelBuildTimes {
  std::map<int, double> seconds;
  size_t skipped_detections = 0;
  double Total() const;
};

// Runs `estimator` on every target of `split` (scene cloud from the depth image, organized normals,
// optionally cropped with the GT: the visible mask, or a sphere of the object's radius around the GT
// centre, so that the estimator can be measured before a detector exists). One estimate per target
// instance, best first; `time` is the sum of the image's estimation times, in seconds. The models of the
// targets' objects are built first (PoseEstimator::Prepare), outside every image's time (BOP's `time` is
// the method's per-image run time with its models ready); their build times go to `build_times`.
std::vector<PoseEstimate> EstimateSplit(const std::string& dataset_dir, const std::string& split,
                                        const PoseEstimator& estimator, const EstimateSplitOptions& options,
                                        std::vector<TargetRun>* runs = nullptr,
                                        ModelBuildTimes* build_times = nullptr);

}  // namespace dlppf

#endif  // DLPPF_SRC_PPF_ESTIMATOR_H_
