// dlppf detect: a 2D detector on every image of a BOP split -> BOP detections JSON (+ OoIDH query lists).
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/detect/detector.h"
#include "src/detect/ooidh.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf detect --model DIR --dataset DIR --split S --out detections.json [--roi X,Y,W,H]\n"
    "                    [--min-score 0.3] [--peak-radius 2] [--max-vote 8] [--merge-ridge 0.2]\n"
    "                    [--queries QUERIES.json]\n"
    "       dlppf detect --from-detections detections.json --queries QUERIES.json\n\n"
    "Runs the compact detector (DIR/compact.onnx + compact.json, trained by python3 -m dlppf.detect\n"
    "train) on every RGB image of a BOP split with OpenCV DNN and writes BOP 2D detections (category =\n"
    "obj_id, box, visible-mask RLE, score, seconds per image). --roi zeroes the pixels outside the work\n"
    "area first (the paper's preprocessing). --queries also writes each image's OoIDH pose query list;\n"
    "with --from-detections only that, from any detector's BOP detections file. --peak-radius and\n"
    "--max-vote tune the decoder (output pixels: heatmap peak window radius, vote distance); --merge-ridge\n"
    "joins two peaks of one class when the heatmap between them stays above that fraction of the lower\n"
    "one (a long object's two maxima; 0: never).\n";

nlohmann::json QueryListJson(int scene, int im, const OoidhResult& q) {
  nlohmann::json list = nlohmann::json::array();
  for (const PoseQuery& p : q.queries)
    list.push_back({{"query_id", p.query_id}, {"obj_id", p.obj_id}, {"instance", p.instance}, {"score", p.score},
                    {"bbox", p.bbox}, {"u", p.u}, {"v", p.v}});
  return {{"scene_id", scene}, {"im_id", im}, {"queries", list}};
}

}  // namespace

int RunDetect(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const Args a(argv, {"model", "dataset", "split", "out", "roi", "min-score", "queries", "from-detections", "peak-radius", "max-vote",
                              "merge-ridge"}, {});
  if (a.Has("from-detections")) {
    // OoIDH only: the query list of every image of a detections file (any detector's).
    const std::vector<Detection2D> dets = ReadDetections(a.RequiredString("from-detections"));
    const std::string qpath = a.RequiredString("queries");
    std::map<std::pair<int, int>, std::vector<Detection2D>> per_image;
    for (const Detection2D& d : dets) per_image[{d.scene_id, d.image_id}].push_back(d);
    nlohmann::json queries = nlohmann::json::array();
    for (const auto& [key, v] : per_image) queries.push_back(QueryListJson(key.first, key.second, BuildQueryList(v)));
    WriteFileAtomic(qpath, queries.dump(1) + "\n");
    std::printf("wrote the query lists of %zu images to %s\n", per_image.size(), qpath.c_str());
    return 0;
  }
  const std::string dataset = a.RequiredString("dataset"), split = a.RequiredString("split"), out = a.RequiredString("out");
  if (!DirectoryExists(dataset)) ThrowError(dataset, "--dataset", "not a directory");
  DetectOptions o;
  o.min_score = a.Double("min-score", o.min_score);
  o.max_vote_px = a.Double("max-vote", o.max_vote_px);
  o.merge_ridge = a.Double("merge-ridge", o.merge_ridge);
  const double pr = a.Double("peak-radius", o.peak_radius_px);
  if (pr != std::floor(pr)) ThrowError("", "--peak-radius", "expected an integer in [1, 10]");
  o.peak_radius_px = static_cast<int>(pr);
  if (a.Has("roi")) {
    const std::vector<int> r = a.IntList("roi");
    if (r.size() != 4) ThrowError("", "--roi", "expected X,Y,W,H");
    o.roi = std::array<int, 4>{r[0], r[1], r[2], r[3]};
  }
  const std::string problem = o.Check();
  if (!problem.empty()) ThrowError("", "--roi/--min-score/--peak-radius/--max-vote/--merge-ridge", problem);
  const std::unique_ptr<Detector2D> detector = LoadCompactDetector(a.RequiredString("model"));
  const BopPaths paths(dataset);
  std::vector<Detection2D> all;
  nlohmann::json queries = nlohmann::json::array();
  size_t images = 0;
  double seconds = 0;
  for (int scene : paths.ListScenes(split)) {
    const SceneCameras cams = ReadSceneCameras(paths.SceneCameraJson(split, scene));
    for (const auto& [im, cam] : cams) {
      const RgbImage rgb = ReadRgb(paths.RgbPath(split, scene, im));
      DetectionTiming t;
      std::vector<Detection2D> dets = detector->Detect(rgb, o, &t);
      const double s = (t.preprocess_ms + t.network_ms + t.decode_ms) / 1000.0;
      seconds += s;
      ++images;
      for (Detection2D& d : dets) {
        d.scene_id = scene;
        d.image_id = im;
        d.time = s;
      }
      if (a.Has("queries")) {
        queries.push_back(QueryListJson(scene, im, BuildQueryList(dets)));
      }
      all.insert(all.end(), dets.begin(), dets.end());
    }
  }
  WriteDetections(out, all);
  if (a.Has("queries")) WriteFileAtomic(a.String("queries", ""), queries.dump(1) + "\n");
  std::printf("wrote %zu detections on %zu images to %s (%.1f ms per image)\n", all.size(), images, out.c_str(),
              images ? 1000.0 * seconds / images : 0.0);
  return 0;
}

}  // namespace dlppf
