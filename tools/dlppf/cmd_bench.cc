// dlppf bench ppf: pose estimators side by side on a BOP split (time per target, recall).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "eval/metrics.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/ppf/estimator.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf bench ppf --dataset DIR --split S [--methods ppf,opencv-ppf,pcl-ppf] [--targets FILE]\n"
    "                       [--crop none|gt-mask|gt-sphere] [--limit N] [--out TABLE.md] [--details FILE.csv]\n\n"
    "Runs pose estimators one after the other, single-threaded, on the targets of a BOP split and\n"
    "prints a table: the estimator's time per target (median, 90th percentile, mean; from the cropped\n"
    "cloud with normals to the ranked poses) and the 5cm5deg recall of its best pose, plain (the paper's)\n"
    "and modulo the object's symmetries. --limit N takes N targets evenly spaced over the file (the peers\n"
    "take seconds per target). Default crop: gt-sphere. --details writes one CSV line per estimate: its\n"
    "time, the errors of its best pose (te mm, re deg, modulo symmetries) and the rank of the first\n"
    "hypothesis within 5cm5deg (-1: none), for failure analysis.\n";

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double x = q * (v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(x));
  const size_t j = std::min(v.size() - 1, i + 1);
  return v[i] + (x - i) * (v[j] - v[i]);
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

struct MethodRow {
  std::string method;
  size_t estimates = 0, correct = 0, correct_sym = 0;
  std::vector<double> ms, sampling, voting, clustering, verification, refinement, points;
};

}  // namespace

