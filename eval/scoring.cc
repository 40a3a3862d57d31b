#include "eval/scoring.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <limits>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "eval/metrics.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"
#include "src/sim/render_scene.h"
#include "src/sim/renderer.h"

namespace dlppf {
namespace fs = std::filesystem;

namespace {

const std::set<std::string> kMetricNames = {"5cm5deg", "3cm3deg", "add", "adds", "add-s", "vsd", "mssd", "mspd"};

bool Has(const EvalOptions& o, const std::string& m) {
  return std::find(o.metrics.begin(), o.metrics.end(), m) != o.metrics.end();
}

// Everything needed about one object: its models_info entry, evaluation points, symmetry set and, for
// VSD, a render scene of the full model.
struct ObjectData {
  ModelInfo info;
  std::unique_ptr<ModelPoints> pts;
  std::vector<Pose> syms;
  std::unique_ptr<RenderScene> scene;
  Aabb box;
};

struct PairErrors {
  double te = 0, re = 0;
  std::map<std::string, double> e;
  std::vector<double> vsd;
};

// One (scene, image, object) target with its estimates (best first) and valid GT instances.
struct Target {
  int scene_id, im_id, obj_id, inst_count;
  std::vector<size_t> ests;     // indices into the results, sorted by descending score
  std::vector<int> gts;         // gt indices in the image of every GT instance of the object
  std::vector<Pose> gt_poses;   // aligned with gts
  std::vector<bool> gt_valid;   // aligned with gts: the instances BOP scores (see EvaluatePoses)
  std::vector<double> gt_visib; // aligned with gts: visib_fract (1 without scene_gt_info)
  PinholeIntrinsics K;
  std::string depth_path;
  double depth_scale = 1.0;
  std::vector<std::vector<PairErrors>> errors;  // [est][gt]
};

// bop_toolkit's greedy matching of one target: estimates by descending score; each takes the unmatched
// GT whose every error component is below the thresholds and below the best found so far.
int GreedyMatches(const Target& t, const std::function<std::vector<double>(const PairErrors&)>& err,
                  const std::vector<double>& ths) {
  std::vector<bool> matched(t.gts.size(), false);
  int n = 0;
  for (size_t e = 0; e < t.ests.size(); ++e) {
    int best = -1;
    std::vector<double> best_err = ths;
    for (size_t g = 0; g < t.gts.size(); ++g) {
      if (matched[g] || !t.gt_valid[g]) continue;  // pose_matching.match_poses: valid GT only
      const std::vector<double> v = err(t.errors[e][g]);
      bool ok = true;
      for (size_t k = 0; k < v.size(); ++k) ok = ok && v[k] < best_err[k];
      if (ok) {
        best = static_cast<int>(g);
        best_err = v;
      }
    }
    if (best >= 0) {
      matched[best] = true;
      ++n;
    }
  }
  return n;
}

}  // namespace

ModelDepthRenderer BopDepthRenderer(const RenderScene& scene, const Aabb& box_obj) {
  return [&scene, box_obj](const Pose& T_cam_obj, const PinholeIntrinsics& K) {
    // OpenGL samples window coordinates at pixel centres i + 0.5; dlppf's ray caster shoots through
    // u = i, so the principal point is moved by half a pixel: ((i + 0.5) - cx) / fx = (i - (cx - 0.5)) / fx.
    PinholeIntrinsics K_gl = K;
    K_gl.cx -= 0.5;
    K_gl.cy -= 0.5;
    // The general inverse, not the isometry's: a real GT rotation is not exactly orthonormal, and the
    // OpenGL renderer applies the model-view matrix as given. With T_obj_cam = inv(T_cam_obj) the ray
    // through pixel (u, v) has camera-frame z = 1, so its hit distance is the depth Z.
    Pose T_obj_cam = Pose::Identity();
    T_obj_cam.matrix() = T_cam_obj.matrix().inverse();
    const auto window = ProjectedWindow(box_obj.min, box_obj.max, T_cam_obj, K_gl);
    return RenderInstanceDepth(scene, 0, K_gl, T_obj_cam, window, 1);
  };
}

std::string EvalOptions::Check() const {
  if (metrics.empty()) return "metrics: at least one metric is needed";
  for (const std::string& m : metrics) {
    if (!kMetricNames.count(m)) return "metrics: unknown metric '" + m + "' (expected 5cm5deg, 3cm3deg, add, adds, add-s, vsd, mssd, mspd)";
  }
  auto positive = [](const std::vector<double>& v) {
    return !v.empty() && std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x) && x > 0; });
  };
  if (!positive(vsd_taus) || !positive(vsd_thresholds) || !positive(mssd_thresholds) || !positive(mspd_thresholds))
    return "thresholds must be non-empty lists of positive numbers";
  if (!(vsd_delta_mm > 0) || !(add_threshold > 0)) return "vsd_delta_mm and add_threshold must be positive";
  if (!(min_visib_fract >= 0 && min_visib_fract <= 1)) return "min_visib_fract must be in [0, 1]";
  if (threads < 0) return "threads must be >= 0";
  return "";
}

