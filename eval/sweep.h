// The distance sweep (Le et al., Section 4.2 and Tables 3-5): the turntable protocol (objects x rotation
// steps x repeats) run live on the simulated rig, every sample through each configuration of a sweep
// config -- the paper's baseline (Vidal et al. 2018 PPF over the whole scene at 1.0 m and 0.85 m), the
// proposed hybrid pipeline (detection -> OoIDH -> eq. 2 + min-Z -> one-stage move to 0.2 m -> point-cloud
// removal -> PPF with the class id), ablations, a working-distance curve and peer estimators -- and
// scored against the calibrated GT (as the paper does) and the simulator's true GT.
//
// Results are journalled per sample, so a sweep resumes after a crash or Ctrl-C; the final files depend
// only on the config (every random draw is seeded per sample), never on the thread count or on where a
// run was interrupted. Timings are measurements and go to their own files.
#ifndef DLPPF_EVAL_SWEEP_H_
#define DLPPF_EVAL_SWEEP_H_

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "src/sim/sensor_modes.h"

namespace dlppf {

// The modes of a sweep configuration, parsed once from the config file's names (ModeName / ParseMode
// below); an unknown name is an error naming the key.
// Where the eye-in-hand camera looks from: the protocol's fixed oblique view of the turntable at the
// distance (the paper's Vidal et al. captures, Fig. 19a-b), or the one-stage move to the distance straight
// above the located target (Fig. 19c).
enum class SweepView { kFar, kMove };
// Where the target is in the top view: nowhere (the whole scene goes to PPF), the compact CNN in C++, a
// BOP detections file over the sweep's top views (e.g. the paper's Mask R-CNN), the GT box of the target's
// visible mask.
enum class SweepLocate { kNone, kDetector, kDetections, kOracle };
// What of the capture goes to the estimator: all of it, the class's size around the located point (Step 6),
// or the capture without its largest planes (the whole-scene baseline's support-plane removal).
enum class SweepCrop { kNone, kSize, kPlanes };
// How the eye-in-hand depth is simulated: the stereo error model, or an IR pair rendered with the
// projector's pattern and matched by OpenCV's SGBM (real matching failures on edges, dark and slanted
// surfaces; a sensor ablation).
enum class HandStereo { kAnalytic, kSgbm };

// The config file's names: "far" "move"; "none" "detector" "detections" "oracle"; "none" "size" "planes";
// "analytic" "sgbm".
const char* ModeName(SweepView mode);
const char* ModeName(SweepLocate mode);
const char* ModeName(SweepCrop mode);
const char* ModeName(HandStereo mode);
// The mode of `name`; false (and *mode unchanged) for an unknown name.
bool ParseMode(const std::string& name, SweepView* mode);
bool ParseMode(const std::string& name, SweepLocate* mode);
bool ParseMode(const std::string& name, SweepCrop* mode);
bool ParseMode(const std::string& name, HandStereo* mode);

// One way of estimating the target's pose on a sample.
struct SweepConfiguration {
  std::string name;     // e.g. vidal_1000, proposed_200
  std::string group;    // main, ablation, curve, estimators, detectors (where the reports put it)
  SweepView view = SweepView::kFar;
  double distance_mm = 1000.0;
  // "distance_mm": "auto" (move views): the paper's future work #1, the move to the target class's
  // ActiveWorkingDistance (src/pipeline/working_distance.h, its default options on the hand camera's
  // depth mode) instead of one preset distance; distance_mm is then unused.
  bool auto_distance = false;
  SweepLocate locate = SweepLocate::kNone;
  std::string detections_file;  // kDetections; an empty or missing file skips the configuration
  SweepCrop crop = SweepCrop::kNone;
  // A PoseEstimatorMethods() name: ppf | ppf-scene (whole-scene settings) | opencv-ppf | pcl-ppf.
  std::string estimator = "ppf";
  // Which samples: repeats [0, repeats) of every step_stride-th step (full mode), quick_* in quick mode.
  int repeats = 25, step_stride = 1;
  int quick_repeats = 2, quick_step_stride = 1;
  bool in_quick = true;  // false: full protocol only (e.g. peers that take a minute per sample)
  std::string Check() const;
  // Configurations with equal signatures compute the same thing on the same captures (e.g. the curve's
  // 200 mm point and proposed_200): the sweep runs it once per sample.
  std::string Signature() const;
};

struct SweepConfig {
  std::string path;             // where it was read from (for messages)
  std::string hash;             // FNV-1a 64 of the canonical JSON, hex
  std::string object_set = "paper";  // protocol.object_set: "paper" (Table 1's nine) or "lmo" (LM-O's scans)
  std::vector<int> objects = {1, 2, 3, 4, 5, 6, 7, 8, 9};  // ids of the set (default: all of it)
  int steps = 12;
  double step_deg = 30.0;
  int occluders = 0;
  double placement_sigma_mm = 2.0, placement_sigma_deg = 2.0;
  uint64_t seed = 1;
  double far_view_tilt_deg = 35.0;
  // Robot repeatability, turntable encoder offset and positioning noise (SimNoiseOptions).
  double robot_translation_sigma_mm = 0.02, robot_rotation_sigma_deg = 0.01;
  double turntable_offset_deg = 0.35, turntable_sigma_deg = 0.02;
  D435Mode hand_mode = D435Mode::k320x240;  // D435 depth mode (the paper's)
  HandStereo hand_stereo = HandStereo::kAnalytic;
  // The rig's calibration: a `dlppf calibrate all` folder, or "nominal" (the layout's own values; the
  // GT still comes from the calibrated chain with the placement calibrated from the eye-in-hand views).
  std::string calibration = "nominal";
  std::string detector_model;   // compact model folder (compact.onnx + compact.json)
  double detector_min_score = 0.3;
  std::vector<SweepConfiguration> configurations;
  std::string Check() const;
  int MaxRepeats(bool quick) const;
};

// Reads and validates a sweep config (format dlppf-sweep-1). Errors name the file and the key
// ("paper.json: configurations[2].distance_mm: expected a number in [150, 1500]"). The "curve" and
// "estimators" blocks expand into configurations of their groups.
SweepConfig ReadSweepConfig(const std::string& path);
SweepConfig ParseSweepConfig(const std::string& text, const std::string& name);
// The hash of everything in `config` that changes the results (after overrides, recompute it).
std::string SweepConfigHash(const SweepConfig& config);

struct SweepOptions {
  std::string out_dir;
  bool quick = false;
  bool resume = false;   // continue the journal in out_dir (its config hash must match)
  int threads = 1;       // samples in parallel, one simulated rig each
  size_t stop_after = 0;  // stop (as if killed) after this many samples were journalled in this run; 0: never
  std::string command;   // the command, for the stamps (the CLI gives the canonical sweep command)
  // Sharding (a cluster's job array): shard_count > 0 runs only the samples that SweepShardOf gives to
  // shard_index, journalled in out_dir/shards/ (ShardJournalPath); no reports until MergeSweepShards. A
  // shard resumes its own journal when it exists.
  int shard_index = 0, shard_count = 0;
  bool require_complete = false;  // refuse to run samples: every one must be in the journal already
  std::string Check() const;
};

// The shard of sample (obj, step, rep) among shard_count: a stable hash of the sample's id, so shards get
// the same share of every configuration whatever the sample list's order.
int SweepShardOf(int obj, int step, int rep, int shard_count);
// out_dir/shards/shard_<K>_of_<N>.jsonl
std::string ShardJournalPath(const std::string& out_dir, int shard_index, int shard_count);

struct SweepProgress {
  struct Row {
    std::string configuration;
    size_t done = 0, total = 0;
    double eta_s = 0.0;
  };
  std::vector<Row> rows;
  size_t samples_done = 0, samples_total = 0;
  double elapsed_s = 0.0;
  double eta_s = 0.0;  // the whole sweep (the sum of the configurations' ETAs)
};

struct SweepSummary {
  size_t samples = 0, results = 0;
  size_t resumed_samples = 0;  // found in the journal
  bool complete = false;       // false when stopped by stop_after
  double seconds = 0.0;
  std::vector<std::string> skipped;  // configurations left out, with the reason
  std::vector<std::string> files;    // written under out_dir
};

// Runs (or resumes) the sweep and, once every sample is done, writes the reports (sweep_report.h).
SweepSummary RunSweep(const SweepConfig& config, const SweepOptions& options,
                      const std::function<void(const SweepProgress&)>& progress = {});

// Merges out_dir/shards/ (every shard of one N, same config hash, mode and git revision, each complete)
// into out_dir/journal.jsonl and writes the reports: the same files as a single-machine run. Refuses a
// missing, duplicated, incomplete or foreign shard with an error naming it.
SweepSummary MergeSweepShards(const SweepConfig& config, const SweepOptions& options);

// The sharded sweep as a Slurm job array plus a merge job (afterok), scripts under out_dir/slurm/.
struct SlurmOptions {
  int array_size = 8;         // shards = array tasks
  std::string partition;      // empty: the cluster's default
  std::string time_limit;     // sbatch --time (e.g. 02:00:00); empty: the partition's default
  int cpus_per_task = 2;      // also the sweep's --threads in each task
  std::string dlppf_binary;   // absolute path of dlppf on the shared filesystem
  std::string workdir;        // where the jobs run (config and model paths are relative to it)
  std::string extra_args;     // the sweep options every task repeats (--quick, --detector, ...)
  std::string Check() const;
};
struct SlurmScripts {
  std::string array_script, merge_script;  // paths written
};
SlurmScripts WriteSlurmScripts(const SweepConfig& config, const std::string& out_dir, const SlurmOptions& options);

// Writes the top views the sweep captures (same seeds, so the same images) as a BOP dataset under
// out_dir: split test_top, scene_id = obj, im_id = step x repeats (full mode) + repeat, with GT poses
// and GT info, and the models. An external detector (the paper's Mask R-CNN, `python3 -m dlppf.detect
// infer`) runs on it; its BOP detections file is what a configuration with locate "detections" reads.
// Returns the number of images.
size_t ExportSweepTopViews(const SweepConfig& config, bool quick, const std::string& out_dir);

}  // namespace dlppf

#endif  // DLPPF_EVAL_SWEEP_H_
