// What the sweep's runner journals per sample and its report writer reads back (eval/ only).
#ifndef DLPPF_EVAL_SWEEP_INTERNAL_H_
#define DLPPF_EVAL_SWEEP_INTERNAL_H_

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calibration/rig_calibration.h"
#include "datasets/results.h"
#include "eval/sweep.h"
#include "src/pipeline/working_distance.h"
#include "src/core/camera.h"
#include "src/core/file_io.h"
#include "src/core/image.h"
#include "src/core/pose.h"

namespace dlppf {

// One configuration's outcome on one sample.
struct SweepResult {
  bool located = false;     // Step 4 found the target (always true for locate none)
  bool estimated = false;   // PPF returned a pose
  std::string error;        // the step that failed, when !estimated
  Pose T_base_obj = Pose::Identity();     // Step 7 (calibrated chain)
  Pose T_cam_obj = Pose::Identity();      // eye-in-hand camera frame
  Pose T_base_flange = Pose::Identity();  // commanded (what the controller reports)
  Eigen::Vector3d A_base = Eigen::Vector3d::Zero();
  double score = 0.0;
  size_t cloud_points = 0, kept_points = 0;
  // Milliseconds (measurements: not part of the deterministic results).
  double detect_ms = 0, mapping_ms = 0, capture_ms = 0, removal_ms = 0, ppf_ms = 0, total_ms = 0;
};

struct SweepSample {
  size_t index = 0;
  int obj = 0, step = 0, rep = 0;
  double reading_rad = 0.0;               // turntable encoder
  Pose T_base_obj_true = Pose::Identity();
  bool has_top = false;
  // The boxes ([x, y, w, h], top-view colour pixels; category_id, score; no masks, no ids) of the placed
  // objects (target first; score 0: not visible, no GT box) and per detector (compact, a detections file).
  std::vector<Detection2D> gt_boxes;
  std::map<std::string, std::vector<Detection2D>> detections;
  std::map<std::string, double> detect_ms;                  // per detector, for this image
  std::map<std::string, SweepResult> results;               // per configuration name
};

nlohmann::json SampleToJson(const SweepSample& s);
SweepSample SampleFromJson(const nlohmann::json& j);  // throws on a malformed record

// The journal (sweep_journal.cc): a header line, then one JSON line per finished sample, appended and
// synced. With `resume` an existing journal's samples are read into `samples` (its header must be
// `header_line`; a half-written last line is dropped) and appended to; otherwise it starts afresh.
class SweepJournal {
 public:
  SweepJournal(const std::string& path, const std::string& header_line, bool resume, std::map<size_t, SweepSample>* samples);
  // One whole line or nothing (AppendFile): a journal never holds a partial line.
  void Append(const std::string& line);

 private:
  std::unique_ptr<AppendFile> file_;
};
std::string JournalHeader(const SweepConfig& config, bool quick);
// A shard's journal also names its shard, the code's revision and the command the merge stamps.
std::string ShardHeader(const SweepConfig& config, const SweepOptions& o);

// Per object: the target's placement on the disc calibrated from its eye-in-hand views (the paper's GT
// chain: T_base_obj = T_base_table Rz(reading + offset) T_table_obj), and the truth beside it.
struct SweepGt {
  Pose T_table_obj_calibrated = Pose::Identity();
  Pose T_table_obj_true = Pose::Identity();
  double rms_mm = 0.0;
};

uint64_t ViewKey(const SweepConfiguration& c);  // equal for configurations that put the camera alike
// A configuration's "distance_mm": "auto": the default ActiveDistanceOptions on the hand camera's depth
// mode (its output grid and min-Z).
ActiveDistanceOptions AutoDistanceOptions(const SweepConfig& config);

// The eye-in-hand colour image a configuration saw on a sample, its intrinsics and the camera's pose
// (T_base_cam), re-rendered from the sample's seeds; keyed by (sample index, configuration name).
struct SweepFailureView {
  RgbImage rgb;
  PinholeIntrinsics K;
  Pose T_base_cam;
};
using SweepViewKey = std::pair<size_t, std::string>;

// Writes every report of a finished sweep from its samples (sweep_report.cc).
struct SweepReportInput {
  const SweepConfig* config = nullptr;
  const SweepOptions* options = nullptr;
  std::vector<const SweepConfiguration*> active;  // run, in config order
  std::vector<std::string> skipped;
  std::vector<SweepSample> samples;               // by index
  std::map<int, SweepGt> gt;                      // per object
  RigCalibration calibration;
  std::string models_dir;
  // The eye-in-hand views the failure overlays draw on (SweepFailureViews), rendered by the runner.
  std::map<SweepViewKey, SweepFailureView> failure_views;
};
// The views WriteSweepReports overlays: the worst located sample per configuration and object.
std::vector<SweepViewKey> SweepFailureViews(const SweepReportInput& in);
std::vector<std::string> WriteSweepReports(const SweepReportInput& in);

}  // namespace dlppf

#endif  // DLPPF_EVAL_SWEEP_INTERNAL_H_
