// The compact detector in C++: OpenCV DNN on the ONNX export, then the decoder of
// tools/python/dlppf/detect/compact.py (peaks of the centre heatmap; each foreground pixel joins the
// peak its offset points to, if within max_vote_px of it; an instance's class is its pixels' majority).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/detect/detector.h"

namespace dlppf {
namespace fs = std::filesystem;

std::string DetectOptions::Check() const {
  if (roi && ((*roi)[2] <= 0 || (*roi)[3] <= 0)) return "roi must have a positive width and height";
  if (!(min_score > 0 && min_score < 1)) return "min_score must be in (0, 1)";
  if (!(max_vote_px > 0 && max_vote_px <= 1000)) return "max_vote_px must be in (0, 1000]";
  if (peak_radius_px < 1 || peak_radius_px > 10) return "peak_radius_px must be in [1, 10]";
  if (min_pixels < 1) return "min_pixels must be >= 1";
  if (!(merge_ridge >= 0 && merge_ridge < 1)) return "merge_ridge must be in [0, 1) (0: no merging)";
  if (!(merge_max_px > 0 && merge_max_px <= 1000)) return "merge_max_px must be in (0, 1000]";
  return "";
}

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

class CompactDetector : public Detector2D {
 public:
  explicit CompactDetector(const std::string& dir) {
    const std::string sidecar = (fs::path(dir) / "compact.json").string();
    const std::string onnx = (fs::path(dir) / "compact.onnx").string();
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(ReadFileToString(sidecar));
    } catch (const nlohmann::json::exception& e) {
      ThrowError(sidecar, "", std::string("not valid JSON: ") + e.what());
    }
    if (j.value("format", "") != "dlppf-detector-1") ThrowError(sidecar, "format", "expected dlppf-detector-1");
    if (j.value("version", 0) != 1) ThrowError(sidecar, "version", "expected 1 (a model from another dlppf version?)");
    if (j.value("arch", "") != "compact") ThrowError(sidecar, "arch", "expected compact");
    try {
      width_ = j.at("input_width").get<int>();
      height_ = j.at("input_height").get<int>();
      stride_ = j.at("stride").get<int>();
      for (int c = 0; c < 3; ++c) mean_[c] = j.at("mean")[c].get<double>(), std_[c] = j.at("std")[c].get<double>();
    } catch (const nlohmann::json::exception& e) {
      ThrowError(sidecar, "input_width", std::string("missing or malformed field: ") + e.what());
    }
    if (width_ < 16 || height_ < 16 || stride_ < 1) ThrowError(sidecar, "input_width", "implausible input size or stride");
    if (!fs::exists(onnx)) ThrowError(onnx, "", "missing (train with python3 -m dlppf.detect train)");
    try {
      net_ = cv::dnn::readNetFromONNX(onnx);
    } catch (const cv::Exception& e) {
      ThrowError(onnx, "", std::string("not a loadable ONNX model: ") + e.what());
    }
    if (net_.empty()) ThrowError(onnx, "", "not a loadable ONNX model");
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  }

  std::string Name() const override { return "compact"; }

