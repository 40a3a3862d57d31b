#include "eval/grasp_trials.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "datasets/objects/catalogue.h"
#include "datasets/objects/object_set.h"
#include "datasets/visibility.h"
#include "src/core/error.h"
#include "src/core/format.h"
#include "src/core/provenance.h"
#include "src/core/seed.h"
#include "src/core/file_io.h"
#include "src/core/kdtree.h"
#include "src/detect/detector.h"
#include "src/detect/ooidh.h"
#include "eval/grasp_rig.h"
#include "src/grasp/execute.h"
#include "src/grasp/gripper.h"
#include "src/grasp/physics.h"
#include "src/pipeline/pipeline.h"
#include "src/ppf/estimator.h"
#include "src/rig/protocol.h"
#include "src/rig/sim_rig.h"
#include "src/sim/renderer.h"
#include "src/sim/set_pieces.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr double kDeg = M_PI / 180.0;

// The paper's Table 6 (Section 4.3): trials, successes, failures per object.
struct PaperRow {
  const char* name;
  int total, success;
};
const std::map<int, PaperRow>& PaperTable6() {
  static const std::map<int, PaperRow> rows = {{3, {"Yellow rubber duck", 30, 26}}, {kBananaId, {"Yellow banana", 30, 28}}};
  return rows;
}

// Each placed object's visible box in the top view (as calc_gt_info.py), scored by its visible
// fraction: what a perfect detector reports.
std::vector<Detection2D> OracleBoxes(GraspRig* rig, const RgbdFrame& top, double min_visible) {
  std::vector<Detection2D> out;
  for (const PlacedGt& g : rig->TopViewGt(top)) {
    if (g.info.px_count_visib <= 0 || g.info.visib_fract < min_visible) continue;
    Detection2D d;
    d.category_id = g.obj_id;
    d.score = g.info.visib_fract;
    const auto& b = g.info.bbox_visib;
    d.bbox = {double(b[0]), double(b[1]), double(b[2]), double(b[3])};
    out.push_back(d);
  }
  return out;
}

// Draws the model's points at a pose into an image (every `step`-th vertex).
void DrawModel(cv::Mat* img, const TriangleMesh& mesh, const Pose& T_cam_obj, const PinholeIntrinsics& K,
               const cv::Scalar& color, int step) {
  for (size_t i = 0; i < mesh.vertices.size(); i += step) {
    const Eigen::Vector3d p = T_cam_obj * mesh.vertices[i].cast<double>();
    if (p.z() <= 1.0) continue;
    const Eigen::Vector2d uv = K.Project(p);
    cv::circle(*img, cv::Point(int(uv.x()), int(uv.y())), 1, color, cv::FILLED);
  }
}

void DrawBox(cv::Mat* img, const Pose& T_cam_box, const Eigen::Vector3d& half, const PinholeIntrinsics& K,
             const cv::Scalar& color) {
  std::vector<cv::Point> c;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p = T_cam_box * Eigen::Vector3d((i & 1 ? 1 : -1) * half.x(), (i & 2 ? 1 : -1) * half.y(),
                                                          (i & 4 ? 1 : -1) * half.z());
    const Eigen::Vector2d uv = K.Project(p);
    c.emplace_back(int(uv.x()), int(uv.y()));
  }
  const int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3}, {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (const auto& e : edges) cv::line(*img, c[e[0]], c[e[1]], color, 2, cv::LINE_AA);
}