namespace {

// The split's targets: the targets file (opt.targets_file, else the split's own), or every instance of
// every scene with at least min_visib_fract visible (the scenes read are kept in `scenes`).
std::vector<TestTarget> LoadTargets(const BopPaths& paths, const std::string& split, const EvalOptions& opt,
                                    std::map<int, SceneAnnotations>* scenes_out) {
  std::map<int, SceneAnnotations>& scenes = *scenes_out;
  std::vector<TestTarget> targets;
  const std::string targets_path = opt.targets_file.empty() ? paths.FindTestTargets(split) : opt.targets_file;
  if (!targets_path.empty()) {
    targets = ReadTestTargets(targets_path);
  } else {
    for (int scene_id : paths.ListScenes(split)) {
      scenes[scene_id] = ReadScene(paths, split, scene_id);
      const SceneAnnotations& s = scenes[scene_id];
      if (s.gt_info.empty()) ThrowError(paths.SceneGtInfoJson(split, scene_id), "", "file not found (needed to enumerate targets)");
      const std::vector<TestTarget> t = EnumerateTestTargets(scene_id, s.gt, s.gt_info, opt.min_visib_fract);
      targets.insert(targets.end(), t.begin(), t.end());
    }
  }
  return targets;
}

// Each target object's models_info entry, its evaluation model's points and symmetries, and (for VSD) its
// render scene.
std::map<int, ObjectData> LoadObjects(const BopPaths& paths, const std::vector<TestTarget>& targets, bool need_vsd) {
  const std::string eval_type = DirectoryExists(paths.ModelsDir("eval")) ? "eval" : "";
  const ModelsInfo models_info = ReadModelsInfo(paths.ModelsInfo());
  std::map<int, ObjectData> objects;
  for (const TestTarget& t : targets) {
    if (objects.count(t.obj_id)) continue;
    auto it = models_info.find(t.obj_id);
    if (it == models_info.end()) ThrowError(paths.ModelsInfo(), "[\"" + std::to_string(t.obj_id) + "\"]", "object of a target missing");
    ObjectData& o = objects[t.obj_id];
    o.info = it->second;
    const TriangleMesh eval_mesh = ReadPly(paths.ModelPly(t.obj_id, eval_type));
    std::vector<Eigen::Vector3d> pts;
    pts.reserve(eval_mesh.vertices.size());
    for (const Eigen::Vector3f& v : eval_mesh.vertices) pts.push_back(v.cast<double>());
    o.pts = std::make_unique<ModelPoints>(std::move(pts));
    o.syms = GetSymmetryTransformations(o.info, 0.01);
    if (need_vsd) {
      // bop_toolkit's eval_calc_errors renders models_eval for VSD (model_type "eval"), as here.
      o.box = ComputeAabb(eval_mesh.vertices);
      o.scene = std::make_unique<RenderScene>(/*high_quality_bvh=*/false);
      o.scene->AddInstance(o.scene->AddMesh(eval_mesh), Pose::Identity(), 0);
      o.scene->Commit();
    }
  }
  return objects;
}

// The targets with their GT instances (the inst_count most visible valid, as BOP19), their estimates
// (best first, at most inst_count), intrinsics and depth files; counts into `report`.
std::vector<Target> BuildTargets(const BopPaths& paths, const std::string& split, const std::vector<TestTarget>& targets,
                                 const std::vector<PoseEstimate>& results, const EvalOptions& opt,
                                 std::map<int, SceneAnnotations>* scenes_in, EvalReport* report_out) {
  std::map<int, SceneAnnotations>& scenes = *scenes_in;
  EvalReport& report = *report_out;
  const bool need_vsd = Has(opt, "vsd");
  // Estimates per (scene, image, object), best first.
  std::map<std::tuple<int, int, int>, std::vector<size_t>> ests_of;
  for (size_t i = 0; i < results.size(); ++i) {
    ests_of[{results[i].scene_id, results[i].im_id, results[i].obj_id}].push_back(i);
  }
  for (auto& kv : ests_of) {
    std::stable_sort(kv.second.begin(), kv.second.end(),
                     [&](size_t a, size_t b) { return results[a].score > results[b].score; });
  }

  // Image size: from the split's camera file (or the dataset's camera.json), read once; else from each
  // target's depth image.
  std::optional<CameraInfo> split_camera;
  for (const std::string& cam_file : {paths.SplitCameraJson(split), paths.CameraJson()}) {
    if (FileExists(cam_file)) {
      split_camera = ReadCameraInfo(cam_file);
      break;
    }
  }

  std::vector<Target> jobs;
  for (const TestTarget& tt : targets) {
    if (!scenes.count(tt.scene_id)) scenes[tt.scene_id] = ReadScene(paths, split, tt.scene_id);
    const SceneAnnotations& s = scenes[tt.scene_id];
    const std::string where = paths.SceneGtJson(split, tt.scene_id);
    auto gt = s.gt.find(tt.im_id);
    if (gt == s.gt.end()) ThrowError(where, "[\"" + std::to_string(tt.im_id) + "\"]", "image of a target has no GT");
    Target t{tt.scene_id, tt.im_id, tt.obj_id, tt.inst_count, {}, {}, {}, {}, {}, {}, {}, 1.0, {}};
    for (size_t g = 0; g < gt->second.size(); ++g) {
      if (gt->second[g].obj_id != tt.obj_id) continue;
      t.gts.push_back(static_cast<int>(g));
      t.gt_poses.push_back(gt->second[g].T_cam_obj());
      t.gt_visib.push_back(s.gt_info.empty() ? 1.0 : s.gt_info.at(tt.im_id)[g].visib_fract);
    }
    // BOP19's eval_calc_scores (visib_gt_min = -1): the inst_count most visible instances of the object are
    // the valid GT (Python's stable sort by descending visib_fract); the others are neither targets nor
    // matchable. Errors are computed against all of them, as eval_calc_errors does.
    {
      std::vector<size_t> order(t.gts.size());
      for (size_t k = 0; k < order.size(); ++k) order[k] = k;
      std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return t.gt_visib[a] > t.gt_visib[b]; });
      t.gt_valid.assign(t.gts.size(), false);
      for (size_t k = 0; k < order.size() && static_cast<int>(k) < tt.inst_count; ++k) t.gt_valid[order[k]] = true;
    }
    auto e = ests_of.find({tt.scene_id, tt.im_id, tt.obj_id});
    if (e != ests_of.end()) {
      t.ests.assign(e->second.begin(), e->second.begin() + std::min<size_t>(e->second.size(), tt.inst_count));
    }
    const SceneCamera& cam = s.cameras.at(tt.im_id);
    int width = 0, height = 0;
    if (need_vsd || Has(opt, "mspd")) {
      t.depth_path = paths.FindDepthPath(split, tt.scene_id, tt.im_id);
      t.depth_scale = cam.depth_scale;
    }
    if (split_camera) {
      width = split_camera->intrinsics.width;
      height = split_camera->intrinsics.height;
    } else {
      const DepthImage d = ReadDepth(paths.FindDepthPath(split, tt.scene_id, tt.im_id), cam.depth_scale);
      width = d.width;
      height = d.height;
    }
    t.K = PinholeIntrinsics::FromK(cam.cam_K, width, height);
    report.num_targets += tt.inst_count;
    report.targets_per_object[tt.obj_id] += tt.inst_count;
    report.num_estimates += t.ests.size();
    jobs.push_back(std::move(t));
  }
  return jobs;
}

