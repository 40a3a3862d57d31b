// End-to-end scoring on a simulated split: the GT scores 1 on every metric, known perturbations score
// exactly what the thresholds predict, and the BOP matching rules hold.
#include "eval/scoring.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <chrono>
#include <mutex>
#include <random>
#include <set>

#include "datasets/bop.h"
#include "datasets/objects/catalogue.h"
#include "eval/gt_results.h"
#include "src/core/error.h"
#include "src/ppf/estimator.h"
#include "src/rig/protocol.h"
#include "src/sim/render_scene.h"

namespace dlppf {
namespace {

const std::string kSplit = "test_hand200";

// A small dataset (duck and glue, 2 steps, 1 repeat, at 0.2 m), made once per test process.
const std::string& Dataset() {
  static const std::string dir = [] {
    const std::string d = testing::TempDir() + "/dlppf_eval_ds_" + std::to_string(getpid());
    std::filesystem::remove_all(d);
    TurntableProtocolOptions o;
    o.objects = {3, 5};
    o.steps = 2;
    o.repeats = 1;
    o.distances_mm = {200.0};
    o.mesh_cell_mm = 3.0;
    o.layout.clutter_objects = 2;
    CollectTurntableDataset(d, o);
    return d;
  }();
  return dir;
}

// Dataset() with the glue annotated as BOP annotates LM-O's glue: symmetric under a half turn about its
// axis y (our glue's embossed KS breaks it geometrically, so the catalogue does not annotate it).
const std::string& SymmetricGlueDataset() {
  static const std::string dir = [] {
    const std::string d = testing::TempDir() + "/dlppf_eval_ds_sym_" + std::to_string(getpid());
    std::filesystem::remove_all(d);
    std::filesystem::copy(Dataset(), d, std::filesystem::copy_options::recursive);
    Eigen::Matrix4d S = Eigen::Matrix4d::Identity();
    S(0, 0) = S(2, 2) = -1.0;
    for (const std::string sub : {"models", "models_eval"}) {
      const std::string path = d + "/" + sub + "/models_info.json";
      ModelsInfo info = ReadModelsInfo(path);
      info.at(5).symmetries_discrete = {S};
      WriteModelsInfo(path, info);
    }
    return d;
  }();
  return dir;
}

double Recall(const EvalReport& r, const std::string& metric) {
  for (const MetricScore& m : r.metrics)
    if (m.name == metric) return m.recall;
  ADD_FAILURE() << "no metric " << metric;
  return -1;
}

std::vector<PoseEstimate> Perturbed(double t_mm, double r_deg, uint64_t seed = 3) {
  GtResultsOptions o;
  o.translation_mm = t_mm;
  o.rotation_deg = r_deg;
  o.seed = seed;
  return GtAsResults(Dataset(), kSplit, o);
}

TEST(ScoringTest, GroundTruthScoresOneEverywhere) {
  const std::vector<PoseEstimate> gt = Perturbed(0, 0);
  ASSERT_EQ(gt.size(), 4u);  // 2 objects x 2 steps, one target each
  const EvalReport r = EvaluatePoses(Dataset(), kSplit, gt);
  EXPECT_EQ(r.num_targets, 4u);
  EXPECT_EQ(r.num_estimates, 4u);
  for (const MetricScore& m : r.metrics) {
    EXPECT_DOUBLE_EQ(m.recall, 1.0) << m.name;
    for (double v : m.recall_per_threshold) EXPECT_DOUBLE_EQ(v, 1.0) << m.name;
    for (const auto& [obj, v] : m.recall_per_object) EXPECT_DOUBLE_EQ(v, 1.0) << m.name << " obj " << obj;
  }
  ASSERT_TRUE(r.ar);
  EXPECT_DOUBLE_EQ(*r.ar, 1.0);
  ASSERT_EQ(r.samples.size(), 4u);
  for (const SampleErrors& s : r.samples) {
    EXPECT_EQ(s.gt_index, 0);
    EXPECT_NEAR(s.te_mm, 0.0, 1e-9);
    EXPECT_NEAR(s.errors.at("add"), 0.0, 1e-9);
    for (double v : s.vsd) EXPECT_EQ(v, 0.0);
  }
}

TEST(ScoringTest, KnownPerturbationsScoreAsPredicted) {
  EvalOptions o;
  o.metrics = {"5cm5deg", "3cm3deg", "add", "mssd"};
  // 40 mm and 4 degrees: within 5cm5deg, outside 3cm3deg on both counts.
  EvalReport r = EvaluatePoses(Dataset(), kSplit, Perturbed(40, 4), o);
  EXPECT_EQ(Recall(r, "5cm5deg"), 1.0);
  EXPECT_EQ(Recall(r, "3cm3deg"), 0.0);
  // 20 mm and 4 degrees: the rotation alone fails 3cm3deg.
  r = EvaluatePoses(Dataset(), kSplit, Perturbed(20, 4), o);
  EXPECT_EQ(Recall(r, "5cm5deg"), 1.0);
  EXPECT_EQ(Recall(r, "3cm3deg"), 0.0);
  // 6 degrees fails 5cm5deg.
  r = EvaluatePoses(Dataset(), kSplit, Perturbed(0, 6), o);
  EXPECT_EQ(Recall(r, "5cm5deg"), 0.0);
  // A pure translation of t gives ADD = t and MSSD = t: correct iff t < 0.1 d (ADD) and, for MSSD,
  // for the thresholds th with t < th d.
  const double d_duck = ReadModelsInfo(Dataset() + "/models/models_info.json").at(3).diameter;
  const double d_glue = ReadModelsInfo(Dataset() + "/models/models_info.json").at(5).diameter;
  const double t = 0.12 * std::max(d_duck, d_glue);  // above 0.1 d for both, below 0.15 d for both
  ASSERT_LT(t, 0.15 * std::min(d_duck, d_glue));
  r = EvaluatePoses(Dataset(), kSplit, Perturbed(t, 0), o);
  EXPECT_EQ(Recall(r, "add"), 0.0);
  // MSSD thresholds 0.05 .. 0.5: t fails 0.05 and 0.1, passes the other 8 -> 0.8.
  EXPECT_NEAR(Recall(r, "mssd"), 0.8, 1e-12);
  r = EvaluatePoses(Dataset(), kSplit, Perturbed(0.09 * std::min(d_duck, d_glue), 0), o);
  EXPECT_EQ(Recall(r, "add"), 1.0);
}

TEST(ScoringTest, SymmetricObjectFlippedBySymmetry) {
  // The glue (obj 5) turned by an annotated half turn about y: ADD fails, ADD-S / ADD(-S) / MSSD pass.
  std::vector<PoseEstimate> results;
  for (PoseEstimate e : Perturbed(0, 0)) {
    if (e.obj_id != 5) continue;
    e.R = e.R * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
    results.push_back(e);
  }
  EvalOptions o;
  o.metrics = {"add", "adds", "add-s", "mssd", "5cm5deg"};
  const EvalReport r = EvaluatePoses(SymmetricGlueDataset(), kSplit, results, o);
  for (const MetricScore& m : r.metrics) {
    const double glue = m.recall_per_object.at(5);
    if (m.name == "add" || m.name == "5cm5deg") EXPECT_EQ(glue, 0.0) << m.name;
    else EXPECT_EQ(glue, 1.0) << m.name;
    EXPECT_EQ(m.recall_per_object.at(3), 0.0) << m.name;  // no estimate for the duck: misses
  }
}

TEST(ScoringTest, MatchingRules) {
  EvalOptions o;
  o.metrics = {"5cm5deg"};
  std::vector<PoseEstimate> gt = Perturbed(0, 0);
  // Empty results: recall 0, no crash.
  EvalReport r = EvaluatePoses(Dataset(), kSplit, {}, o);
  EXPECT_EQ(Recall(r, "5cm5deg"), 0.0);
  EXPECT_EQ(r.num_targets, 4u);
  // The order of the estimates does not matter.
  std::vector<PoseEstimate> shuffled = Perturbed(30, 2);
  const double before = Recall(EvaluatePoses(Dataset(), kSplit, shuffled, o), "5cm5deg");
  std::mt19937 rng(1);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  EXPECT_EQ(Recall(EvaluatePoses(Dataset(), kSplit, shuffled, o), "5cm5deg"), before);
  // Only the inst_count (= 1) best-scored estimates of a target count: a right estimate with a lower
  // score than a wrong one is not used.
  std::vector<PoseEstimate> two = {gt[0], gt[0]};
  two[0].score = 0.4;                       // right, lower score
  two[1].score = 0.9;
  two[1].t += Eigen::Vector3d(100, 0, 0);   // wrong, higher score
  r = EvaluatePoses(Dataset(), kSplit, two, o);
  EXPECT_EQ(Recall(r, "5cm5deg"), 0.0);
  EXPECT_EQ(r.num_estimates, 1u);
  // With the right one scored higher it is the one used: 1 target of 4 found.
  two[0].score = 0.95;
  r = EvaluatePoses(Dataset(), kSplit, two, o);
  EXPECT_NEAR(Recall(r, "5cm5deg"), 0.25, 1e-12);
  // Estimates of images or objects without a target are ignored.
  PoseEstimate stray = gt[0];
  stray.obj_id = 9;
  stray.im_id = 999;
  r = EvaluatePoses(Dataset(), kSplit, {stray}, o);
  EXPECT_EQ(r.num_estimates, 0u);
  EXPECT_EQ(Recall(r, "5cm5deg"), 0.0);
  // Bad options are refused.
  o.metrics = {"iou"};
  EXPECT_NE(o.Check(), "");
  EXPECT_THROW(EvaluatePoses(Dataset(), kSplit, gt, o), Error);
}

TEST(ScoringTest, ReportsRenderTheTableThreeLayout) {
  const EvalReport r = EvaluatePoses(Dataset(), kSplit, Perturbed(40, 4));
  const std::string md = ReportMarkdown(r, true, {{3, "Duck"}, {5, "Glue"}});
  EXPECT_NE(md.find("| Metric (%) | Duck | Glue | Average |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 5cm5° | 100.00 | 100.00 | 100.00 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 3cm3° | 0.00 | 0.00 | 0.00 |"), std::string::npos) << md;
  const std::string json = ReportJson(r);
  EXPECT_NE(json.find("\"samples\""), std::string::npos);
  EXPECT_NE(json.find("\"te_axis_mm\""), std::string::npos);
  EXPECT_NE(json.find("\"AR\""), std::string::npos);
}

}  // namespace

namespace {

// A box [-h, h]^3 as 12 triangles (outward, counter-clockwise).
TriangleMesh BoxMesh(float h) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.faces.emplace_back(q[0], q[1], q[2]);
    m.faces.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

// The depth Z of the nearest box face along the ray through image point (x, y) (slab method), 0 if none.
double AnalyticBoxDepth(double h, const Pose& T_cam_obj, const PinholeIntrinsics& K, double x, double y) {
  const Pose T_obj_cam = T_cam_obj.inverse();
  const Eigen::Vector3d o = T_obj_cam.translation();
  const Eigen::Vector3d d = T_obj_cam.linear() * Eigen::Vector3d((x - K.cx) / K.fx, (y - K.cy) / K.fy, 1.0);
  double t0 = 0, t1 = 1e9;
  for (int a = 0; a < 3; ++a) {
    const double ta = (-h - o[a]) / d[a], tb = (h - o[a]) / d[a];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  return t0 < t1 ? t0 : 0.0;  // the camera-frame z of d is 1: t is the depth
}

}  // namespace

// bop_toolkit's OpenGL renderers sample pixel (i, j) at (i + 0.5, j + 0.5); so must VSD's renderer. A
// tilted box: every pixel's depth equals the analytic depth through the pixel centre (not through (i, j),
// which differs by the face's slope times half a pixel), and VSD of the GT against that analytic test
// depth is exactly 0 (a half-pixel shift would move the silhouette and make it positive).
TEST(BopDepthRendererTest, SamplesPixelCentresAsOpenGlDoes) {
  const double h = 30.0;
  RenderScene scene(/*high_quality_bvh=*/false);
  const TriangleMesh box = BoxMesh(static_cast<float>(h));
  scene.AddInstance(scene.AddMesh(box), Pose::Identity(), 0);
  scene.Commit();
  const PinholeIntrinsics K{160, 120, 200, 210, 79.3, 61.7};
  const Pose T_gt = MakePose(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix(),
                             {4.1, -2.7, 300.0});
  const ModelDepthRenderer render = BopDepthRenderer(scene, ComputeAabb(box.vertices));
  const DepthImage depth = render(T_gt, K);
  DepthImage analytic(K.width, K.height);
  int hits = 0, shifted_differs = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      analytic.at(u, v) = static_cast<float>(AnalyticBoxDepth(h, T_gt, K, u + 0.5, v + 0.5));
      const double at_integer = AnalyticBoxDepth(h, T_gt, K, u, v);
      if (analytic.at(u, v) > 0) ++hits;
      if (analytic.at(u, v) > 0 && depth.at(u, v) > 0) {
        EXPECT_NEAR(depth.at(u, v), analytic.at(u, v), 1e-3) << u << "," << v;
        shifted_differs += at_integer > 0 && std::abs(at_integer - analytic.at(u, v)) > 0.05;
      } else {
        EXPECT_EQ(depth.at(u, v) > 0, analytic.at(u, v) > 0) << u << "," << v;
      }
    }
  }
  EXPECT_GT(hits, 1500);
  EXPECT_GT(shifted_differs, hits / 2);  // the convention matters on a tilted face
  const std::vector<double> taus = {0.05 * 104, 0.5 * 104};
  for (double e : Vsd(T_gt, T_gt, analytic, K, 15.0, taus, render)) EXPECT_EQ(e, 0.0);
  // One pixel off (1.5 mm sideways at 300 mm, f = 200): VSD is positive, below 0.2.
  const Pose T_est = MakePose(T_gt.linear(), T_gt.translation() + Eigen::Vector3d(1.5, 0, 0));
  const std::vector<double> off = Vsd(T_est, T_gt, analytic, K, 15.0, taus, render);
  EXPECT_GT(off[0], 0.0);
  EXPECT_LT(off[0], 0.2);
}

