#include "eval/vis.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "eval/gt_info.h"
#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace fs = std::filesystem;

std::string VisOptions::Check() const {
  if (max_images < 1) return "max_images must be at least 1";
  if (top_n < 0) return "top_n must be 0 (all) or more";
  return "";
}

namespace {

// Distinct colours (RGB) for the estimates of one image, in legend order.
const cv::Vec3b kPalette[] = {{230, 25, 75}, {60, 180, 75}, {0, 130, 200}, {245, 130, 48}, {145, 30, 180},
                              {70, 240, 240}, {240, 50, 230}, {210, 245, 60}, {250, 190, 212}, {0, 128, 128}};

// The rendered model's silhouette on the image grid.
cv::Mat Silhouette(const DepthImage& depth) {
  cv::Mat m(depth.height, depth.width, CV_8U, cv::Scalar(0));
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) m.at<uint8_t>(v, u) = depth.at(u, v) > 0 ? 255 : 0;
  return m;
}

void Outline(cv::Mat* image, const cv::Mat& silhouette, const cv::Scalar& colour, int thickness) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(silhouette, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  cv::drawContours(*image, contours, -1, colour, thickness, cv::LINE_AA);
}

}  // namespace

VisSummary WriteEstimateVisualisations(const std::string& dataset_dir, const std::string& split,
                                       const std::vector<PoseEstimate>& results, const std::string& out_dir,
                                       const VisOptions& o) {
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "VisOptions", e);
  const BopPaths paths(dataset_dir);
  paths.RequireSplit(split);
  const ModelDepthCache models(dataset_dir);
  // The estimates per image, best score first.
  std::map<std::pair<int, int>, std::vector<const PoseEstimate*>> by_image;
  for (const PoseEstimate& e : results) by_image[{e.scene_id, e.im_id}].push_back(&e);
  MakeDirectories(out_dir);
  VisSummary summary;
  std::map<int, SceneCameras> cameras;
  std::map<int, SceneGt> gts;
  for (auto& [key, estimates] : by_image) {
    if (summary.images >= o.max_images) break;
    const auto [scene_id, im_id] = key;
    if (!cameras.count(scene_id)) {
      const std::string cam_path = paths.SceneCameraJson(split, scene_id);
      if (!FileExists(cam_path)) ThrowError(cam_path, "", "scene " + std::to_string(scene_id) + " of the results is not in split " + split);
      cameras[scene_id] = ReadSceneCameras(cam_path);
      const std::string gt_path = paths.SceneGtJson(split, scene_id);
      gts[scene_id] = FileExists(gt_path) ? ReadSceneGt(gt_path) : SceneGt();
    }
    const auto cam = cameras[scene_id].find(im_id);
    if (cam == cameras[scene_id].end())
      ThrowError(paths.SceneCameraJson(split, scene_id), "[\"" + std::to_string(im_id) + "\"]", "image of the results not in the split");
    std::string rgb_path = paths.RgbPath(split, scene_id, im_id);
    if (!FileExists(rgb_path)) rgb_path = paths.RgbPath(split, scene_id, im_id, ".jpg");
    const RgbImage rgb = ReadRgb(rgb_path);
    const PinholeIntrinsics K = PinholeIntrinsics::FromK(cam->second.cam_K, rgb.width, rgb.height);
    cv::Mat image(rgb.height, rgb.width, CV_8UC3);
    for (int v = 0; v < rgb.height; ++v)
      for (int u = 0; u < rgb.width; ++u)
        for (int c = 0; c < 3; ++c) image.at<cv::Vec3b>(v, u)[c] = rgb.at(u, v, c);
    // Dimmed, as vis_est_poses.py does, so the overlays read.
    image *= 0.6;
    std::stable_sort(estimates.begin(), estimates.end(),
                     [](const PoseEstimate* a, const PoseEstimate* b) { return a->score > b->score; });
    std::map<int, int> drawn_of_object;
    std::vector<std::pair<std::string, cv::Scalar>> legend;
    int colour = 0;
    for (const PoseEstimate* e : estimates) {
      if (o.top_n > 0 && drawn_of_object[e->obj_id]++ >= o.top_n) continue;
      const cv::Mat sil = Silhouette(models.Render(e->obj_id, e->T_cam_obj(), K, "results"));
      const cv::Vec3b c = kPalette[colour++ % (sizeof(kPalette) / sizeof(kPalette[0]))];
      const cv::Scalar col(c[0], c[1], c[2]);
      cv::Mat tint(image.size(), CV_8UC3, col);
      cv::Mat blended;
      cv::addWeighted(image, 0.5, tint, 0.5, 0.0, blended);
      blended.copyTo(image, sil);
      Outline(&image, sil, col, 1);
      char text[96];
      std::snprintf(text, sizeof(text), "obj %d  score %.3f", e->obj_id, e->score);
      legend.push_back({text, col});
      ++summary.estimates;
    }
    if (o.draw_gt) {
      const auto gt = gts[scene_id].find(im_id);
      if (gt != gts[scene_id].end()) {
        for (const GtInstance& g : gt->second) {
          if (!models.Has(g.obj_id)) continue;
          Outline(&image, Silhouette(models.Render(g.obj_id, g.T_cam_obj(), K, "scene_gt")), cv::Scalar(255, 255, 255), 1);
        }
        legend.push_back({"GT (outline)", cv::Scalar(255, 255, 255)});
      }
    }
    // The legend: a dark box, one line per estimate drawn (its colour, object, score), then the GT.
    const double scale = std::max(0.4, rgb.width / 1600.0);
    const int line = static_cast<int>(22 * scale / 0.5);
    int width = 0;
    for (const auto& [text, col] : legend) {
      int base = 0;
      width = std::max(width, cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base).width);
    }
    const cv::Rect box(4, 4, std::min(rgb.width - 8, width + line + 12), std::min(rgb.height - 8, line * static_cast<int>(legend.size()) + 8));
    cv::Mat roi = image(box);
    roi *= 0.3;
    for (size_t i = 0; i < legend.size(); ++i) {
      const int y = 8 + line * static_cast<int>(i);
      cv::rectangle(image, cv::Rect(10, y + line / 6, line / 2, line / 2), legend[i].second, cv::FILLED);
      cv::putText(image, legend[i].first, cv::Point(14 + line / 2 + 4, y + line * 2 / 3), cv::FONT_HERSHEY_SIMPLEX, scale,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
    RgbImage out(rgb.width, rgb.height, 3);
    for (int v = 0; v < rgb.height; ++v)
      for (int u = 0; u < rgb.width; ++u)
        for (int c = 0; c < 3; ++c) out.at(u, v, c) = image.at<cv::Vec3b>(v, u)[c];
    char name[96];
    std::snprintf(name, sizeof(name), "%s_%06d_%06d.png", split.c_str(), scene_id, im_id);
    const std::string path = (fs::path(out_dir) / name).string();
    const std::string tmp = path + ".tmp.png";
    WriteRgb(tmp, out);
    fs::rename(tmp, path);
    summary.files.push_back(path);
    ++summary.images;
  }
  return summary;
}

}  // namespace dlppf
