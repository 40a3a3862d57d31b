#include "datasets/preview.h"

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace fs = std::filesystem;

std::string PreviewOptions::Check() const {
  if (thumb_width < 32 || thumb_width > 2048) return "thumb_width must be in [32, 2048]";
  return "";
}

void WriteDatasetPreview(const std::string& dir, const std::string& out_png, const PreviewOptions& opt) {
  const std::string problem = opt.Check();
  if (!problem.empty()) ThrowError("", "PreviewOptions", problem);
  if (!DirectoryExists(dir)) ThrowError(dir, "", "dataset directory not found");
  const BopPaths paths(dir);
  std::vector<std::string> splits = opt.splits;
  if (splits.empty()) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (!e.is_directory()) continue;
      const std::string name = e.path().filename().string();
      if (name.rfind("models", 0) == 0) continue;
      if (!paths.ListScenes(name).empty()) splits.push_back(name);
    }
    // Natural order: names with numbers sort by value (test_hand200 before test_hand850 before 1000).
    std::sort(splits.begin(), splits.end(), [](const std::string& a, const std::string& b) {
      const size_t ia = a.find_first_of("0123456789"), ib = b.find_first_of("0123456789");
      if (ia != std::string::npos && ib != std::string::npos && a.substr(0, ia) == b.substr(0, ib)) {
        return std::stol(a.substr(ia)) < std::stol(b.substr(ib));
      }
      return a < b;
    });
  }
  if (splits.empty()) ThrowError(dir, "", "no split with scenes found");
  std::vector<cv::Mat> rows;
  const int tw = opt.thumb_width;
  int th = 0, max_cols = 0;
  for (const std::string& split : splits) {
    std::vector<cv::Mat> cells;
    for (int scene_id : paths.ListScenes(split)) {
      const SceneAnnotations s = ReadScene(paths, split, scene_id);
      if (s.cameras.empty()) continue;
      const int im_id = opt.im_id >= 0 ? opt.im_id : s.cameras.begin()->first;
      std::string rgb_path = paths.RgbPath(split, scene_id, im_id);
      if (!FileExists(rgb_path)) rgb_path = paths.RgbPath(split, scene_id, im_id, ".jpg");
      const RgbImage rgb = ReadRgb(rgb_path);
      cv::Mat img(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
      cv::Mat bgr;
      cv::cvtColor(img, bgr, cv::COLOR_RGB2BGR);
      // Outline the visible masks (green for the first instance, the target; yellow for the others).
      auto gt = s.gt.find(im_id);
      const size_t n = gt == s.gt.end() ? 0 : gt->second.size();
      for (size_t g = 0; g < n; ++g) {
        const std::string mpath = paths.MaskVisibPath(split, scene_id, im_id, static_cast<int>(g));
        if (!FileExists(mpath)) continue;
        const MaskImage m = ReadMask(mpath);
        cv::Mat mm(m.height, m.width, CV_8U, const_cast<uint8_t*>(m.data.data()));
        std::vector<std::vector<cv::Point>> contours;
        cv::findContours(mm.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
        cv::drawContours(bgr, contours, -1, g == 0 ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 220, 255),
                         std::max(1, rgb.width / 320));
      }
      th = static_cast<int>(std::lround(static_cast<double>(tw) * rgb.height / rgb.width));
      cv::Mat thumb;
      cv::resize(bgr, thumb, cv::Size(tw, th), 0, 0, cv::INTER_AREA);
      cv::putText(thumb, split + " sc" + std::to_string(scene_id) + " im" + std::to_string(im_id), {4, 14},
                  cv::FONT_HERSHEY_SIMPLEX, 0.38,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
      cells.push_back(thumb);
    }
    if (cells.empty()) continue;
    max_cols = std::max<int>(max_cols, static_cast<int>(cells.size()));
    rows.push_back(cv::Mat());
    cv::hconcat(cells, rows.back());
  }
  if (rows.empty()) ThrowError(dir, "", "no images to preview");
  for (cv::Mat& r : rows) {
    if (r.cols < max_cols * tw) cv::copyMakeBorder(r, r, 0, 0, 0, max_cols * tw - r.cols, cv::BORDER_CONSTANT, 0);
    if (r.rows != th) cv::resize(r, r, cv::Size(r.cols, th));
  }
  cv::Mat sheet;
  cv::vconcat(rows, sheet);
  std::vector<uchar> buf;
  cv::imencode(".png", sheet, buf);
  WriteFileAtomic(out_png, std::string(buf.begin(), buf.end()));
}

}  // namespace dlppf