// The same on an analytic sphere (Embree's sphere primitive: exact depth and silhouette): every pixel
// whose centre (i + 0.5, j + 0.5) sees the sphere has its analytic depth, every other pixel none, though
// the silhouettes through (i, j) and through the centres differ by dozens of pixels; VSD against the
// analytic test depth is 0.
TEST(BopDepthRendererTest, SphereSilhouetteAtPixelCentres) {
  const double r = 25.0;
  RenderScene scene(/*high_quality_bvh=*/false);
  scene.AddInstance(scene.AddSphere(r, {}), Pose::Identity(), 0);
  scene.Commit();
  Aabb box;
  box.min = Eigen::Vector3d::Constant(-r);
  box.max = Eigen::Vector3d::Constant(r);
  const PinholeIntrinsics K{160, 120, 200, 200, 80.2, 59.6};
  const Pose T_gt = MakePose(Eigen::Matrix3d::Identity(), {3.3, -1.7, 250.0});
  const ModelDepthRenderer render = BopDepthRenderer(scene, box);
  const DepthImage depth = render(T_gt, K);
  auto sphere_depth = [&](double x, double y) {
    const Eigen::Vector3d d((x - K.cx) / K.fx, (y - K.cy) / K.fy, 1.0), c = T_gt.translation();
    const double a = d.squaredNorm(), b = -2 * d.dot(c), cc = c.squaredNorm() - r * r, disc = b * b - 4 * a * cc;
    return disc < 0 ? 0.0 : (-b - std::sqrt(disc)) / (2 * a);  // t along d (z = 1): the depth
  };
  DepthImage analytic(K.width, K.height);
  int hits = 0, silhouette_moves = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      analytic.at(u, v) = static_cast<float>(sphere_depth(u + 0.5, v + 0.5));
      hits += analytic.at(u, v) > 0;
      silhouette_moves += (sphere_depth(u, v) > 0) != (analytic.at(u, v) > 0);
      ASSERT_EQ(depth.at(u, v) > 0, analytic.at(u, v) > 0) << u << "," << v;
      if (analytic.at(u, v) > 0) {
        EXPECT_NEAR(depth.at(u, v), analytic.at(u, v), 1e-3);
      }
    }
  }
  EXPECT_GT(hits, 1000);
  EXPECT_GT(silhouette_moves, 20);
  for (double e : Vsd(T_gt, T_gt, analytic, K, 15.0, {2.5, 25.0}, render)) EXPECT_EQ(e, 0.0);
}