  std::vector<Detection2D> Detect(const RgbImage& rgb, const DetectOptions& opt, DetectionTiming* timing) const override {
    const std::string problem = opt.Check();
    if (!problem.empty()) ThrowError("", "DetectOptions", problem);
    if (rgb.channels != 3 || rgb.width < 16 || rgb.height < 16) ThrowError("", "image", "expected a 3-channel image of 16 x 16 or more");
    const auto t0 = Clock::now();
    cv::Mat img(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
    cv::Mat work = img.clone();
    if (opt.roi) {
      cv::Mat keep = cv::Mat::zeros(work.size(), CV_8UC1);
      const cv::Rect r = cv::Rect((*opt.roi)[0], (*opt.roi)[1], (*opt.roi)[2], (*opt.roi)[3]) & cv::Rect(0, 0, work.cols, work.rows);
      keep(r).setTo(255);
      cv::Mat zeroed = cv::Mat::zeros(work.size(), work.type());
      work.copyTo(zeroed, keep);
      work = zeroed;
    }
    cv::Mat small;
    cv::resize(work, small, cv::Size(width_, height_), 0, 0, cv::INTER_AREA);
    cv::Mat f;
    small.convertTo(f, CV_32FC3, 1.0 / 255.0);
    std::vector<cv::Mat> ch(3);
    cv::split(f, ch);
    for (int c = 0; c < 3; ++c) ch[c] = (ch[c] - mean_[c]) / std_[c];
    cv::merge(ch, f);
    const cv::Mat blob = cv::dnn::blobFromImage(f);  // N C H W, RGB order kept (the image is RGB)
    const auto t1 = Clock::now();
    std::vector<cv::Mat> outs;
    {
      std::lock_guard<std::mutex> lock(mutex_);  // cv::dnn::Net::forward is not re-entrant
      net_.setInput(blob);
      net_.forward(outs, std::vector<cv::String>{"semantic", "center", "offset"});
    }
    const auto t2 = Clock::now();
    // The outputs are contiguous N C H W blobs (N = 1).
    std::vector<Detection2D> dets = DecodeCompactOutputs(outs[0].ptr<float>(), outs[0].size[1], outs[1].ptr<float>(),
                                                         outs[2].ptr<float>(), outs[0].size[2], outs[0].size[3],
                                                         rgb.width, rgb.height, opt);
    const auto t3 = Clock::now();
    if (timing) *timing = {Ms(t0, t1), Ms(t1, t2), Ms(t2, t3)};
    for (Detection2D& d : dets) d.time = Ms(t0, t3) / 1000.0;
    return dets;
  }

 private:
  int width_ = 0, height_ = 0, stride_ = 4;
  double mean_[3] = {0, 0, 0}, std_[3] = {1, 1, 1};
  mutable cv::dnn::Net net_;
  mutable std::mutex mutex_;
};

// The network's output planes on its h x w grid: C class scores, the centre heatmap, the (x, y) offsets.
struct CompactOutputs {
  const float *sem, *center, *offset;
  int C, h, w;
  float At(const float* m, int c, int y, int x) const { return m[c * static_cast<size_t>(h) * w + static_cast<size_t>(y) * w + x]; }
};

struct CenterPeak {
  int x, y;
  float score;
};

// Class per pixel (the arg max of the class scores).
std::vector<int> PixelClasses(const CompactOutputs& o) {
  std::vector<int> cls(static_cast<size_t>(o.h) * o.w, 0);
  for (int y = 0; y < o.h; ++y)
    for (int x = 0; x < o.w; ++x) {
      int best = 0;
      float bv = o.At(o.sem, 0, y, x);
      for (int c = 1; c < o.C; ++c)
        if (o.At(o.sem, c, y, x) > bv) bv = o.At(o.sem, c, y, x), best = c;
      cls[static_cast<size_t>(y) * o.w + x] = best;
    }
  return cls;
}

// Peaks: maxima of their (2 peak_radius_px + 1)^2 window above the threshold (ties: every tied pixel is a
// peak, as in the Python decoder).
std::vector<CenterPeak> CenterPeaks(const CompactOutputs& o, const DetectOptions& opt) {
  std::vector<CenterPeak> peaks;
  const int r = opt.peak_radius_px;
  for (int y = 0; y < o.h; ++y)
    for (int x = 0; x < o.w; ++x) {
      const float v = o.At(o.center, 0, y, x);
      if (v <= opt.min_score) continue;
      bool is_max = true;
      for (int dy = -r; dy <= r && is_max; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const int yy = y + dy, xx = x + dx;
          if (yy < 0 || xx < 0 || yy >= o.h || xx >= o.w) continue;
          if (o.At(o.center, 0, yy, xx) > v) {
            is_max = false;
            break;
          }
        }
      if (is_max) peaks.push_back({x, y, v});
    }
  return peaks;
}

// Peaks of one object, joined (union-find; the root is the lowest index): two peaks of one class within
// merge_max_px whose straight line stays on the class and above merge_ridge of the weaker peak.
class PeakUnion {
 public:
  PeakUnion(const CompactOutputs& o, const std::vector<int>& cls, const std::vector<CenterPeak>& peaks,
            const DetectOptions& opt)
      : root_(peaks.size()) {
    for (size_t k = 0; k < peaks.size(); ++k) root_[k] = static_cast<int>(k);
    if (opt.merge_ridge <= 0) return;
    for (size_t a = 0; a < peaks.size(); ++a)
      for (size_t b = a + 1; b < peaks.size(); ++b) {
        const CenterPeak& pa = peaks[a];
        const CenterPeak& pb = peaks[b];
        const int ca = cls[static_cast<size_t>(pa.y) * o.w + pa.x];
        if (ca == 0 || ca != cls[static_cast<size_t>(pb.y) * o.w + pb.x]) continue;
        const double d = std::hypot(pa.x - pb.x, pa.y - pb.y);
        if (d > opt.merge_max_px) continue;
        const float floor = static_cast<float>(opt.merge_ridge) * std::min(pa.score, pb.score);
        const int n = std::max(2, static_cast<int>(std::ceil(d)) + 1);
        bool ridge = true;
        for (int i = 0; i < n && ridge; ++i) {
          const double t = static_cast<double>(i) / (n - 1);
          const int x = static_cast<int>(std::lround(pa.x + (pb.x - pa.x) * t));
          const int y = static_cast<int>(std::lround(pa.y + (pb.y - pa.y) * t));
          ridge = o.At(o.center, 0, y, x) >= floor && cls[static_cast<size_t>(y) * o.w + x] == ca;
        }
        if (ridge) {
          const int ra = Find(static_cast<int>(a)), rb = Find(static_cast<int>(b));
          root_[std::max(ra, rb)] = std::min(ra, rb);
        }
      }
  }
  int Find(int a) {
    while (root_[a] != a) a = root_[a] = root_[root_[a]];
    return a;
  }