cv::Mat ToMat(const RgbImage& rgb) {
  cv::Mat m(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
  cv::Mat bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

// The observed scene around the target for the grasp planner: the top view's points (every
// `stride`-th pixel) in the base frame, less the support (within 5 mm of the floor: the planner keeps
// the fingertips above it anyway) and less the target's own points (within 6 mm of its model at the
// estimate).
std::vector<Eigen::Vector3d> ObservedObstacles(const RgbdFrame& top, const Pose& T_base_cam_top, const KdTree3& model,
                                               const Pose& T_base_obj_est, double floor_z_mm, int stride) {
  std::vector<Eigen::Vector3d> out;
  const Pose T_obj_base = T_base_obj_est.inverse();
  const PinholeIntrinsics& K = DepthIntrinsics(top);
  for (int v = 0; v < top.depth.height; v += stride)
    for (int u = 0; u < top.depth.width; u += stride) {
      const float z = top.depth.at(u, v);
      if (!(z > 0)) continue;
      const Eigen::Vector3d p_cam((u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z);
      const Eigen::Vector3d p = T_base_cam_top * p_cam;
      if (p.z() < floor_z_mm + 5.0) continue;
      if (model.NearestWithin((T_obj_base * p).cast<float>(), 12.0f).index >= 0) continue;
      out.push_back(p);
    }
  return out;
}

}  // namespace

const char* GripperKindName(GripperKind kind) { return kind == GripperKind::k2F85 ? "2f85" : "suction"; }

bool ParseGripperKind(const std::string& name, GripperKind* kind) {
  if (name != "2f85" && name != "suction") return false;
  *kind = name == "2f85" ? GripperKind::k2F85 : GripperKind::kSuction;
  return true;
}

const char* GraspLocateName(GraspLocate locate) { return locate == GraspLocate::kOracle ? "oracle" : "detector"; }

bool ParseGraspLocate(const std::string& name, GraspLocate* locate) {
  if (name != "oracle" && name != "detector") return false;
  *locate = name == "oracle" ? GraspLocate::kOracle : GraspLocate::kDetector;
  return true;
}

std::string GraspTrialsOptions::Check() const {
  if (objects.empty()) return "objects: give at least one object";
  for (int id : objects)
    if (object_set == "paper" && !HasGraspDefinitions(id))
      return "objects: no grasps are defined for object " + std::to_string(id) + " (only duck and banana)";
  if (trials < 1 || trials > 10000) return "trials must be in 1..10000";
  if (pile_size < 1 || pile_size > 12) return "pile_size must be in 1..12";
  if (grippers.empty()) return "grippers: give at least one (2f85, suction)";
  for (size_t i = 0; i < grippers.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (grippers[i] == grippers[j]) return std::string("grippers: ") + GripperKindName(grippers[i]) + " is listed twice";
  if (!(working_distance_mm >= 150 && working_distance_mm <= 1500)) return "working_distance_mm must be in [150, 1500]";
  if (!(force_limit_n >= 0 && force_limit_n <= 10000)) return "force_limit_n must be in [0, 10000] (0: none)";
  if (!(min_visible_fraction >= 0 && min_visible_fraction <= 1)) return "min_visible_fraction must be in [0, 1]";
  if (!(pose_tolerance_mm > 0 && pose_tolerance_deg > 0)) return "pose tolerances must be positive";
  if (images < 0) return "images must be >= 0";
  if (max_views < 1 || max_views > 16) return "max_views must be in 1..16";
  if (out_dir.empty()) return "out_dir: give the output folder";
  // Last: a bad value is named before the missing model of the default locate.
  if (locate == GraspLocate::kDetector && detector_model.empty())
    return "locate detector (the default) needs the compact model folder (--detector DIR; bash tools/detector.sh "
           "prints the default's), or locate oracle";
  return "";
}

namespace {

// One candidate pick: the estimate of an instance and the grasp planned on it.
struct Attempt {
  Pose T_est;
  GraspPlan plan;
  double ppf_ms;
};

// The trials' set-up (the detector, the models the estimator matches and their grasps, the rig and the
// pipeline on it) and one method per step of a trial.
class GraspTrialRunner {
 public:
  GraspTrialRunner(const GraspTrialsOptions& o, std::unique_ptr<Detector2D> detector)
      : o_(o),
        set_(ObjectSet::Get(o.object_set)),
        detector_(std::move(detector)),
        work_dir_((fs::path(o.out_dir) / ".work").string()),
        rig_(o) {
    // The models the estimator matches (BOP models/ of the listed objects, a work folder removed at the
    // end) and their grasps.
    const std::string models_dir = (fs::path(work_dir_) / "models").string();
    for (int id : o.objects) set_.Lookup(id);  // an id the set lacks is refused before anything runs
    set_.Export(work_dir_, CatalogueOptions(), o.objects);
    estimator_ = MakePoseEstimator("ppf", models_dir);
    const std::map<int, double> diameters = DiametersFromModelsInfo((fs::path(models_dir) / "models_info.json").string());
    for (int id : o.objects) {
      grasps_[id] = set_.procedural() ? GraspDefinitions(rig_.world().Model(id)) : GeometricGraspDefinitions(rig_.world().Model(id));
      if (grasps_[id].empty()) ThrowError("", "objects", "no grasp of " + set_.Lookup(id).name + " fits the 2F-85's 85 mm stroke");
      model_trees_[id] = std::make_unique<KdTree3>(rig_.world().Model(id).mesh.vertices);
    }
    // The suction cup's candidates on each model, and every pile object's mesh for the seal's rays.
    if (std::find(o.grippers.begin(), o.grippers.end(), GripperKind::kSuction) != o.grippers.end())
      for (int id : o.objects) {
        const TriangleMesh& mesh = rig_.world().Model(id).mesh;
        SuctionCandidateOptions co;
        co.seed = static_cast<uint64_t>(id);
        suction_[id] = SuctionCandidates(mesh, rig_.cup(), co);
        rays_[id] = std::make_unique<RayMesh>(&mesh);
        com_mass_[id] = {MeshCentroidMm(mesh), ObjectMassKg(id, MeshVolumeMm3(mesh))};
      }
    PipelineOptions po;
    po.move.working_distance_mm = o.working_distance_mm;
    pipeline_ = std::make_unique<HybridPipeline>(&rig_.robot(), &rig_.top(), &rig_.hand(), estimator_.get(), diameters,
                                                 rig_.calibration(), po);
  }
  ~GraspTrialRunner() {
    std::error_code ec;
    fs::remove_all(work_dir_, ec);
  }

  // Trial t of object obj with a gripper; `image` (when not null) gets the picture's path relative to
  // out_dir.
  GraspTrialRecord Run(int obj, int t, GripperKind gripper, std::string* image);

 private:
  std::vector<Attempt> Look(int obj, int t, const RgbdFrame& top, GraspTrialRecord* r);
  GraspPlan Plan(int obj, const Pose& T_base_obj, const std::vector<Eigen::Vector3d>& obstacles, GripperKind gripper);
  void Execute(int obj, const PileResult& settled, PhysicsWorld* physics, const Attempt* pick, GraspTrialRecord* r);
  std::string Draw(int obj, int t, const RgbdFrame& top, const PileResult& settled, const PhysicsWorld& physics,
                   const Attempt* pick, const GraspTrialRecord& r);

  const GraspTrialsOptions& o_;
  const ObjectSet& set_;
  std::unique_ptr<Detector2D> detector_;  // null: the oracle boxes
  const std::string work_dir_;
  GraspRig rig_;
  std::unique_ptr<PoseEstimator> estimator_;
  std::unique_ptr<HybridPipeline> pipeline_;
  std::map<int, std::vector<GraspDefinition>> grasps_;
  std::map<int, std::unique_ptr<KdTree3>> model_trees_;  // to tell the target's points from the clutter
  std::map<int, std::vector<SuctionCandidate>> suction_;  // where the cup seals on each model
  std::map<int, std::unique_ptr<RayMesh>> rays_;
  std::map<int, std::pair<Eigen::Vector3d, double>> com_mass_;  // model frame mm, kg: the cup's load
};

GraspTrialRecord GraspTrialRunner::Run(int obj, int t, GripperKind gripper, std::string* image) {
  GraspTrialRecord r;
  r.index = t;
  r.obj_id = obj;
  r.gripper = gripper;
  r.seed = TrialSeed(o_.seed, 1, obj, t);
  // The pile: the target's class first, then the other objects in turn; Steps 1-2: the top view.
  r.pile = TrialPile(o_.objects, obj, o_.pile_size);
  PhysicsWorld physics(PhysicsOptions(), rig_.support());
  const PileResult settled = DropAndPlace(&rig_, &physics, r.pile, r.seed);
  const RgbdFrame top = CaptureTop(&rig_, TrialSeed(o_.seed, 4, obj, t), TrialSeed(o_.seed, 6, obj, t));
  const std::vector<Attempt> attempts = Look(obj, t, top, &r);
  // The pick: the first clear plan, else the first feasible one, else the first estimate.
  const Attempt* pick = nullptr;
  for (const Attempt& at : attempts)
    if (at.plan.ok && at.plan.clear_of_obstacles) pick = &at;
  if (!pick)
    for (const Attempt& at : attempts)
      if (at.plan.ok && !pick) pick = &at;
  if (!pick && !attempts.empty()) pick = &attempts.front();
  r.estimated = pick != nullptr;
  Execute(obj, settled, &physics, pick, &r);
  if (image && t < o_.images) *image = Draw(obj, t, top, settled, physics, pick, r);
  return r;
}

// Steps 2-7 on the top view: the boxes, OoIDH's query list of the target's class, eq. 2 + min-Z for each
// instance; the picks are tried from the highest down (the top of the pile first): the move, the capture,
// PPF and the grasp plan for each, until one plan misses the clutter seen from above, at most `max_views`.
std::vector<Attempt> GraspTrialRunner::Look(int obj, int t, const RgbdFrame& top, GraspTrialRecord* r) {
  const std::vector<Detection2D> dets = detector_ ? detector_->Detect(top.rgb, DetectOptions()) : OracleBoxes(&rig_, top, o_.min_visible_fraction);
  const OoidhResult list = BuildQueryList(dets, {obj});
  std::vector<std::pair<double, TargetLocation>> located;
  for (const PoseQuery& q : list.queries) {
    const TargetLocation loc = pipeline_->LocateIn(top, BoxQuery{q.u, q.v, std::hypot(q.bbox[2], q.bbox[3])});
    if (loc.ok) located.emplace_back(-(rig_.calibration().T_base_cam_top * loc.A_cam).z(), loc);
  }
  std::stable_sort(located.begin(), located.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  if (list.queries.empty()) r->error = "no " + set_.Lookup(obj).name + " in the top view";
  else if (located.empty()) r->error = "locate: no valid disparity at any instance";
  r->located = !located.empty();
  std::vector<Attempt> attempts;
  for (size_t i = 0; i < located.size() && int(i) < o_.max_views; ++i) {
    // Step 5: the one-stage move; Steps 6-7: capture, crop and PPF with the class.
    const MovePlan move = pipeline_->PlanMove(located[i].second, obj);
    if (!move.ok) {
      r->error = "move: " + move.error;
      continue;
    }
    rig_.robot().Reseed(TrialSeed(o_.seed, 5, obj, t * 16 + int(i)));
    rig_.robot().MoveTo(move.T_base_flange);
    rig_.hand().SetSeed(TrialSeed(o_.seed, 7, obj, t * 16 + int(i)));
    rig_.hand().SetLight(RandomizedLight(TrialSeed(o_.seed, 8, obj, t * 16 + int(i))));
    const QueryOutcome q = pipeline_->Estimate(obj, rig_.calibration().T_base_cam_top * located[i].second.A_cam);
    if (!q.estimated) {
      r->error = q.error;
      continue;
    }
    const std::vector<Eigen::Vector3d> obstacles = ObservedObstacles(
        top, rig_.calibration().T_base_cam_top, *model_trees_.at(obj), q.T_base_obj, rig_.support().FloorZ(), 3);
    const GraspPlan plan = Plan(obj, q.T_base_obj, obstacles, r->gripper);
    attempts.push_back({q.T_base_obj, plan, q.timing.ppf_ms});
    if (plan.ok && plan.clear_of_obstacles) break;
  }
  r->views = static_cast<int>(attempts.size());
  return attempts;
}

// The gripper's plan on an estimate: the 2F-85's grasps or the cup's sealing points.
GraspPlan GraspTrialRunner::Plan(int obj, const Pose& T_base_obj, const std::vector<Eigen::Vector3d>& obstacles,
                                 GripperKind gripper) {
  if (gripper == GripperKind::kSuction) {
    const auto& [com_obj, mass_kg] = com_mass_.at(obj);
    return PlanSuction(suction_.at(obj), T_base_obj, com_obj, mass_kg, rig_.support().FloorZ(), rig_.cup(), SuctionPlanOptions(),
                       &obstacles);
  }
  return PlanGrasp(grasps_.at(obj), T_base_obj, rig_.support().FloorZ(), rig_.gripper(), GraspPlanOptions(),
                   &rig_.world().Model(obj).mesh.vertices, &obstacles);
}

// The pick's grasp on the true pile: the estimate belongs to the nearest instance of its class (it may be
// a neighbour of the instance the move aimed at), its error against that instance, the 2F-85 closed (or
// the suction cup sealed) and lifted, the outcome classified.
void GraspTrialRunner::Execute(int obj, const PileResult& settled, PhysicsWorld* physics, const Attempt* pick,
                               GraspTrialRecord* r) {
  if (!pick) {
    r->failure = GraspFailureName(GraspFailure::kNotFound);
    return;
  }
  const GraspPlan& plan = pick->plan;
  r->ppf_ms = pick->ppf_ms;
  r->error.clear();
  double nearest = 1e18;
  for (int k = 0; k < physics->num_objects(); ++k) {
    if (physics->ObjectId(k) != obj) continue;
    const double d = (settled.T_base_obj[k].translation() - pick->T_est.translation()).norm();
    if (d < nearest) {
      nearest = d;
      r->target = k;
    }
  }
  const Pose& T_true = settled.T_base_obj[r->target];
  r->t_err_mm = (T_true.translation() - pick->T_est.translation()).norm();
  r->r_err_deg = RotationAngleBetween(T_true.linear(), pick->T_est.linear()) / kDeg;
  r->clear_of_obstacles = plan.clear_of_obstacles;
  if (!plan.ok) {
    r->failure = GraspFailureName(GraspFailure::kUnreachable);
    r->error = "grasp: " + plan.error;
    return;
  }
  r->grasp = plan.grasp;
  r->tilt_deg = plan.tilt_deg;
  ExecuteOptions eo;
  eo.force_limit_n = o_.force_limit_n;
  GraspExecution exec;
  if (r->gripper == GripperKind::kSuction) {
    std::vector<const RayMesh*> meshes;
    for (int k = 0; k < physics->num_objects(); ++k) meshes.push_back(rays_.at(physics->ObjectId(k)).get());
    exec = ExecuteSuction(physics, r->target, plan, rig_.cup(), meshes, eo);
    r->sealed = exec.sealed;
    r->seal_leak = exec.seal_leak;
  } else {
    exec = ExecuteGrasp(physics, r->target, plan, rig_.gripper(), eo);
  }
  r->first_contact = exec.first_contact;
  r->max_force_n = exec.max_force_n;
  r->force_stopped = exec.force_stopped;
  r->neighbours_pushed_mm = exec.neighbours_pushed_mm;
  r->neighbours_hit = static_cast<int>(exec.neighbours_hit.size());
  r->target_moved_mm = exec.target_moved_mm;
  r->lifted_mm = exec.lifted_mm;
  r->physics_s = exec.simulated_s;
  r->success = exec.success;
  const auto classify = r->gripper == GripperKind::kSuction ? ClassifySuctionFailure : ClassifyFailure;
  r->failure = GraspFailureName(classify(exec, r->t_err_mm, r->r_err_deg, o_.pose_tolerance_mm, o_.pose_tolerance_deg));
}

// The trial as a picture: the top view with the estimate (red), the truth (green) and the planned fingers
// (yellow); beside it the scene after the lift. Returns its path relative to out_dir.
std::string GraspTrialRunner::Draw(int obj, int t, const RgbdFrame& top, const PileResult& settled,
                                   const PhysicsWorld& physics, const Attempt* pick, const GraspTrialRecord& r) {
  const GraspPlan plan = pick ? pick->plan : GraspPlan();
  cv::Mat left = ToMat(top.rgb);
  const Pose T_top_base = rig_.layout().T_base_cam_top.inverse();
  if (r.estimated) {
    const TriangleMesh& mesh = rig_.world().Model(obj).mesh;
    DrawModel(&left, mesh, T_top_base * settled.T_base_obj[r.target], top.K, cv::Scalar(60, 200, 60), 40);
    DrawModel(&left, mesh, T_top_base * pick->T_est, top.K, cv::Scalar(40, 40, 230), 40);
  }
  const bool suction = r.gripper == GripperKind::kSuction;
  if (plan.ok)
    for (const GripperBox& b : suction ? SuctionToolParts(rig_.cup()) : GripperBoxes(rig_.gripper(), plan.opening_mm))
      if (b.part == "finger_left" || b.part == "finger_right" || b.part == "cup")
        DrawBox(&left, T_top_base * plan.T_base_grip * b.T_grip_box, b.half_mm, top.K, cv::Scalar(0, 220, 255));
  rig_.Sync(physics, plan.ok && r.estimated, r.gripper);
  const PinholeIntrinsics K = RcVisardColor();
  const Eigen::Vector3d c = rig_.support().disc_center_mm + Eigen::Vector3d(0, 0, 120);
  RenderOptions ro;
  ro.light = RandomizedLight(TrialSeed(o_.seed, 6, obj, t));
  const RenderedFrame view = Render(rig_.world().scene(), K, LookAt(c + Eigen::Vector3d(-420, -380, 330), c, {0, 0, 1}), ro);
  rig_.HideGripper();
  cv::Mat right = ToMat(view.rgb);
  cv::resize(left, left, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  cv::resize(right, right, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  const std::string label = set_.Lookup(obj).name + (suction ? " suction" : "") + " trial " + std::to_string(t) + ": " +
                            (r.success ? std::string("success") : r.failure);
  cv::putText(left, label, cv::Point(10, 25), cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(255, 255, 255), 2);
  cv::Mat both;
  cv::hconcat(left, right, both);
  const std::string rel = "images/trial_" + set_.Lookup(obj).name + (suction ? "_suction_" : "_") + std::to_string(t) + ".png";
  std::vector<uchar> png;
  cv::imencode(".png", both, png);
  WriteFileAtomic((fs::path(o_.out_dir) / rel).string(), std::string(png.begin(), png.end()));
  return rel;
}

// One row of trials.csv.
std::string TrialCsvRow(const ObjectSet& set, const GraspTrialRecord& r) {
  std::string pile_ids;
  for (int id : r.pile) pile_ids += (pile_ids.empty() ? "" : " ") + std::to_string(id);
  return set.Lookup(r.obj_id).name + "," + GripperKindName(r.gripper) + "," + std::to_string(r.index) + "," +
         std::to_string(r.seed) + "," + pile_ids + "," + (r.located ? "1" : "0") + "," + std::to_string(r.views) + "," +
         (r.estimated ? "1" : "0") + ",\"" + r.error + "\"," + std::to_string(r.target) + "," + FormatFixed(r.t_err_mm, 2) + "," +
         FormatFixed(r.r_err_deg, 2) + "," + r.grasp + "," + FormatFixed(r.tilt_deg, 1) + "," + (r.clear_of_obstacles ? "1" : "0") + "," +
         r.first_contact + "," + std::to_string(r.neighbours_hit) + "," + FormatFixed(r.target_moved_mm, 2) + "," +
         FormatFixed(r.lifted_mm, 1) + "," + FormatFixed(r.max_force_n, 0) + "," + (r.force_stopped ? "1" : "0") + "," +
         FormatFixed(r.neighbours_pushed_mm, 1) + "," + (r.sealed ? "1" : "0") + "," + r.seal_leak + "," + (r.success ? "1" : "0") +
         "," + r.failure + "\n";
}

// The gripper as the tables name it.
std::string GripperLabel(GripperKind kind) { return kind == GripperKind::k2F85 ? "2F-85" : "suction cup"; }

// Table 6 with the paper's rows beside ours: per object and gripper (the 2F-85's rows as "ours", the
// suction cup's as "ours, suction").
std::string Table6Markdown(const GraspTrialsOptions& o, const ObjectSet& set, const GraspTrialsSummary& summary,
                           const std::string& stamp) {
  const bool suction = std::find(o.grippers.begin(), o.grippers.end(), GripperKind::kSuction) != o.grippers.end();
  const SuctionCupGeometry cup;
  std::string tools;
  for (GripperKind g : o.grippers) {
    if (!tools.empty()) tools += " or ";
    tools += g == GripperKind::k2F85 ? "a Robotiq 2F-85 model closes on the true pile"
                                     : "a " + FormatFixed(cup.cup_diameter_mm, 0) + " mm bellows suction cup at -" +
                                           FormatFixed(cup.vacuum_kpa, 0) + " kPa seals on it (Dex-Net 3.0's seal and wrench model)";
  }
  std::string md = std::string("# Table 6: pick-up success rate with a 2-finger gripper") + (suction ? " and a suction cup" : "") +
                   " (simulated)\n\n" + stamp + "\n\nPiles of " + std::to_string(o.pile_size) +
                   " objects (the target's class and the others in turn) dropped into " + (o.bin ? "a bin" : "the turntable") +
                   " by Bullet; boxes: " +
                   (o.locate == GraspLocate::kOracle ? "each object's visible box in the top view (a perfect detector)"
                                                      : "the compact detector of " + o.detector_model) +
                   "; one-stage move to " + FormatFixed(o.working_distance_mm, 0) + " mm; PPF with the class; " + tools +
                   " and lifts 150 mm; " +
                   (o.force_limit_n > 0 ? "the arm stops when the tool pushes on anything harder than " + FormatFixed(o.force_limit_n, 0) + " N"
                                        : std::string("no force limit on the arm (dlppf grasp --force-limit)")) +
                   (o.grippers.size() > 1 ? ". Every gripper gets the same piles, views and estimates (the same seeds)" : "") +
                   ".\n\n| | Total trials | Success | Fail | Success rate (%) |\n|---|---:|---:|---:|---:|\n";
  auto row = [](const std::string& name, int n, int ok) {
    return "| " + name + " | " + std::to_string(n) + " | " + std::to_string(ok) + " | " + std::to_string(n - ok) + " | " +
           FormatFixed(100.0 * ok / n, 2) + " |\n";
  };
  int paper_total = 0, paper_success = 0;
  std::map<GripperKind, std::pair<int, int>> ours;  // total, success
  for (int obj : o.objects) {
    const auto p = PaperTable6().find(obj);
    if (set.procedural() && p != PaperTable6().end()) {
      md += row(std::string(p->second.name) + ", paper", p->second.total, p->second.success);
      paper_total += p->second.total;
      paper_success += p->second.success;
    }
    for (GripperKind g : o.grippers) {
      const int n = summary.total.at({g, obj}), k = summary.success.at({g, obj});
      md += row(set.Lookup(obj).display_name + (g == GripperKind::k2F85 ? ", ours" : ", ours, suction"), n, k);
      ours[g].first += n;
      ours[g].second += k;
    }
  }
  if (paper_total > 0) md += row("Average, paper", paper_total, paper_success);
  for (GripperKind g : o.grippers)
    md += row(g == GripperKind::k2F85 ? "Average, ours" : "Average, ours, suction", ours[g].first, ours[g].second);
  return md;
}

// The causes of one gripper's failures, in the order they are assigned.
std::vector<std::string> FailureCauses(GripperKind kind) {
  if (kind == GripperKind::kSuction)
    return {"not_found", "force_stop", "collision", "pose_error", "unreachable", "no_seal", "dropped"};
  return {"not_found", "force_stop", "finger_collision", "pose_error", "unreachable", "slipped"};
}

// One gripper's table of failures by cause.
std::string FailureTable(const GraspTrialsOptions& o, const ObjectSet& set, const GraspTrialsSummary& summary, GripperKind g) {
  const std::vector<std::string> causes = FailureCauses(g);
  std::string fmd = "| object | trials | failures |";
  for (const std::string& c : causes) fmd += " " + c + " |";
  fmd += " neighbour touched on approach (all trials) | neighbours pushed mm (median / max) | max force N (median) |"
         " over the arm's " + FormatFixed(kArmForceLimitN, 0) + " N (trials) | median t err mm | median r err deg |\n|---|---:|---:|";
  for (size_t i = 0; i < causes.size(); ++i) fmd += "---:|";
  fmd += "---:|---:|---:|---:|---:|---:|\n";
  auto median = [](std::vector<double> v) {
    if (v.empty()) return std::string("-");
    std::sort(v.begin(), v.end());
    return FormatFixed(v[v.size() / 2], 1);
  };
  for (int obj : o.objects) {
    std::map<std::string, int> n;
    int touched = 0, over = 0;
    std::vector<double> te, re, pushed, force;
    for (const GraspTrialRecord& r : summary.trials) {
      if (r.obj_id != obj || r.gripper != g) continue;
      if (!r.success) ++n[r.failure];
      touched += r.first_contact == "neighbour";
      over += r.max_force_n > kArmForceLimitN;
      if (!r.grasp.empty()) {  // the trials that moved the arm
        pushed.push_back(r.neighbours_pushed_mm);
        force.push_back(r.max_force_n);
      }
      if (r.estimated) {
        te.push_back(r.t_err_mm);
        re.push_back(r.r_err_deg);
      }
    }
    const int total = summary.total.at({g, obj}), failures = total - summary.success.at({g, obj});
    fmd += "| " + set.Lookup(obj).display_name + " | " + std::to_string(total) + " | " + std::to_string(failures) + " |";
    for (const std::string& c : causes) fmd += " " + std::to_string(n[c]) + " |";
    const std::string max_pushed = pushed.empty() ? "-" : FormatFixed(*std::max_element(pushed.begin(), pushed.end()), 1);
    fmd += " " + std::to_string(touched) + " | " + median(pushed) + " / " + max_pushed + " | " + median(force) + " | " +
           std::to_string(over) + " | " + median(te) + " | " + median(re) + " |\n";
  }
  return fmd;
}

// Failures by cause per gripper, how often the open tool touched a neighbour on the way in, the suction
// cup's leaks, and the pictures.
std::string FailuresMarkdown(const GraspTrialsOptions& o, const ObjectSet& set, const GraspTrialsSummary& summary,
                             const std::string& stamp, const std::vector<std::string>& images) {
  std::string fmd = "# Grasp failures by cause\n\n" + stamp +
                    "\n\nCauses, in the order they are assigned: `force_stop` (the tool pushed on something harder "
                    "than the arm's force limit, " + (o.force_limit_n > 0 ? FormatFixed(o.force_limit_n, 0) + " N" : std::string("off in this run")) +
                    ", and the arm stopped), `finger_collision` / `collision` (the open gripper's or the suction tool's first "
                    "contact on its way in was a neighbour), `pose_error` (the estimate is off by more than " +
                    FormatFixed(o.pose_tolerance_mm, 0) + " mm or " + FormatFixed(o.pose_tolerance_deg, 0) +
                    " deg, or the tool came down on the target early), `unreachable` (no grasp within the wrist's tilt "
                    "limit clears the object and the support, or the tool hit the bin), `slipped` (2F-85: none of these, "
                    "yet the object fell), `no_seal` (suction: the rim did not seal on the true surface), `dropped` "
                    "(suction: it sealed, but the load broke the seal). `not_found`: the vision steps gave no pose. "
                    "Without a force limit the trials are marked instead: `over the arm's " + FormatFixed(kArmForceLimitN, 0) +
                    " N` counts those whose tool pushed on anything harder than a UR5e-class arm's default tool force "
                    "limit (where a real arm would have stopped).\n";
  for (GripperKind g : o.grippers) {
    fmd += "\n## " + GripperLabel(g) + "\n\n" + FailureTable(o, set, summary, g);
    if (g != GripperKind::kSuction) continue;
    std::map<std::string, int> leaks;
    for (const GraspTrialRecord& r : summary.trials)
      if (r.gripper == g && !r.grasp.empty() && !r.sealed) ++leaks[r.seal_leak];
    fmd += "\nWhy the rim did not seal (trials that reached the surface without a seal):";
    if (leaks.empty()) fmd += " none";
    for (const auto& [leak, k] : leaks) fmd += " " + leak + " " + std::to_string(k) + ";";
    fmd += "\n";
  }
  fmd += "\n## Trials drawn\n\nLeft: the top view with the estimate (red points), the truth (green) and the planned fingers "
         "or cup (yellow). Right: the scene after the lift.\n\n";
  for (const std::string& rel : images) fmd += "![](" + rel + ")\n\n";
  return fmd;
}

std::string SummaryJson(const GraspTrialsOptions& o, const ObjectSet& set, const GraspTrialsSummary& summary) {
  Json js;
  js["format"] = "dlppf-grasp-1";
  js["command"] = o.command;
  js["seed"] = o.seed;
  js["pile_size"] = o.pile_size;
  js["bin"] = o.bin;
  js["locate"] = GraspLocateName(o.locate);
  js["force_limit_n"] = o.force_limit_n;
  for (GripperKind g : o.grippers) {
    Json& out = js["grippers"][GripperKindName(g)];
    int total = 0, success = 0;
    for (int obj : o.objects) {
      Json e;
      e["total"] = summary.total.at({g, obj});
      e["success"] = summary.success.at({g, obj});
      e["rate"] = double(summary.success.at({g, obj})) / summary.total.at({g, obj});
      out["objects"][set.Lookup(obj).name] = e;
      total += summary.total.at({g, obj});
      success += summary.success.at({g, obj});
    }
    out["overall_rate"] = double(success) / total;
  }
  return js.dump(2) + "\n";
}

// A model that lacks a class of the trials (a compact model trained before the banana was a class) would
// find no instance of it in any pile: refused, naming the file.
void RequireDetectorClasses(const std::string& model_dir, const std::vector<int>& objects) {
  const std::string sidecar = (fs::path(model_dir) / "compact.json").string();
  std::vector<int> classes;
  try {
    const Json meta = Json::parse(ReadFileToString(sidecar));
    for (const auto& c : meta.at("classes")) classes.push_back(c.get<int>());
  } catch (const std::exception& e) {
    ThrowError(sidecar, "classes", std::string("expected a list of object ids (") + e.what() + ")");
  }
  for (int id : objects)
    if (std::find(classes.begin(), classes.end(), id) == classes.end())
      ThrowError(sidecar, "classes", "the model has no class " + std::to_string(id) +
                                         " (retrain it: bash tools/detector.sh; the default covers the nine objects and the banana)");
}

}  // namespace

GraspTrialsSummary RunGraspTrials(const GraspTrialsOptions& o,
                                  const std::function<void(int, int, const GraspTrialRecord&)>& progress) {
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "grasp options", e);
  const auto t_start = std::chrono::steady_clock::now();
  // The detector first: a bad model folder is refused before anything is written.
  std::unique_ptr<Detector2D> detector;
  if (o.locate == GraspLocate::kDetector) {
    RequireDetectorClasses(o.detector_model, o.objects);
    detector = LoadCompactDetector(o.detector_model);
  }
  MakeDirectories(o.out_dir);
  MakeDirectories((fs::path(o.out_dir) / "images").string());
  GraspTrialsSummary summary;
  const ObjectSet& set = ObjectSet::Get(o.object_set);
  std::string csv =
      "object,gripper,trial,seed,pile,located,views,estimated,error,target,t_err_mm,r_err_deg,grasp,tilt_deg,"
      "clear_of_obstacles,first_contact,neighbours_hit,target_moved_mm,lifted_mm,max_force_n,force_stopped,"
      "neighbours_pushed_mm,sealed,seal_leak,success,failure\n";
  std::vector<std::string> images;
  {
    GraspTrialRunner runner(o, std::move(detector));
    const int total = static_cast<int>(o.objects.size() * o.grippers.size()) * o.trials;
    for (int obj : o.objects) {
      for (int t = 0; t < o.trials; ++t) {
        for (GripperKind g : o.grippers) {
          std::string image;
          const GraspTrialRecord r = runner.Run(obj, t, g, &image);
          if (!image.empty()) images.push_back(image);
          csv += TrialCsvRow(set, r);
          ++summary.total[{g, obj}];
          summary.success[{g, obj}] += r.success;
          summary.trials.push_back(r);
          if (progress) progress(static_cast<int>(summary.trials.size()), total, r);
        }
      }
    }
  }
  const std::string stamp = "Made by `" + (o.command.empty() ? std::string("dlppf grasp") : o.command) + "` · git " +
                            GitRevision() + " · seed " + std::to_string(o.seed);
  WriteFileAtomic((fs::path(o.out_dir) / "table6.md").string(), Table6Markdown(o, set, summary, stamp));
  WriteFileAtomic((fs::path(o.out_dir) / "failures.md").string(), FailuresMarkdown(o, set, summary, stamp, images));
  WriteFileAtomic((fs::path(o.out_dir) / "trials.csv").string(), csv);
  WriteFileAtomic((fs::path(o.out_dir) / "summary.json").string(), SummaryJson(o, set, summary));
  summary.files = {"table6.md", "failures.md", "trials.csv", "summary.json"};
  summary.files.insert(summary.files.end(), images.begin(), images.end());
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return summary;
}

}  // namespace dlppf