namespace {

// A stand-in estimator whose model takes 1 s to build: it records the calls' order and answers the
// GT-less identity pose at once.
class SlowModelEstimator : public PoseEstimator {
 public:
  std::string Name() const override { return "slow-model"; }
  void Prepare(int obj_id) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!prepared_.insert(obj_id).second) return;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1000);
    while (std::chrono::steady_clock::now() < until) {
    }
  }
  EstimateOutput Estimate(const PointCloud&, int obj_id) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!prepared_.count(obj_id)) ++unprepared_estimates_;
    EstimateOutput out;
    out.poses.resize(1);
    out.poses[0].T_cam_obj = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 500});
    return out;
  }
  int unprepared_estimates() const { return unprepared_estimates_; }

 private:
  mutable std::mutex mutex_;
  mutable std::set<int> prepared_;
  mutable int unprepared_estimates_ = 0;
};

}  // namespace

// BOP's `time` is the per-image run time with the models ready: EstimateSplit builds every target
// object's model before the first image and reports the build apart, so no image carries it.
TEST(EstimateSplitTest, TimeColumnExcludesModelBuilding) {
  const SlowModelEstimator estimator;
  EstimateSplitOptions o;
  o.threads = 1;
  ModelBuildTimes built;
  const std::vector<PoseEstimate> results = EstimateSplit(Dataset(), kSplit, estimator, o, nullptr, &built);
  EXPECT_EQ(estimator.unprepared_estimates(), 0);
  ASSERT_EQ(built.seconds.size(), 2u);  // duck and glue
  for (const auto& kv : built.seconds) EXPECT_GE(kv.second, 1.0);
  ASSERT_FALSE(results.empty());
  for (const PoseEstimate& e : results) EXPECT_LT(e.time, 1.0) << e.scene_id << "/" << e.im_id;
}

TEST(EstimateSplitTest, ReportsProgressPerTargetAndNamesAWrongSplit) {
  const SlowModelEstimator estimator;
  EstimateSplitOptions o;
  o.threads = 2;
  std::vector<size_t> done;
  size_t total = 0;
  o.progress = [&](size_t d, size_t t) {
    done.push_back(d);
    total = t;
  };
  std::vector<TargetRun> runs;
  EstimateSplit(Dataset(), kSplit, estimator, o, &runs);
  ASSERT_EQ(total, runs.size());
  ASSERT_EQ(done.size(), runs.size());
  for (size_t k = 0; k < done.size(); ++k) EXPECT_EQ(done[k], k + 1);  // one call per target, in order
  // A split the dataset does not have: the error names it and the splits there are (not a missing
  // targets file).
  try {
    EstimateSplit(Dataset(), "test_hand_200", estimator, EstimateSplitOptions());
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("split 'test_hand_200'"), std::string::npos) << what;
    EXPECT_NE(what.find("dlppf names it " + kSplit + " now"), std::string::npos) << what;
  }
}

}  // namespace dlppf