int RunBench(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  if (argv[0] != "ppf") ThrowError("", argv[0], "unknown bench, expected ppf");
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  const Args a(rest, {"dataset", "split", "methods", "targets", "crop", "limit", "out", "details"}, {});
  const std::string dataset = a.RequiredString("dataset");
  const std::string split = a.RequiredString("split");
  if (!DirectoryExists(dataset)) ThrowError(dataset, "--dataset", "not a directory");
  std::vector<std::string> methods;
  {
    std::stringstream ss(a.String("methods", "ppf,opencv-ppf,pcl-ppf"));
    for (std::string m; std::getline(ss, m, ',');)
      if (!m.empty()) {
        CheckMethod(m);
        methods.push_back(m);
      }
    if (methods.empty()) ThrowError("", "--methods", "expected a comma-separated list of methods");
  }
  EstimateSplitOptions o;
  o.targets_file = a.String("targets", "");
  o.threads = 1;
  const std::string crop = a.String("crop", "gt-sphere");
  if (crop == "none") o.crop = CropMode::kNone;
  else if (crop == "gt-mask") o.crop = CropMode::kGtMask;
  else if (crop == "gt-sphere") o.crop = CropMode::kGtSphere;
  else ThrowError("", "--crop", "expected none, gt-mask or gt-sphere, got '" + crop + "'");
  const double limit = a.Double("limit", 0);
  if (limit < 0 || limit != std::floor(limit)) ThrowError("", "--limit", "expected a non-negative integer");
  o.max_targets = static_cast<size_t>(limit);

  const BopPaths paths(dataset);
  const ModelsInfo info = ReadModelsInfo(paths.ModelsInfo());
  std::map<int, SceneGt> gt_by_scene;
  std::vector<MethodRow> rows;
  std::ostringstream details;
  details << "method,scene_id,im_id,obj_id,crop_points,ms,te_mm,re_deg,first_correct_rank\n";
  for (const std::string& method : methods) {
    const std::unique_ptr<PoseEstimator> estimator = MakePoseEstimator(method, paths.ModelsDir());
    std::vector<TargetRun> runs;
    EstimateSplit(dataset, split, *estimator, o, &runs);
    MethodRow row;
    row.method = method;
    for (const TargetRun& run : runs) {
      const TestTarget& t = run.target;
      if (!gt_by_scene.count(t.scene_id)) gt_by_scene[t.scene_id] = ReadSceneGt(paths.SceneGtJson(split, t.scene_id));
      const std::vector<GtInstance>& gts = gt_by_scene.at(t.scene_id).at(t.im_id);
      const ModelInfo& mi = info.at(t.obj_id);
      for (size_t k = 0; k < run.outputs.size(); ++k) {
        const EstimateOutput& out = run.outputs[k];
        ++row.estimates;
        row.ms.push_back(out.total_ms);
        row.sampling.push_back(out.timing.sampling_ms);
        row.voting.push_back(out.timing.voting_ms);
        row.clustering.push_back(out.timing.clustering_ms);
        row.verification.push_back(out.timing.verification_ms);
        row.refinement.push_back(out.timing.refinement_ms);
        row.points.push_back(static_cast<double>(run.crop_points[k]));
        // Errors modulo the symmetries: the smallest over the GT instances of the object and over the
        // symmetry transforms (the identity included).
        auto errors = [&](const Pose& est, bool sym) {
          std::pair<double, double> best{1e18, 1e18};
          for (const GtInstance& g : gts) {
            if (g.obj_id != t.obj_id) continue;
            std::vector<Pose> variants{g.T_cam_obj()};
            if (sym)
              for (const Eigen::Matrix4d& S : mi.symmetries_discrete) variants.push_back(g.T_cam_obj() * Pose(S));
            for (const Pose& T_gt : variants) {
              const double te = TranslationErrorMm(est.translation(), T_gt.translation());
              const double re = RotationErrorDeg(est.linear(), T_gt.linear());
              if (std::max(te / 50.0, re / 5.0) < std::max(best.first / 50.0, best.second / 5.0)) best = {te, re};
            }
          }
          return best;
        };
        auto correct = [](const std::pair<double, double>& e) { return e.first < 50.0 && e.second < 5.0; };
        int first_correct = -1;
        for (size_t h = 0; h < out.poses.size() && first_correct < 0; ++h)
          if (correct(errors(out.poses[h].T_cam_obj, true))) first_correct = static_cast<int>(h);
        const std::pair<double, double> e = out.poses.empty() ? std::make_pair(-1.0, -1.0) : errors(out.poses[0].T_cam_obj, true);
        char buf[256];
        std::snprintf(buf, sizeof(buf), "%s,%d,%d,%d,%zu,%.2f,%.2f,%.2f,%d\n", method.c_str(), t.scene_id, t.im_id,
                      t.obj_id, run.crop_points[k], out.total_ms, e.first, e.second, first_correct);
        details << buf;
        if (out.poses.empty()) continue;
        row.correct += correct(errors(out.poses[0].T_cam_obj, false));
        row.correct_sym += correct(e);
      }
    }
    std::fprintf(stderr, "%s: %zu estimates, median %.1f ms\n", method.c_str(), row.estimates, Percentile(row.ms, 0.5));
    rows.push_back(row);
  }
  std::ostringstream md;
  char line[512];
  md << "Split " << split << " of " << dataset << ", crop " << crop << ", one thread per target.\n\n";
  md << "| method | estimates | crop points (median) | median ms | p90 ms | mean ms | 5cm5deg % | 5cm5deg mod sym. % | "
        "sampling / voting / clustering / verification / refinement ms (medians) |\n";
  md << "|---|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const MethodRow& r : rows) {
    const double n = std::max<size_t>(1, r.estimates);
    std::snprintf(line, sizeof(line), "| %s | %zu | %.0f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f / %.1f / %.1f / %.1f / %.1f |\n",
                  r.method.c_str(), r.estimates, Percentile(r.points, 0.5), Percentile(r.ms, 0.5),
                  Percentile(r.ms, 0.9), Mean(r.ms), 100.0 * r.correct / n, 100.0 * r.correct_sym / n,
                  Percentile(r.sampling, 0.5), Percentile(r.voting, 0.5), Percentile(r.clustering, 0.5),
                  Percentile(r.verification, 0.5), Percentile(r.refinement, 0.5));
    md << line;
  }
  if (rows.size() > 1) {
    double fastest_peer = 0;
    for (size_t i = 1; i < rows.size(); ++i) {
      const double m = Percentile(rows[i].ms, 0.5);
      if (fastest_peer == 0 || m < fastest_peer) fastest_peer = m;
    }
    std::snprintf(line, sizeof(line), "\n%s is %.1fx faster (median) than the fastest of the others.\n",
                  rows[0].method.c_str(), fastest_peer / std::max(1e-9, Percentile(rows[0].ms, 0.5)));
    md << line;
  }
  std::printf("%s", md.str().c_str());
  if (a.Has("out")) WriteFileAtomic(a.String("out", ""), md.str());
  if (a.Has("details")) WriteFileAtomic(a.String("details", ""), details.str());
  return 0;
}

}  // namespace dlppf
