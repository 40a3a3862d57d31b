// Scoring pose estimates against a BOP split: errors per estimate/GT pair, greedy matching as
// bop_toolkit's pose_matching.match_poses does, recall per threshold, AR_VSD / AR_MSSD / AR_MSPD / AR
// (BOP19, Hodan et al. ECCV 2020 workshops), and the paper's n-cm-n-degree and ADD(-S) rates.
#ifndef DLPPF_EVAL_SCORING_H_
#define DLPPF_EVAL_SCORING_H_

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "datasets/results.h"
#include "eval/metrics.h"
#include "src/core/mesh.h"

namespace dlppf {

class RenderScene;

// Metric names: 5cm5deg, 3cm3deg, add, adds, add-s (ADD-S for objects with a symmetry annotation,
// else ADD), vsd, mssd, mspd.
struct EvalOptions {
  std::vector<std::string> metrics = {"5cm5deg", "3cm3deg", "add", "adds", "add-s", "vsd", "mssd", "mspd"};
  double vsd_delta_mm = 15.0;
  std::vector<double> vsd_taus = {0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5};  // x diameter
  std::vector<double> vsd_thresholds = {0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5};
  std::vector<double> mssd_thresholds = {0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5};  // x diameter
  std::vector<double> mspd_thresholds = {5, 10, 15, 20, 25, 30, 35, 40, 45, 50};  // px x (width / 640)
  double add_threshold = 0.1;     // x diameter (ADD, ADD-S, ADD(-S))
  double min_visib_fract = 0.1;   // GT instances less visible are not targets
  std::string targets_file;       // empty: test_targets_bop19_<split>.json, test_targets_bop19.json, or from GT info
  int threads = 0;                // 0: all hardware threads
  std::string Check() const;
};

// Errors of one estimate against the GT instance it is closest to (smallest te among the valid GT
// instances of its object in its image), kept for error distributions and failure analysis.
struct SampleErrors {
  int scene_id = 0, im_id = 0, obj_id = 0;
  int gt_index = -1;            // -1: no valid GT instance of this object in the image
  double score = 0.0;
  double te_mm = 0.0, re_deg = 0.0;
  Eigen::Vector3d te_axis_mm = Eigen::Vector3d::Zero();   // in the object frame
  Eigen::Vector3d re_axis_deg = Eigen::Vector3d::Zero();  // rotation vector of R_gt^T R_est, object frame
  std::map<std::string, double> errors;  // add, adds, add-s, mssd, mspd (mm / px)
  std::vector<double> vsd;               // per tau
};

// One scored estimate's errors against every GT instance of its object in its image, as bop_toolkit's
// eval_calc_errors.py writes them (one record of errors_<scene>.json per error type).
struct BopErrorRecord {
  int scene_id = 0, im_id = 0, obj_id = 0;
  int est_id = 0;       // position among the results file's estimates of this (scene, image, object)
  double score = 0.0;
  // gt_id -> error type (re, te, rete, add, adi, mssd, mspd, vsd) -> values (vsd: one per tau).
  std::map<int, std::map<std::string, std::vector<double>>> errors;
  std::map<int, double> gt_visib_fracts;
};

struct MetricScore {
  std::string name;
  std::vector<double> thresholds;            // as given (relative ones unscaled)
  std::vector<double> recall_per_threshold;  // over all targets (VSD: taus x thresholds, tau-major)
  double recall = 0.0;                       // mean over thresholds (AR_* for vsd, mssd, mspd)
  std::map<int, double> recall_per_object;   // mean over thresholds, per obj_id
};

struct EvalReport {
  std::string dataset, split;
  size_t num_targets = 0;     // GT instances to find (sum of inst_count)
  size_t num_estimates = 0;   // estimates considered (top inst_count per target)
  std::map<int, size_t> targets_per_object;
  std::vector<MetricScore> metrics;
  std::optional<double> ar;   // (AR_VSD + AR_MSSD + AR_MSPD) / 3 when all three are evaluated
  std::vector<SampleErrors> samples;
  std::vector<BopErrorRecord> bop_errors;  // every scored estimate, in target order
  double vsd_delta_mm = 15.0;
  std::vector<double> vsd_taus;            // x diameter, as evaluated
  double seconds = 0.0;
};

// Writes `report.bop_errors` in eval_calc_errors.py's layout: DIR/error=<type>_ntop=-1[_delta=D_tau=T]/
// errors_<scene_id:06d>.json, one folder per error type computed (VSD: one per tau), each file a JSON
// list as bop_toolkit's inout.save_json writes it, so that a user can diff dlppf against bop_toolkit.
void WriteBopErrors(const EvalReport& report, const std::string& dir);

// Renders instance 0 of `scene` (a model in its own frame, `box_obj` its bounding box) as bop_toolkit's
// OpenGL renderers do, for VSD: pixel (i, j) holds the depth Z (mm) seen through (i + 0.5, j + 0.5) in K's
// coordinates (OpenGL's pixel centres), 0 where the model is absent. dlppf's simulator instead renders
// pixel (i, j) through (i, j) (OpenCV's convention: integer coordinates are pixel centres); README says so.
ModelDepthRenderer BopDepthRenderer(const RenderScene& scene, const Aabb& box_obj);

// Evaluates `results` on `split` of the BOP dataset at `dataset_dir`. Estimates of images or objects
// without targets are ignored; targets without estimates count as misses.
EvalReport EvaluatePoses(const std::string& dataset_dir, const std::string& split,
                         const std::vector<PoseEstimate>& results, const EvalOptions& options = {});

// The report as JSON (scores, per-object recalls, every sample's errors) and as a Markdown table in the
// layout of the paper's Table 3 (a row per metric, a column per object when `per_object`, and an
// Average column: the mean of the per-object recalls, in %).
std::string ReportJson(const EvalReport& report);
std::string ReportMarkdown(const EvalReport& report, bool per_object = true,
                           const std::map<int, std::string>& object_names = {});

}  // namespace dlppf

#endif  // DLPPF_EVAL_SCORING_H_