 private:
  std::vector<int> root_;
};

// Each pixel of a class goes to the instance of the peak its offset votes for, when the vote lands within
// max_vote_px of it (a stray vote would stretch its instance's box across the image); -1: none.
std::vector<int> AssignPixels(const CompactOutputs& o, const std::vector<int>& cls, const std::vector<CenterPeak>& peaks,
                              const DetectOptions& opt, PeakUnion* joined) {
  std::vector<int> owner(cls.size(), -1);
  for (int y = 0; y < o.h; ++y)
    for (int x = 0; x < o.w; ++x) {
      if (!cls[static_cast<size_t>(y) * o.w + x]) continue;
      const float tx = x + o.At(o.offset, 0, y, x), ty = y + o.At(o.offset, 1, y, x);
      int best = 0;
      float bd = 1e30f;
      for (size_t k = 0; k < peaks.size(); ++k) {
        const float d = (tx - peaks[k].x) * (tx - peaks[k].x) + (ty - peaks[k].y) * (ty - peaks[k].y);
        if (d < bd) bd = d, best = static_cast<int>(k);
      }
      if (bd <= opt.max_vote_px * opt.max_vote_px) owner[static_cast<size_t>(y) * o.w + x] = joined->Find(best);
    }
  return owner;
}

}  // namespace

std::vector<Detection2D> DecodeCompactOutputs(const float* sem, int C, const float* center, const float* offset, int h,
                                             int w, int W, int H, const DetectOptions& opt) {
  const CompactOutputs o{sem, center, offset, C, h, w};
  const std::vector<int> cls = PixelClasses(o);
  const std::vector<CenterPeak> peaks = CenterPeaks(o, opt);
  std::vector<Detection2D> out;
  if (peaks.empty()) return out;
  PeakUnion joined(o, cls, peaks, opt);
  const std::vector<int> owner = AssignPixels(o, cls, peaks, opt, &joined);
  // Masks mapped back to the original image: the output grid is the input (the image resized to
  // width_ x height_) at 1 / stride, so resizing it to the image size maps it back.
  for (size_t k = 0; k < peaks.size(); ++k) {
    if (joined.Find(static_cast<int>(k)) != static_cast<int>(k)) continue;  // part of an earlier peak's instance
    float score = 0.0f;  // the instance's best peak
    for (size_t j = 0; j < peaks.size(); ++j)
      if (joined.Find(static_cast<int>(j)) == static_cast<int>(k)) score = std::max(score, peaks[j].score);
    cv::Mat m = cv::Mat::zeros(h, w, CV_8UC1);
    std::vector<int> votes(C, 0);
    int n = 0;
    for (size_t p = 0; p < owner.size(); ++p)
      if (owner[p] == static_cast<int>(k)) {
        m.data[p] = 255;
        ++votes[cls[p]];
        ++n;
      }
    if (n < opt.min_pixels) continue;
    cv::Mat full;
    cv::resize(m, full, cv::Size(W, H), 0, 0, cv::INTER_LINEAR);
    cv::threshold(full, full, 127, 255, cv::THRESH_BINARY);
    MaskImage mask(W, H);
    std::copy(full.data, full.data + static_cast<size_t>(W) * H, mask.data.begin());
    const cv::Rect box = cv::boundingRect(full);
    if (box.area() == 0) continue;
    Detection2D d;
    d.category_id = static_cast<int>(std::max_element(votes.begin() + 1, votes.end()) - votes.begin());
    d.score = score;
    d.bbox = {static_cast<double>(box.x), static_cast<double>(box.y), static_cast<double>(box.width), static_cast<double>(box.height)};
    d.segmentation = MaskToRle(mask);
    out.push_back(d);
  }
  // Best first, then by box: a fixed order whatever the network's peak order.
  std::vector<size_t> order(out.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (out[a].score != out[b].score) return out[a].score > out[b].score;
    return out[a].bbox < out[b].bbox;
  });
  std::vector<Detection2D> sorted;
  for (size_t i : order) sorted.push_back(std::move(out[i]));
  return sorted;
}


std::unique_ptr<Detector2D> LoadCompactDetector(const std::string& model_dir) {
  return std::make_unique<CompactDetector>(model_dir);
}

}  // namespace dlppf
