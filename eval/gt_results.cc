#include "eval/gt_results.h"

#include <cmath>
#include <filesystem>
#include <random>
#include <set>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace fs = std::filesystem;

std::string GtResultsOptions::Check() const {
  if (!(translation_mm >= 0 && std::isfinite(translation_mm))) return "translation_mm must be a finite number >= 0";
  if (!(rotation_deg >= 0 && rotation_deg <= 180)) return "rotation_deg must be in [0, 180]";
  if (!(min_visib_fract >= 0 && min_visib_fract <= 1)) return "min_visib_fract must be in [0, 1]";
  return "";
}

std::vector<PoseEstimate> GtAsResults(const std::string& dataset_dir, const std::string& split,
                                      const GtResultsOptions& opt) {
  const std::string problem = opt.Check();
  if (!problem.empty()) ThrowError("", "GtResultsOptions", problem);
  const BopPaths paths(dataset_dir);
  std::set<std::tuple<int, int, int>> wanted;  // (scene, im, obj) from a targets file, if any
  const std::string targets_path = opt.targets_file.empty() ? paths.FindTestTargets(split) : opt.targets_file;
  if (!targets_path.empty()) {
    for (const TestTarget& t : ReadTestTargets(targets_path)) wanted.insert({t.scene_id, t.im_id, t.obj_id});
  }
  std::mt19937_64 rng(opt.seed);
  std::normal_distribution<double> g(0.0, 1.0);
  auto random_unit = [&]() {
    Eigen::Vector3d v;
    do {
      v = Eigen::Vector3d(g(rng), g(rng), g(rng));
    } while (v.norm() < 1e-6);
    return v.normalized();
  };
  std::vector<PoseEstimate> out;
  for (int scene_id : paths.ListScenes(split)) {
    const SceneAnnotations s = ReadScene(paths, split, scene_id);
    for (const auto& [im_id, gts] : s.gt) {
      for (size_t i = 0; i < gts.size(); ++i) {
        if (!wanted.empty() && !wanted.count({scene_id, im_id, gts[i].obj_id})) continue;
        if (!s.gt_info.empty() && s.gt_info.at(im_id)[i].visib_fract < opt.min_visib_fract) continue;
        PoseEstimate e;
        e.scene_id = scene_id;
        e.im_id = im_id;
        e.obj_id = gts[i].obj_id;
        e.score = 1.0;
        const Eigen::Matrix3d dR =
            Eigen::AngleAxisd(opt.rotation_deg * M_PI / 180.0, random_unit()).toRotationMatrix();
        e.R = gts[i].cam_R_m2c * dR;
        e.t = gts[i].cam_t_m2c + opt.translation_mm * random_unit();
        out.push_back(e);
      }
    }
  }
  return out;
}

}  // namespace dlppf