// The errors of every (estimate, GT instance) pair, in parallel over targets.
void ComputePairErrors(const std::map<int, ObjectData>& objects, const std::vector<PoseEstimate>& results,
                       const EvalOptions& opt, std::vector<Target>* jobs_io) {
  std::vector<Target>& jobs = *jobs_io;
  const bool need_vsd = Has(opt, "vsd");
  std::atomic<size_t> next{0};
  std::vector<std::string> failures;
  std::mutex failure_mutex;
  auto worker = [&]() {
    for (size_t j = next++; j < jobs.size(); j = next++) {
      Target& t = jobs[j];
      try {
        const ObjectData& o = objects.at(t.obj_id);
        DepthImage depth;
        if (need_vsd && !t.ests.empty() && !t.gts.empty()) depth = ReadDepth(t.depth_path, t.depth_scale);
        std::vector<double> taus;
        for (double tau : opt.vsd_taus) taus.push_back(tau * o.info.diameter);
        const ModelDepthRenderer render = BopDepthRenderer(*o.scene, o.box);
        t.errors.assign(t.ests.size(), std::vector<PairErrors>(t.gts.size()));
        // VSD: the GT side once per GT instance, one render per estimate.
        std::vector<VsdGt> vsd_gt;
        if (need_vsd && !t.ests.empty()) {
          for (const Pose& T_gt : t.gt_poses) vsd_gt.push_back(PrepareVsdGt(T_gt, depth, t.K, opt.vsd_delta_mm, render));
        }
        for (size_t e = 0; e < t.ests.size(); ++e) {
          const Pose T_est = results[t.ests[e]].T_cam_obj();
          const DepthImage depth_est = need_vsd && !t.gts.empty() ? render(T_est, t.K) : DepthImage();
          for (size_t g = 0; g < t.gts.size(); ++g) {
            const Pose& T_gt = t.gt_poses[g];
            PairErrors& pe = t.errors[e][g];
            pe.te = TranslationErrorMm(T_est.translation(), T_gt.translation());
            pe.re = RotationErrorDeg(T_est.linear(), T_gt.linear());
            if (Has(opt, "add")) pe.e["add"] = Add(T_est, T_gt, o.pts->pts());
            if (Has(opt, "adds")) pe.e["adds"] = Adds(T_est, T_gt, *o.pts);
            if (Has(opt, "add-s")) {
              const bool sym = !o.info.symmetries_discrete.empty() || !o.info.symmetries_continuous.empty();
              pe.e["add-s"] = pe.e.count(sym ? "adds" : "add") ? pe.e[sym ? "adds" : "add"] : AddOrAdds(T_est, T_gt, *o.pts, sym);
            }
            if (Has(opt, "mssd")) pe.e["mssd"] = Mssd(T_est, T_gt, o.pts->pts(), o.syms);
            if (Has(opt, "mspd")) pe.e["mspd"] = Mspd(T_est, T_gt, t.K, o.pts->pts(), o.syms);
            if (need_vsd) pe.vsd = VsdFromEstimate(vsd_gt[g], depth_est, t.K, opt.vsd_delta_mm, taus);
          }
        }
      } catch (const std::exception& ex) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        failures.push_back(ex.what());
      }
    }
  };
  const int n_threads = opt.threads > 0 ? opt.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int k = 0; k < n_threads; ++k) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  if (!failures.empty()) throw Error(failures.front());
}

