// dlppf estimate
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "src/core/file_io.h"
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "datasets/bop_dataset.h"
#include "datasets/results.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/ppf/estimator.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf estimate --dataset DIR --split S --method ppf|opencv-ppf|pcl-ppf --out results.csv\n"
    "                      [--targets FILE] [--crop none|gt-mask|gt-sphere|detection-mask|detection-box]\n"
    "                      [--detections FILE] [--threads N] [--shard K/N]\n\n"
    "Runs a pose estimator on every target of a BOP split and writes a BOP19 results CSV (the time of each\n"
    "image filled in). The scene cloud comes from the depth image with organized normals; --crop gt-mask\n"
    "keeps the target's visible mask, --crop gt-sphere the points within the object's radius of its GT\n"
    "centre (measuring the estimator before a detector exists). --detections FILE (BOP 2D detections JSON:\n"
    "BOP's default detections, CNOS, Mask R-CNN or `dlppf detect`) runs BOP's \"6D localisation with default\n"
    "detections\": each target's inst_count best-scored detections of its class, cropped by the detection's\n"
    "mask (--crop detection-mask, the default with --detections) or box (detection-box). Methods: ppf (dlppf's point pair features),\n"
    "opencv-ppf (OpenCV's PPF3DDetector + ICP, a peer), pcl-ppf (PCL's PPFRegistration, a peer).\n"
    "Every object's model is built before the first image and its build time printed apart: the CSV's\n"
    "time column is BOP's, the per-image run time with the models ready.\n";

}  // namespace

int RunEstimate(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const Args a(argv, {"dataset", "split", "method", "out", "targets", "crop", "detections", "threads", "shard"}, {});
  const std::string dataset = a.RequiredString("dataset");
  const std::string split = a.RequiredString("split");
  const std::string out = a.RequiredString("out");
  const std::string method = a.String("method", "ppf");
  CheckMethod(method);
  if (!DirectoryExists(dataset)) ThrowError(dataset, "--dataset", "not a directory");
  EstimateSplitOptions o;
  o.targets_file = a.String("targets", "");
  o.detections_file = a.String("detections", "");
  const std::string crop = a.String("crop", o.detections_file.empty() ? "none" : "detection-mask");
  if (crop == "none") o.crop = CropMode::kNone;
  else if (crop == "gt-mask") o.crop = CropMode::kGtMask;
  else if (crop == "gt-sphere") o.crop = CropMode::kGtSphere;
  else if (crop == "detection-mask") o.crop = CropMode::kDetectionMask;
  else if (crop == "detection-box") o.crop = CropMode::kDetectionBox;
  else ThrowError("", "--crop", "expected none, gt-mask, gt-sphere, detection-mask or detection-box, got '" + crop + "'");
  const bool detection_crop = o.crop == CropMode::kDetectionMask || o.crop == CropMode::kDetectionBox;
  if (detection_crop && o.detections_file.empty()) ThrowError("", "--detections", "--crop " + crop + " needs a detections file");
  if (!detection_crop && !o.detections_file.empty())
    ThrowError("", "--crop", "--detections needs --crop detection-mask or detection-box, got '" + crop + "'");
  if (detection_crop) o.detections = ReadDetections(o.detections_file);
  const double threads = a.Double("threads", 0);
  if (threads < 0 || threads > 256 || threads != std::floor(threads)) ThrowError("", "--threads", "expected an integer in [0, 256]");
  o.threads = static_cast<int>(threads);
  a.Shard("shard", &o.shard_index, &o.shard_count);
  const std::unique_ptr<PoseEstimator> estimator = MakePoseEstimator(method, BopPaths(dataset).ModelsDir());
  const auto t0 = std::chrono::steady_clock::now();
  ModelBuildTimes built;
  const std::vector<PoseEstimate> results = EstimateSplit(dataset, split, *estimator, o, nullptr, &built);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("built %zu models in %.2f s (not in the time column):", built.seconds.size(), built.Total());
  for (const auto& kv : built.seconds) std::printf(" obj %d %.2f s", kv.first, kv.second);
  std::printf("\n");
  WriteBopResults(out, results);
  if (o.shard_count > 0) {
    // The shard's identity beside its results, for `dlppf results merge`.
    const nlohmann::json side = {{"format", "dlppf-results-shard-1"}, {"shard", {o.shard_index, o.shard_count}},
                                 {"dataset", dataset}, {"split", split}, {"method", method}, {"crop", crop},
                                 {"targets", o.targets_file}, {"detections", o.detections_file}};
    WriteFileAtomic(out + ".shard.json", side.dump(1) + "\n");
  }
  std::printf("wrote %zu estimates to %s (%s, crop %s) in %.1f s\n", results.size(), out.c_str(), method.c_str(),
              crop.c_str(), s);
  return 0;
}

}  // namespace dlppf
