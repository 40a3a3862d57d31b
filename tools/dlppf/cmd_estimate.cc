// dlppf estimate
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "datasets/results.h"
#include "src/core/error.h"
#include "src/core/depth_filter.h"
#include "src/core/file_io.h"
#include "src/core/mesh.h"
#include "src/core/normals.h"
#include "src/core/ply.h"
#include "src/core/point_cloud.h"
#include "src/ppf/estimator.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"
#include "tools/dlppf/progress.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf estimate --dataset DIR --split S --method ppf|ppf-scene|opencv-ppf|pcl-ppf --out results.csv\n"
    "                      [--targets FILE] [--crop none|gt-mask|gt-sphere|detection-mask|detection-box]\n"
    "                      [--detections FILE [--skip-unknown-classes]] [--threads N] [--shard K/N] [--quiet]\n\n"
    "Runs a pose estimator on every target of a BOP split and writes a BOP19 results CSV (the time of each\n"
    "image filled in). The scene cloud comes from the depth image with organized normals; --crop gt-mask\n"
    "keeps the target's visible mask, --crop gt-sphere the points within the object's radius of its GT\n"
    "centre (measuring the estimator before a detector exists). --detections FILE (BOP 2D detections JSON:\n"
    "BOP's default detections, CNOS, Mask R-CNN or `dlppf detect`) runs BOP's \"6D localisation with default\n"
    "detections\": each target's inst_count best-scored detections of its class, cropped by the detection's\n"
    "mask (--crop detection-mask, the default with --detections) or box (detection-box); a detection of a\n"
    "class without a model is an error, or skipped with --skip-unknown-classes. Methods: ppf (dlppf's point pair features),\n"
    "opencv-ppf (OpenCV's PPF3DDetector + ICP, a peer), pcl-ppf (PCL's PPFRegistration, a peer).\n"
    "Every object's model is built before the first image and its build time printed apart: the CSV's\n"
    "time column is BOP's, the per-image run time with the models ready. A progress bar with ETA is drawn on\n"
    "stderr when it is a terminal (not with --quiet). Depth images may be .png, .tif/.tiff or .exr.\n\n"
    "       dlppf estimate --scene DEPTH.png|SCAN.ply --model MODEL.ply --out POSE.json [--method M]\n"
    "                      [--camera camera.json | --intrinsics fx,fy,cx,cy] [--depth-scale S] [--rgb RGB.png]\n\n"
    "One scene: a depth PNG (value x depth scale = mm; intrinsics from a BOP camera.json or --intrinsics; the\n"
    "camera.json's depth_scale unless --depth-scale; its depth_decimation honoured) or a PLY scan (mm, in the sensor's frame; its normals,\n"
    "or PCA normals of 10 neighbours, turned towards the sensor at the origin), and a model PLY (mm). Prints\n"
    "T_scene_model (the model's pose in the scene's frame, the model's own origin) and writes it to POSE.json,\n"
    "and POSE.png: the model's points drawn in that pose over the scene (the RGB image, else the depth).\n";

// The model centred on its bounding box, as BOP models are: PPF's pose clustering compares the poses of
// the model's origin, which for a scan far from its origin (OpenCV's parasaurolophus: 0.7 m) is not a
// point of the object. Returns the centre c; poses of the centred model convert by t -= R c.
Eigen::Vector3d CentreModel(TriangleMesh* mesh) {
  const Eigen::Vector3d c = ComputeAabb(mesh->vertices).Center();
  for (Eigen::Vector3f& v : mesh->vertices) v -= c.cast<float>();
  return c;
}

// Draws the model's points at T_view_model into `image` (green, nearest first), seen through K.
void DrawModel(const TriangleMesh& model, const Pose& T_view_model, const PinholeIntrinsics& K, RgbImage* image) {
  const PointCloud samples = SampleSurfaceUniform(model, 20000, 1);
  for (const Eigen::Vector3f& p : samples.points) {
    const Eigen::Vector3d q = T_view_model * p.cast<double>();
    if (q.z() <= 0) continue;
    const Eigen::Vector2d uv = K.Project(q);
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (u < 0 || v < 0 || u >= image->width || v >= image->height) continue;
    image->at(u, v, 0) = static_cast<uint8_t>(image->at(u, v, 0) / 3);
    image->at(u, v, 1) = 255;
    image->at(u, v, 2) = static_cast<uint8_t>(image->at(u, v, 2) / 3);
  }
}

