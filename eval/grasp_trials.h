// Pick-and-place trials in simulation (Le et al., Section 4.3 and Table 6): piles of ducks and bananas
// settled by Bullet in a bin, the hybrid pipeline's Steps 1-7 on the rig's simulated cameras (top view,
// target choice, eq. 2 + min-Z, one-stage move to 200 mm, D435 capture, size crop, PPF with the class),
// a grasp planned on the estimated pose, and the grasp carried out by a 2F-85 on the true pile; or, the
// paper's future work, by a suction cup (src/grasp/suction.h) on the same piles.
#ifndef DLPPF_EVAL_GRASP_TRIALS_H_
#define DLPPF_EVAL_GRASP_TRIALS_H_

#include <cstdint>
#include <functional>
#include <map>
#include <utility>
#include <string>
#include <vector>

#include "datasets/objects/catalogue.h"
#include "src/core/pose.h"

namespace dlppf {

// Step 2's boxes: each object's visible box in the top view (as a perfect detector would give), or the
// compact detector's.
enum class GraspLocate { kOracle, kDetector };
const char* GraspLocateName(GraspLocate locate);  // "oracle", "detector"
bool ParseGraspLocate(const std::string& name, GraspLocate* locate);  // false for an unknown name

// The end effector: the Robotiq 2F-85 of the paper, or the suction cup of its future work.
enum class GripperKind { k2F85, kSuction };
const char* GripperKindName(GripperKind kind);  // "2f85", "suction"
bool ParseGripperKind(const std::string& name, GripperKind* kind);  // false for an unknown name

struct GraspTrialsOptions {
  // The objects: "paper" (the catalogue; the duck and banana have designed grasps) or a models folder
  // (`dlppf objects import`; grasps from each object's geometry, GeometricGraspDefinitions).
  std::string object_set = "paper";
  std::vector<int> objects = {3, 10};  // ids of the set with grasps (paper: duck, banana); `trials` of each
  int trials = 30;                     // per object (the paper's 30)
  int pile_size = 5;                   // objects per pile: the target's class first, then the others in turn
  // Each gripper runs every trial on the same pile (the same seeds: the same pile, views and estimates).
  std::vector<GripperKind> grippers = {GripperKind::k2F85};
  bool bin = true;                     // an open bin on the turntable (false: the bare disc)
  // The paper's Step 2: the compact detector (its model must have a class for each of `objects`: the
  // default model covers the nine and the banana); oracle boxes are the ablation.
  GraspLocate locate = GraspLocate::kDetector;
  std::string detector_model;          // the compact model folder (tools/detector.sh prints the default's)
  double working_distance_mm = 200.0;  // the one-stage move (Section 3.3, Step 5)
  double min_visible_fraction = 0.5;   // candidates for the pick: at least this much of them in view
  int max_views = 3;                   // instances looked at (move + PPF + plan) before giving up on a clear grasp
  // The arm's force limit (ExecuteOptions::force_limit_n; kArmForceLimitN = 150 N is a UR5e-class arm's
  // default). Not on by default yet: at 150 N, 4 of the quick run's 5 banana approaches stop on the bin,
  // their fingertips pressing its floor at 209-333 N in a world of rigid bodies (no compliance in the pads,
  // the fingers or the arm), where the trials without a limit lift the banana; 0: none.
  double force_limit_n = 0.0;
  double pose_tolerance_mm = 10.0;     // a failure with a larger pose error is a pose error
  double pose_tolerance_deg = 15.0;
  uint64_t seed = 1;
  int images = 4;                      // trials drawn as PNG (the first ones of each object)
  std::string out_dir;
  std::string command;                 // stamped into the reports
  std::string Check() const;
};

struct GraspTrialRecord {
  int index = 0;                 // within its object's trials
  int obj_id = 0;
  GripperKind gripper = GripperKind::k2F85;
  uint64_t seed = 0;
  std::vector<int> pile;         // obj ids, in drop order
  bool located = false, estimated = false;
  int views = 0;                 // instances looked at with the eye-in-hand camera
  std::string error;             // the vision step that failed
  int target = -1;               // the pile index the estimate belongs to (nearest of the class)
  double t_err_mm = -1, r_err_deg = -1;
  std::string grasp;             // the definition used
  double tilt_deg = 0;
  bool clear_of_obstacles = false;  // the plan misses the clutter seen in the top view
  std::string first_contact = "none";
  int neighbours_hit = 0;
  double target_moved_mm = 0, lifted_mm = 0;
  double max_force_n = 0;          // the gripper's largest contact force (approach and lift)
  bool force_stopped = false;      // the force limit stopped the arm
  double neighbours_pushed_mm = 0; // the largest displacement of another object of the pile
  bool sealed = false;             // the suction cup sealed on the true surface
  std::string seal_leak;           // why not (SealLeakName); empty for the 2F-85
  bool success = false;
  std::string failure = "none";  // GraspFailureName
  double ppf_ms = 0, physics_s = 0;
};

struct GraspTrialsSummary {
  std::vector<GraspTrialRecord> trials;
  std::map<std::pair<GripperKind, int>, int> total, success;  // per gripper and object
  std::vector<std::string> files;     // written, relative to out_dir
  double seconds = 0;
};

// Runs every trial and writes OUT/table6.md, failures.md, trials.csv, summary.json and
// images/trial_<object>_<k>.png (images/trial_<object>_suction_<k>.png for the suction cup). Deterministic per seed (the CSV and tables; timings aside).
GraspTrialsSummary RunGraspTrials(const GraspTrialsOptions& options,
                                  const std::function<void(int done, int total, const GraspTrialRecord&)>& progress = {});

// The success rate against the pile's size, so that "denser than the paper" is a measured question: the
// trials of `base` (its grippers, objects, trials per object and seed) on piles of each size, each into
// OUT/pile_<n>/ as RunGraspTrials writes it, and OUT/pile_curve.md / pile_curve.csv with the rate per
// size, gripper and object and where the paper's 90 % average falls on the curve.
struct PileCurveOptions {
  GraspTrialsOptions base;             // base.pile_size is ignored; base.out_dir is OUT
  std::vector<int> pile_sizes = {1, 3, 5, 8};
  std::string Check() const;
};
struct PileCurvePoint {
  int pile_size = 0;
  GripperKind gripper = GripperKind::k2F85;
  int total = 0, success = 0;
  std::map<int, std::pair<int, int>> objects;  // obj id -> (total, success)
};
struct PileCurveResult {
  std::vector<PileCurvePoint> points;  // by size, then gripper
  // Per gripper: the pile size at which the average rate crosses the paper's 90 % (linear between the
  // measured sizes); -1 when every size is above it, 0 when every size is below.
  std::map<GripperKind, double> crossing;
  std::vector<std::string> files;
};
PileCurveResult RunPileCurve(const PileCurveOptions& options,
                             const std::function<void(int done, int total, const GraspTrialRecord&)>& progress = {});

// Top views of grasp piles as a BOP split, for the 2D detector (Section 4.1's training data, here of
// the grasp experiment's scenes): rgb/ (the rig's rc_visard top view, 640 x 480, as the trials capture
// it), scene_camera, scene_gt (T_cam_obj of every pile object), scene_gt_info, mask/ and mask_visib/
// (calc_gt_info.py's visibility rule, delta 15 mm, on the view's depth). Two kinds of pile:
//   trial   pile t of each of `objects`, exactly as RunGraspTrials with this seed, pile size and bin drops
//           and views it (the same Bullet pile, camera noise and light): Table 6's own scenes, held out
//           from any training pile;
//   random  `piles` piles of 1..max_pile objects, each a draw from `objects` (p = objects_weight) or
//           else from the rest of the set and its extras, with seeds of their own: training piles.
struct PileViewsOptions {
  std::string object_set = "paper";
  std::vector<int> objects = {3, 10};
  bool trial_piles = true;
  int piles = 30;            // trial: per object; random: in all
  int pile_size = 5;         // trial piles
  int max_pile = 8;          // random piles
  double objects_weight = 0.6;
  std::vector<int> extra_objects = {kBananaId};  // random piles: drawn beside the set's own (paper: the banana)
  bool bin = true;
  uint64_t seed = 1;
  std::string split = "test_top";
  int first_scene = 0;       // the split's scene folders from this id (1000 images each)
  int threads = 2;           // views simulated side by side (the files do not depend on it)
  std::string Check() const;
};
struct PileViewsResult {
  int images = 0, instances = 0;
  std::map<int, int> instances_per_object;
  double mean_visib_fract = 0.0;
};
// Writes DATASET/SPLIT/<scene>/ (each scene folder built apart and renamed into place: an existing scene
// folder of that id is an error), camera_SPLIT.json, and DATASET/models/ of the objects when DATASET has
// none. Deterministic per seed.
PileViewsResult WritePileViews(const std::string& dataset_dir, const PileViewsOptions& options,
                               const std::function<void(int done, int total)>& progress = {});

}  // namespace dlppf

#endif  // DLPPF_EVAL_GRASP_TRIALS_H_