// Matching and recall per metric and threshold (BOP19's greedy matching), and the AR of VSD, MSSD and MSPD.
void ScoreMetrics(const std::vector<Target>& jobs, const std::map<int, ObjectData>& objects, const EvalOptions& opt,
                  EvalReport* report_io) {
  EvalReport& report = *report_io;
  auto score = [&](const std::string& name, const std::vector<double>& shown_ths,
                   const std::vector<std::pair<std::function<std::vector<double>(const PairErrors&, const Target&)>,
                                               std::function<std::vector<double>(const Target&)>>>& combos) {
    MetricScore m;
    m.name = name;
    m.thresholds = shown_ths;
    std::map<int, double> per_obj_sum;
    for (const auto& [err, ths] : combos) {
      size_t matches = 0;
      std::map<int, size_t> per_obj;
      for (const Target& t : jobs) {
        const int n = GreedyMatches(t, [&](const PairErrors& p) { return err(p, t); }, ths(t));
        matches += n;
        per_obj[t.obj_id] += n;
      }
      m.recall_per_threshold.push_back(report.num_targets ? static_cast<double>(matches) / report.num_targets : 0.0);
      for (const auto& [obj, n_targets] : report.targets_per_object) {
        per_obj_sum[obj] += n_targets ? static_cast<double>(per_obj[obj]) / n_targets : 0.0;
      }
    }
    double sum = 0;
    for (double r : m.recall_per_threshold) sum += r;
    m.recall = combos.empty() ? 0.0 : sum / combos.size();
    for (const auto& [obj, s] : per_obj_sum) m.recall_per_object[obj] = s / combos.size();
    report.metrics.push_back(m);
  };
  using ErrFn = std::function<std::vector<double>(const PairErrors&, const Target&)>;
  using ThFn = std::function<std::vector<double>(const Target&)>;
  for (const std::string& name : opt.metrics) {
    if (name == "5cm5deg" || name == "3cm3deg") {
      const double n = name[0] - '0';
      score(name, {n}, {{[](const PairErrors& p, const Target&) { return std::vector<double>{p.te, p.re}; },
                         [n](const Target&) { return std::vector<double>{10.0 * n, n}; }}});
    } else if (name == "add" || name == "adds" || name == "add-s") {
      score(name, {opt.add_threshold},
            {{[name](const PairErrors& p, const Target&) { return std::vector<double>{p.e.at(name)}; },
              [&](const Target& t) { return std::vector<double>{opt.add_threshold * objects.at(t.obj_id).info.diameter}; }}});
    } else if (name == "mssd" || name == "mspd") {
      std::vector<std::pair<ErrFn, ThFn>> combos;
      for (double th : name == "mssd" ? opt.mssd_thresholds : opt.mspd_thresholds) {
        combos.push_back({[name](const PairErrors& p, const Target&) { return std::vector<double>{p.e.at(name)}; },
                          [&, th, name](const Target& t) {
                            return std::vector<double>{name == "mssd" ? th * objects.at(t.obj_id).info.diameter
                                                                      : th * t.K.width / 640.0};
                          }});
      }
      score(name, name == "mssd" ? opt.mssd_thresholds : opt.mspd_thresholds, combos);
    } else if (name == "vsd") {
      std::vector<std::pair<ErrFn, ThFn>> combos;
      for (size_t i = 0; i < opt.vsd_taus.size(); ++i) {
        for (double th : opt.vsd_thresholds) {
          combos.push_back({[i](const PairErrors& p, const Target&) { return std::vector<double>{p.vsd[i]}; },
                            [th](const Target&) { return std::vector<double>{th}; }});
        }
      }
      score(name, opt.vsd_thresholds, combos);
    }
  }
  if (Has(opt, "vsd") && Has(opt, "mssd") && Has(opt, "mspd")) {
    double sum = 0;
    for (const MetricScore& m : report.metrics)
      if (m.name == "vsd" || m.name == "mssd" || m.name == "mspd") sum += m.recall;
    report.ar = sum / 3.0;
  }
}