// Depth (mm) as grey, near bright; 0 (no measurement) black.
RgbImage DepthAsGrey(const DepthImage& depth) {
  float lo = 1e30f, hi = 0.0f;
  for (float z : depth.data)
    if (z > 0) lo = std::min(lo, z), hi = std::max(hi, z);
  RgbImage img(depth.width, depth.height, 3, 0);
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!(z > 0)) continue;
      const uint8_t g = static_cast<uint8_t>(60 + 195 * (hi > lo ? (hi - z) / (hi - lo) : 1.0f));
      for (int c = 0; c < 3; ++c) img.at(u, v, c) = g;
    }
  return img;
}

int RunEstimateScene(const Args& a) {
  const std::string scene_path = a.RequiredString("scene");
  const std::string model_path = a.RequiredString("model");
  const std::string out = a.RequiredString("out");
  const std::string method = a.String("method", "ppf");
  CheckMethod(method);
  for (const char* only_split : {"dataset", "split", "targets", "crop", "detections", "threads", "shard"})
    if (a.Has(only_split)) ThrowError("", std::string("--") + only_split, "is for a dataset's split, not for --scene");
  const auto ends_with = [](const std::string& s, const std::string& e) {
    return s.size() >= e.size() && std::equal(e.rbegin(), e.rend(), s.rbegin(), [](char x, char y) { return std::tolower(x) == y; });
  };
  const bool is_png = ends_with(scene_path, ".png"), is_ply = ends_with(scene_path, ".ply");
  if (!is_png && !is_ply) ThrowError(scene_path, "--scene", "expected a depth .png or a .ply scan");
  TriangleMesh model = ReadPly(model_path);
  if (model.faces.empty()) ThrowError(model_path, "--model", "the model needs faces (a mesh, for its surface sampling)");
  const Eigen::Vector3d centre = CentreModel(&model);

  // The scene cloud in the sensor's frame, normals facing the sensor; the overlay's camera and background.
  PointCloud scene;
  PinholeIntrinsics K_view;
  Pose T_view_scene = Pose::Identity();
  RgbImage background;
  if (is_png) {
    PinholeIntrinsics K;
    std::optional<double> scale;
    int decimation = 1;
    if (a.Has("camera") == a.Has("intrinsics")) ThrowError("", "--camera", "a depth PNG needs exactly one of --camera and --intrinsics");
    if (a.Has("camera")) {
      const CameraInfo ci = ReadCameraInfo(a.String("camera", ""));
      K = ci.intrinsics;
      scale = ci.depth_scale;
      if (ci.depth_decimation) decimation = *ci.depth_decimation;
    } else {
      std::vector<double> v;
      std::stringstream ss(a.String("intrinsics", ""));
      for (std::string tok; std::getline(ss, tok, ',');) {
        char* end = nullptr;
        v.push_back(std::strtod(tok.c_str(), &end));
        if (tok.empty() || *end || !std::isfinite(v.back())) v.back() = NAN;
      }
      if (v.size() != 4 || !std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }) || v[0] <= 0 || v[1] <= 0)
        ThrowError("", "--intrinsics", "expected fx,fy,cx,cy (px, fx and fy > 0)");
      K.fx = v[0], K.fy = v[1], K.cx = v[2], K.cy = v[3];
    }
    if (a.Has("depth-scale")) scale = a.Double("depth-scale", 1.0);
    if (!scale || !(*scale > 0)) ThrowError("", "--depth-scale", "expected a depth scale > 0 (mm per PNG unit), from --camera or --depth-scale");
    const DepthImage depth = ReadDepthPng(scene_path, *scale);
    if (a.Has("camera") && (depth.width != K.width || depth.height != K.height))
      ThrowError(scene_path, "size", std::to_string(depth.width) + "x" + std::to_string(depth.height) + ", the camera's is " +
                 std::to_string(K.width) + "x" + std::to_string(K.height));
    K.width = depth.width;
    K.height = depth.height;
    // dlppf's colour-registered PNGs of a decimated stream (camera.json's depth_decimation): estimated on
    // the measured grid, as `dlppf estimate` does for a split.
    const DepthImage measured = SubsampleAlignedDepth(depth, decimation);
    const PinholeIntrinsics K_measured = DecimatedIntrinsics(K, decimation);
    const PointCloud cloud = DepthToPointCloud(measured, K_measured, /*organized=*/true);
    std::vector<size_t> all;
    for (size_t i = 0; i < cloud.points.size(); ++i)
      if (cloud.points[i].allFinite()) all.push_back(i);
    if (all.empty()) ThrowError(scene_path, "depth", "no valid depth in the image");
    scene = SelectWithPcaNormals(cloud, K_measured, all, SamplingScaledPcaNormals());
    K_view = K;
    background = a.Has("rgb") ? ReadRgb(a.String("rgb", "")) : DepthAsGrey(depth);
    if (background.width != K.width || background.height != K.height)
      ThrowError(a.String("rgb", ""), "--rgb", "its size is not the depth image's");
  } else {
    for (const char* png_only : {"camera", "intrinsics", "depth-scale", "rgb"})
      if (a.Has(png_only)) ThrowError("", std::string("--") + png_only, "is for a depth PNG scene, not a PLY scan");
    const TriangleMesh scan = ReadPly(scene_path);
    if (scan.vertices.empty()) ThrowError(scene_path, "vertex", "the scan has no points");
    if (scan.HasNormals()) {
      for (size_t i = 0; i < scan.vertices.size(); ++i) {
        Eigen::Vector3f n = scan.normals[i];
        if (!n.allFinite() || n.norm() < 1e-6f) continue;  // a scanner's "no normal": the point is dropped
        n.normalize();
        if (n.dot(scan.vertices[i]) > 0) n = -n;  // towards the sensor
        scene.points.push_back(scan.vertices[i]);
        scene.normals.push_back(n);
      }
      if (scene.points.empty()) ThrowError(scene_path, "nx", "no point has a usable normal");
    } else {
      scene.points = scan.vertices;
      KnnNormalOptions ko;
      ko.k = 10;
      EstimateNormalsKnn(&scene, ko);
    }
    // The overlay's virtual camera at the sensor, looking at the scan's centroid, fitting its extent.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3f& p : scene.points) mean += p.cast<double>() / scene.size();
    const Eigen::Vector3d z = mean.normalized();
    const Eigen::Vector3d x = (std::abs(z.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX()).cross(z).normalized();
    Eigen::Matrix3d R_scene_view;
    R_scene_view << x, z.cross(x), z;
    T_view_scene = MakePose(R_scene_view.transpose(), Eigen::Vector3d::Zero());
    double extent = 1e-3;
    for (const Eigen::Vector3f& p : scene.points) {
      const Eigen::Vector3d q = T_view_scene * p.cast<double>();
      if (q.z() > 0) extent = std::max({extent, std::abs(q.x() / q.z()), std::abs(q.y() / q.z())});
    }
    K_view = PinholeIntrinsics{640, 480, 230.0 / extent, 230.0 / extent, 319.5, 239.5};
    DepthImage view_depth(640, 480);
    for (const Eigen::Vector3f& p : scene.points) {
      const Eigen::Vector3d q = T_view_scene * p.cast<double>();
      if (q.z() <= 0) continue;
      const Eigen::Vector2d uv = K_view.Project(q);
      const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
      if (u < 0 || v < 0 || u >= 640 || v >= 480) continue;
      float& d = view_depth.at(u, v);
      if (d == 0 || q.z() < d) d = static_cast<float>(q.z());
    }
    background = DepthAsGrey(view_depth);
    // Estimated in the view's frame (z forward, as the estimators' projective look-ups assume).
    scene = TransformPointCloud(scene, T_view_scene);
  }

  // The estimator reads models/obj_000001.ply: the centred model in a folder of its own.
  const std::string models =
      (std::filesystem::temp_directory_path() / ("dlppf_scene_models_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(models);
  WritePly(models + "/obj_000001.ply", model);
  std::unique_ptr<PoseEstimator> estimator;
  EstimateOutput result;
  double build_s = 0.0;
  try {
    estimator = MakePoseEstimator(method, models);
    const auto t0 = std::chrono::steady_clock::now();
    estimator->Prepare(1);
    build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    result = estimator->Estimate(scene, 1);
  } catch (...) {
    std::filesystem::remove_all(models);
    throw;
  }
  std::filesystem::remove_all(models);
  if (result.poses.empty()) ThrowError(scene_path, "--scene", method + " found no pose of the model");
  const PoseHypothesis& best = result.poses.front();
  // Back to the scene's frame and the model's own origin: p_centred = p - c.
  const Pose T_scene_centred = T_view_scene.inverse() * best.T_cam_obj;
  const Pose T_scene_model =
      MakePose(T_scene_centred.linear(), T_scene_centred.translation() - T_scene_centred.linear() * centre);

  nlohmann::ordered_json j;
  j["format"] = "dlppf-scene-pose-1";
  j["scene"] = scene_path;
  j["model"] = model_path;
  j["method"] = method;
  std::vector<double> R, t;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R.push_back(T_scene_model.linear()(r, c));
  for (int r = 0; r < 3; ++r) t.push_back(T_scene_model.translation()(r));
  j["R_scene_model"] = R;
  j["t_scene_model_mm"] = t;
  j["score"] = best.score;
  j["scene_points"] = scene.size();
  j["estimate_ms"] = result.total_ms;
  j["model_build_s"] = build_s;
  std::filesystem::path png(out);
  png.replace_extension(".png");
  DrawModel(model, best.T_cam_obj, K_view, &background);
  WriteRgb(png.string(), background);
  WriteFileAtomic(out, j.dump(1) + "\n");
  std::printf("T_scene_model (%s, score %.4f, %zu scene points, %.1f ms; model built in %.2f s):\n", method.c_str(),
              best.score, scene.size(), result.total_ms, build_s);
  for (int r = 0; r < 3; ++r)
    std::printf("  %10.6f %10.6f %10.6f  %10.3f\n", T_scene_model.linear()(r, 0), T_scene_model.linear()(r, 1),
                T_scene_model.linear()(r, 2), T_scene_model.translation()(r));
  std::printf("wrote %s and %s\n", out.c_str(), png.string().c_str());
  return 0;
}

}  // namespace

int RunEstimate(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const Args a(argv, {"dataset", "split", "method", "out", "targets", "crop", "detections", "threads", "shard", "scene",
                      "model", "camera", "intrinsics", "depth-scale", "rgb"}, {"skip-unknown-classes", "quiet"});
  if (a.Has("scene")) return RunEstimateScene(a);
  for (const char* scene_only : {"model", "camera", "intrinsics", "depth-scale", "rgb"})
    if (a.Has(scene_only)) ThrowError("", std::string("--") + scene_only, "is for --scene");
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
  const bool detection_crop = IsDetectionCrop(o.crop);
  if (detection_crop && o.detections_file.empty()) ThrowError("", "--detections", "--crop " + crop + " needs a detections file");
  if (!detection_crop && !o.detections_file.empty())
    ThrowError("", "--crop", "--detections needs --crop detection-mask or detection-box, got '" + crop + "'");
  if (detection_crop) o.detections = ReadDetections(o.detections_file);
  o.skip_unknown_classes = a.Flag("skip-unknown-classes");
  if (o.skip_unknown_classes && !detection_crop) ThrowError("", "--skip-unknown-classes", "is for --detections");
  const double threads = a.Double("threads", 0);
  if (threads < 0 || threads > 256 || threads != std::floor(threads)) ThrowError("", "--threads", "expected an integer in [0, 256]");
  o.threads = static_cast<int>(threads);
  a.Shard("shard", &o.shard_index, &o.shard_count);
  const std::unique_ptr<PoseEstimator> estimator = MakePoseEstimator(method, BopPaths(dataset).ModelsDir());
  const auto t0 = std::chrono::steady_clock::now();
  ModelBuildTimes built;
  ProgressBar bar("estimate", a.Flag("quiet"));
  o.progress = [&](size_t done, size_t total) { bar.Update(done, total); };
  const std::vector<PoseEstimate> results = EstimateSplit(dataset, split, *estimator, o, nullptr, &built);
  bar.Finish();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("built %zu models in %.2f s (not in the time column):", built.seconds.size(), built.Total());
  for (const auto& kv : built.seconds) std::printf(" obj %d %.2f s", kv.first, kv.second);
  std::printf("\n");
  if (built.skipped_detections) std::printf("skipped %zu detections of classes without a model\n", built.skipped_detections);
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