// Per-estimate errors against the closest (by te) valid GT instance; and every (estimate, GT) pair's
// errors as bop_toolkit's eval_calc_errors files hold them (with its shortcuts: ADD, ADI and MSSD are
// inf when the bounding spheres do not overlap, VSD 1 when their projections do not).
void CollectSampleErrors(const std::vector<Target>& jobs, const std::map<int, ObjectData>& objects,
                         const std::vector<PoseEstimate>& results, EvalReport* report_io) {
  EvalReport& report = *report_io;
  std::vector<int> est_id(results.size());  // position among its (scene, image, object) in file order
  {
    std::map<std::tuple<int, int, int>, int> seen;
    for (size_t i = 0; i < results.size(); ++i) est_id[i] = seen[{results[i].scene_id, results[i].im_id, results[i].obj_id}]++;
  }
  for (const Target& t : jobs) {
    const ObjectData& o = objects.at(t.obj_id);
    for (size_t e = 0; e < t.ests.size(); ++e) {
      const PoseEstimate& r = results[t.ests[e]];
      BopErrorRecord rec;
      rec.scene_id = t.scene_id;
      rec.im_id = t.im_id;
      rec.obj_id = t.obj_id;
      rec.est_id = est_id[t.ests[e]];
      rec.score = r.score;
      for (size_t g = 0; g < t.gts.size(); ++g) {
        const PairErrors& p = t.errors[e][g];
        const Eigen::Vector3d te = r.t, tg = t.gt_poses[g].translation();
        const bool spheres_overlap = (te - tg).norm() < o.info.diameter;
        const double inf = std::numeric_limits<double>::infinity();
        std::map<std::string, std::vector<double>>& out = rec.errors[t.gts[g]];
        out["re"] = {p.re};
        out["te"] = {p.te};
        out["rete"] = {p.re, p.te};
        if (p.e.count("add")) out["add"] = {spheres_overlap ? p.e.at("add") : inf};
        if (p.e.count("adds")) out["adi"] = {spheres_overlap ? p.e.at("adds") : inf};
        if (p.e.count("mssd")) out["mssd"] = {spheres_overlap ? p.e.at("mssd") : inf};
        if (p.e.count("mspd")) out["mspd"] = {p.e.at("mspd")};
        if (!p.vsd.empty()) {
          // misc.overlapping_sphere_projections.
          const double radius = 0.5 * o.info.diameter;
          const bool proj_overlap = te.z() != 0 && tg.z() != 0 &&
                                    (te.head<2>() / te.z() - tg.head<2>() / tg.z()).norm() < radius * (1.0 / te.z() + 1.0 / tg.z());
          out["vsd"] = proj_overlap ? p.vsd : std::vector<double>(p.vsd.size(), 1.0);
        }
        rec.gt_visib_fracts[t.gts[g]] = t.gt_visib[g];
      }
      report.bop_errors.push_back(std::move(rec));

      SampleErrors s;
      s.scene_id = t.scene_id;
      s.im_id = t.im_id;
      s.obj_id = t.obj_id;
      s.score = r.score;
      int best = -1;
      for (size_t g = 0; g < t.gts.size(); ++g)
        if (t.gt_valid[g] && (best < 0 || t.errors[e][g].te < t.errors[e][best].te)) best = static_cast<int>(g);
      if (best >= 0) {
        const PairErrors& p = t.errors[e][best];
        s.gt_index = t.gts[best];
        s.te_mm = p.te;
        s.re_deg = p.re;
        s.te_axis_mm = TranslationErrorPerAxisMm(r.T_cam_obj(), t.gt_poses[best]);
        s.re_axis_deg = RotationErrorPerAxisDeg(r.T_cam_obj(), t.gt_poses[best]);
        s.errors = p.e;
        s.vsd = p.vsd;
      }
      report.samples.push_back(s);
    }
  }
}

}  // namespace

EvalReport EvaluatePoses(const std::string& dataset_dir, const std::string& split,
                         const std::vector<PoseEstimate>& results, const EvalOptions& opt) {
  const std::string problem = opt.Check();
  if (!problem.empty()) ThrowError("", "EvalOptions", problem);
  const auto t0 = std::chrono::steady_clock::now();
  const BopPaths paths(dataset_dir);
  paths.RequireSplit(split);
  EvalReport report;
  report.dataset = dataset_dir;
  report.split = split;
  report.vsd_delta_mm = opt.vsd_delta_mm;
  report.vsd_taus = opt.vsd_taus;
  std::map<int, SceneAnnotations> scenes;
  const std::vector<TestTarget> targets = LoadTargets(paths, split, opt, &scenes);
  const std::map<int, ObjectData> objects = LoadObjects(paths, targets, Has(opt, "vsd"));
  std::vector<Target> jobs = BuildTargets(paths, split, targets, results, opt, &scenes, &report);
  ComputePairErrors(objects, results, opt, &jobs);
  ScoreMetrics(jobs, objects, opt, &report);
  CollectSampleErrors(jobs, objects, results, &report);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace dlppf
