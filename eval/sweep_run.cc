// The sweep's runner: the simulated rig per worker thread, one sample through every configuration, the
// journal (append per sample, resume), the per-object GT calibration and the hand-off to the reports.

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "calibration/calibration.h"
#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "datasets/objects/catalogue.h"
#include "datasets/objects/object_set.h"
#include "datasets/visibility.h"
#include "eval/sweep_internal.h"
#include "src/core/error.h"
#include "src/core/pose_json.h"
#include "src/core/provenance.h"
#include "src/core/seed.h"
#include "src/core/file_io.h"
#include "src/core/mesh.h"
#include "src/detect/detector.h"
#include "src/detect/ooidh.h"
#include "src/pipeline/pipeline.h"
#include "src/rig/protocol_rig.h"
#include "src/rig/recording_dataset.h"
#include "src/sim/renderer.h"

namespace dlppf {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

Json BoxesJ(const std::vector<Detection2D>& boxes) {
  Json a = Json::array();
  for (const Detection2D& b : boxes) a.push_back({b.category_id, b.score, b.bbox[0], b.bbox[1], b.bbox[2], b.bbox[3]});
  return a;
}
std::vector<Detection2D> BoxesFromJ(const Json& a) {
  std::vector<Detection2D> out;
  for (const Json& e : a) {
    Detection2D b;
    b.category_id = e.at(0).get<int>();
    b.score = e.at(1).get<double>();
    for (int k = 0; k < 4; ++k) b.bbox[k] = e.at(2 + k).get<double>();
    out.push_back(b);
  }
  return out;
}

// A detection as the journal keeps it: class, score and box (no mask, no image ids, no time).
Detection2D BoxOf(const Detection2D& d) {
  Detection2D b;
  b.category_id = d.category_id;
  b.score = d.score;
  b.bbox = d.bbox;
  return b;
}

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The calibrated rig the sweep runs with: the layout's own ("nominal") or a `dlppf calibrate all` folder
// (all three parts: the GT chain needs the turntable).
RigCalibration LoadCalibration(const SweepConfig& config, const RigLayout& layout) {
  if (config.calibration == "nominal") return NominalCalibration(layout);
  return RigCalibration::Load(config.calibration, RigCalibration::kAll);
}

// The sample's index layout: objects x steps x repeats (the largest repeat count of any configuration).
struct SampleKey {
  int obj, step, rep;
};

bool Applies(const SweepConfiguration& c, const SampleKey& k, bool quick) {
  const int reps = quick ? c.quick_repeats : c.repeats;
  const int stride = quick ? c.quick_step_stride : c.step_stride;
  return k.rep < reps && k.step % stride == 0;
}

// One worker's rig: the protocol's rig (src/rig/protocol_rig.h) with the sweep's configurations, the
// calibration the pipeline plans with and the detector. Every draw takes its seed from the sample, so
// the work can be split any way.
class SweepRig {
 public:
  SweepRig(const SweepConfig& config, const RigCalibration& cal, const std::map<std::string, const PoseEstimator*>& estimators,
           const std::map<int, double>& diameters)
      : config_(config), cal_(cal), estimators_(estimators), diameters_(diameters), rig_(RigOptions(config)) {}

  static ProtocolRigOptions RigOptions(const SweepConfig& config) {
    ProtocolRigOptions o;
    o.rig.noise.robot_translation_sigma_mm = config.robot_translation_sigma_mm;
    o.rig.noise.robot_rotation_sigma_deg = config.robot_rotation_sigma_deg;
    o.rig.noise.turntable_offset_deg = config.turntable_offset_deg;
    o.rig.noise.turntable_sigma_deg = config.turntable_sigma_deg;
    o.rig.hand_mode = config.hand_mode;
    o.rig.sgbm_hand = config.hand_stereo == HandStereo::kSgbm;
    o.rig.seed = config.seed;
    o.rig.object_set = config.object_set;
    o.occluders = config.occluders;
    o.placement_sigma_mm = config.placement_sigma_mm;
    o.placement_sigma_deg = config.placement_sigma_deg;
    o.step_deg = config.step_deg;
    o.far_view_tilt_deg = config.far_view_tilt_deg;
    return o;
  }

  void LoadDetector(const std::string& model_dir) {
    if (!detector_) detector_ = LoadCompactDetector(model_dir);
  }

  // The protocol's far view (Fig. 19a-b) at `distance_mm` from the target's nominal highest point, and
  // the view straight above it (the GT calibration's close views): the flange commanded through the
  // calibrated hand-eye.
  Pose FarViewFlange(int obj, double distance_mm) const { return rig_.FarView(obj, distance_mm) * cal_.T_flange_cam_hand.inverse(); }
  Pose CloseViewFlange(int obj, double distance_mm) const {
    return rig_.CloseView(obj, distance_mm) * cal_.T_flange_cam_hand.inverse();
  }

  // One sample through `configs`; `seconds` gets the wall time of each configuration (for the ETA).
  SweepSample Process(size_t index, const SampleKey& k, const std::vector<const SweepConfiguration*>& configs,
                      const std::map<std::string, std::vector<Detection2D>>& detection_files, int im_id,
                      std::map<std::string, double>* seconds);

  // The top view of sample k (its seeds), with the placed objects' GT boxes, poses and GT info.
  RgbdFrame CaptureTop(const SampleKey& k, std::vector<Detection2D>* gt_boxes, std::vector<GtInstance>* gts = nullptr,
                       std::vector<GtInfo>* infos = nullptr);
  // The eye-in-hand views of the per-object GT calibration (rep 0 of every step, far and close).
  std::vector<PlacementView> PlacementViews(int obj);
  RgbImage RenderView(const SweepSample& s, const SweepConfiguration& c, PinholeIntrinsics* K, Pose* T_base_cam);
  const std::vector<SimWorld::PlacedObject>& placed() const { return rig_.placed(); }
  // The target's true placement on the disc (T_table_obj) in its scene.
  Pose TruePlacement(int obj) { return rig_.SetSample(obj, 0).at(0).T_placement; }
  SimWorld& world() { return rig_.world(); }

 private:
  SweepResult RunConfiguration(const SweepConfiguration& c, const SampleKey& k, const RgbdFrame* top, SweepSample* s);

  const SweepConfig& config_;
  RigCalibration cal_;
  std::map<std::string, const PoseEstimator*> estimators_;
  std::map<int, double> diameters_;
  ProtocolRig rig_;
  std::unique_ptr<Detector2D> detector_;
};

RgbdFrame SweepRig::CaptureTop(const SampleKey& k, std::vector<Detection2D>* gt_boxes, std::vector<GtInstance>* gts,
                                std::vector<GtInfo>* infos) {
  rig_.SetSample(k.obj, k.step);
  RgbdFrame top = rig_.CaptureTop(k.rep);
  // The GT boxes: each placed object's visible mask in the colour image (as calc_gt_info.py).
  for (const PlacedGt& g : PlacedObjectsGt(rig_.world(), top, rig_.top().CurrentPose(), 15.0, 1)) {
    Detection2D b;
    b.category_id = g.obj_id;
    if (g.info.px_count_visib > 0) {
      b.score = 1.0;
      b.bbox = {double(g.info.bbox_visib[0]), double(g.info.bbox_visib[1]), double(g.info.bbox_visib[2]), double(g.info.bbox_visib[3])};
    } else {
      b.score = 0.0;  // not visible: no GT box
    }
    if (gt_boxes) gt_boxes->push_back(b);
    if (gts) gts->push_back(GtInstance::FromPose(g.obj_id, g.T_cam_obj));
    if (infos) infos->push_back(g.info);
  }
  return top;
}

SweepSample SweepRig::Process(size_t index, const SampleKey& k, const std::vector<const SweepConfiguration*>& configs,
                              const std::map<std::string, std::vector<Detection2D>>& detection_files, int im_id,
                              std::map<std::string, double>* seconds) {
  const auto t_sample = std::chrono::steady_clock::now();
  rig_.SetSample(k.obj, k.step);
  SweepSample s;
  s.index = index;
  s.obj = k.obj;
  s.step = k.step;
  s.rep = k.rep;
  s.reading_rad = rig_.turntable().Angle();
  s.T_base_obj_true = rig_.world().T_base_obj(rig_.placed()[0]);
  bool need_top = false, need_detector = false;
  for (const SweepConfiguration* c : configs) {
    need_top |= c->locate != SweepLocate::kNone;
    need_detector |= c->locate == SweepLocate::kDetector;
  }
  RgbdFrame top;
  if (need_top) {
    top = CaptureTop(k, &s.gt_boxes);
    s.has_top = true;
    if (need_detector) {
      DetectOptions opt;
      opt.min_score = config_.detector_min_score;
      const auto t0 = std::chrono::steady_clock::now();
      const std::vector<Detection2D> dets = detector_->Detect(top.rgb, opt);
      s.detect_ms["compact"] = MsSince(t0);
      std::vector<Detection2D>& out = s.detections["compact"];
      for (const Detection2D& d : dets) out.push_back(BoxOf(d));
    }
    for (const auto& [file, dets] : detection_files) {
      std::vector<Detection2D>& out = s.detections[file];
      double ms = 0.0;
      for (const Detection2D& d : dets) {
        if (d.scene_id != k.obj || d.image_id != im_id) continue;
        out.push_back(BoxOf(d));
        if (d.time > 0) ms = 1000.0 * d.time;
      }
      s.detect_ms[file] = ms;
    }
  }
  // The top view's cost is shared by the configurations that locate the target.
  const double top_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_sample).count();
  size_t locating = 0;
  for (const SweepConfiguration* c : configs) locating += c->locate != SweepLocate::kNone;
  std::map<std::string, std::string> by_signature;
  for (const SweepConfiguration* c : configs) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string sig = c->Signature();
    const auto it = by_signature.find(sig);
    if (it != by_signature.end()) {
      s.results[c->name] = s.results[it->second];
    } else {
      s.results[c->name] = RunConfiguration(*c, k, need_top ? &top : nullptr, &s);
      by_signature[sig] = c->name;
    }
    (*seconds)[c->name] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() +
                          (c->locate != SweepLocate::kNone ? top_s / locating : 0.0);
  }
  return s;
}

SweepResult SweepRig::RunConfiguration(const SweepConfiguration& c, const SampleKey& k, const RgbdFrame* top, SweepSample* s) {
  SweepResult r;
  PipelineOptions po;
  if (c.auto_distance)
    po.active_distance = AutoDistanceOptions(config_);
  else
    po.move.working_distance_mm = c.distance_mm;
  po.remove_outside = c.crop == SweepCrop::kSize;
  po.remove_support_planes = c.crop == SweepCrop::kPlanes;
  // The pipeline's cameras are this rig's; captures are seeded here before each step that takes one.
  HybridPipeline pipeline(&rig_.robot(), &rig_.top(), &rig_.hand(), estimators_.at(c.estimator), diameters_, cal_, po);
  StepTiming timing;
  TargetLocation loc;
  if (c.locate != SweepLocate::kNone) {
    std::vector<Detection2D> dets;
    if (c.locate == SweepLocate::kOracle) {
      if (s->gt_boxes.at(0).score > 0) dets.push_back(s->gt_boxes.at(0));
    } else {
      const std::string source = c.locate == SweepLocate::kDetector ? "compact" : c.detections_file;
      r.detect_ms = s->detect_ms[source];
      dets = s->detections[source];
    }
    // OoIDH with the target's class: its best-scored instance is the query.
    const OoidhResult list = BuildQueryList(dets, {k.obj});
    if (list.queries.empty()) {
      r.error = "locate: the target's class was not detected";
      return r;
    }
    const PoseQuery& q = list.queries.front();
    loc = pipeline.LocateIn(*top, BoxQuery{q.u, q.v, std::hypot(q.bbox[2], q.bbox[3])}, &timing);
    r.mapping_ms = timing.mapping_ms;
    if (!loc.ok) {
      r.error = "locate: " + loc.error;
      return r;
    }
    r.A_base = cal_.T_base_cam_top * loc.A_cam;
  }
  r.located = true;
  Pose T_base_flange;
  if (c.view == SweepView::kFar) {
    T_base_flange = FarViewFlange(k.obj, c.distance_mm);
  } else {
    const MovePlan plan = pipeline.PlanMove(loc, k.obj);
    if (!plan.ok) {
      r.error = "move: " + plan.error;
      return r;
    }
    T_base_flange = plan.T_base_flange;
  }
  rig_.MoveHand(k.rep, ViewKey(c), T_base_flange);  // Estimate takes the capture
  r.T_base_flange = rig_.robot().CurrentPose();
  const QueryOutcome q = pipeline.Estimate(k.obj, r.A_base);
  r.capture_ms = q.timing.capture_hand_ms;
  r.removal_ms = q.timing.removal_ms;
  r.ppf_ms = q.timing.ppf_ms;
  r.cloud_points = q.cloud_points;
  r.kept_points = q.kept_points;
  r.total_ms = r.detect_ms + r.mapping_ms + r.removal_ms + r.ppf_ms;
  if (!q.estimated) {
    r.error = q.error;
    return r;
  }
  r.estimated = true;
  r.T_base_obj = q.T_base_obj;
  r.T_cam_obj = q.T_cam_obj;
  r.score = q.score;
  return r;
}

std::vector<PlacementView> SweepRig::PlacementViews(int obj) {
  std::vector<PlacementView> views;
  for (int step = 0; step < config_.steps; ++step) {
    rig_.SetSample(obj, step);
    int v = 0;
    for (const Pose& flange : {FarViewFlange(obj, 1000.0), FarViewFlange(obj, 850.0), CloseViewFlange(obj, 200.0)}) {
      const RgbdFrame frame = rig_.CaptureHand(0, 1000 + v++, flange);
      views.push_back(PlacementViewOnDisc(frame, rig_.robot().CurrentPose(), rig_.turntable().Angle(), cal_.T_flange_cam_hand,
                                          cal_.T_base_table, cal_.encoder_offset_rad, rig_.options().rig.layout.turntable_radius_mm));
    }
  }
  return views;
}

RgbImage SweepRig::RenderView(const SweepSample& s, const SweepConfiguration& c, PinholeIntrinsics* K, Pose* T_base_cam) {
  rig_.SetSample(s.obj, s.step);
  const SweepResult& r = s.results.at(c.name);
  const RgbdFrame f = rig_.CaptureHand(s.rep, ViewKey(c), r.T_base_flange);
  *K = f.K;
  *T_base_cam = r.T_base_flange * cal_.T_flange_cam_hand;
  return f.rgb;
}

// The journal: a header line, then one JSON line per finished sample, appended and synced.
class Journal {
 public:
  Journal(const std::string& path, const std::string& header_line, bool resume, std::map<size_t, SweepSample>* samples) {
    if (resume && FileExists(path)) {
      std::ifstream in(path, std::ios::binary);
      std::string line;
      std::streamoff good = 0;
      bool first = true;
      while (std::getline(in, line)) {
        const bool complete = !in.eof();  // a line without its newline was cut by a kill
        if (!complete) break;
        if (first) {
          Require(line == header_line, path, "header",
                  "the journal was written by another config or mode (config hash / quick differ); use a new --out or "
                  "drop --resume");
          first = false;
        } else {
          try {
            SweepSample s = SampleFromJson(Json::parse(line));
            (*samples)[s.index] = std::move(s);
          } catch (const std::exception& e) {
            ThrowError(path, "line " + std::to_string(samples->size() + 2), std::string("corrupt journal record: ") + e.what());
          }
        }
        good = in.tellg();
      }
      in.close();
      if (first) good = 0;
      fs::resize_file(path, static_cast<uintmax_t>(good));  // drop a half-written last line
      file_ = std::make_unique<AppendFile>(path, false);
      if (good == 0) file_->Append(header_line);
    } else {
      file_ = std::make_unique<AppendFile>(path, true);
      file_->Append(header_line);
    }
  }
  // One whole line or nothing (AppendFile): a journal never holds a partial line.
  void Append(const std::string& line) { file_->Append(line); }

 private:
  std::unique_ptr<AppendFile> file_;
};

std::string JournalHeader(const SweepConfig& config, bool quick) {
  return Json({{"format", "dlppf-sweep-journal-1"}, {"config_hash", config.hash}, {"quick", quick}}).dump();
}
// A shard's journal also names its shard, the code's revision and the command the merge stamps.
std::string ShardHeader(const SweepConfig& config, const SweepOptions& o) {
  return Json({{"format", "dlppf-sweep-shard-1"},
               {"config_hash", config.hash},
               {"quick", o.quick},
               {"shard", {o.shard_index, o.shard_count}},
               {"revision", GitRevision()},
               {"config_path", config.path},
               {"command", o.command}})
      .dump();
}

}  // namespace

int SweepShardOf(int obj, int step, int rep, int shard_count) {
  // A hash of the sample's id, not its index: the expensive samples (the far views' whole-scene PPF, one
  // repeat in every few steps) fall at regular indices, which index modulo N would give to one shard.
  const uint64_t h = SeedOf(0x73686172ULL, {uint64_t(obj), uint64_t(step), uint64_t(rep)});
  return static_cast<int>(h % static_cast<uint64_t>(shard_count));
}

std::string ShardJournalPath(const std::string& out_dir, int shard_index, int shard_count) {
  return (fs::path(out_dir) / "shards" / ("shard_" + std::to_string(shard_index) + "_of_" + std::to_string(shard_count) + ".jsonl"))
      .string();
}

ActiveDistanceOptions AutoDistanceOptions(const SweepConfig& config) {
  const StereoDepthModel hand = D435Depth(config.hand_mode);
  ActiveDistanceOptions o;
  o.view = DepthViewOf(hand);
  return o;
}

uint64_t ViewKey(const SweepConfiguration& c) {
  uint64_t h = 0;
  const std::string distance = c.auto_distance ? std::string("auto") : std::to_string(std::lround(c.distance_mm * 10));
  const std::string s = ModeName(c.view) + ("|" + distance + "|") +
                        (c.view == SweepView::kFar ? std::string("-") : ModeName(c.locate) + ("|" + c.detections_file));
  for (unsigned char ch : s) h = MixSeed(h, ch);
  return h;
}

Json SampleToJson(const SweepSample& s) {
  Json j;
  j["sample"] = s.index;
  j["obj"] = s.obj;
  j["step"] = s.step;
  j["rep"] = s.rep;
  j["reading_rad"] = s.reading_rad;
  j["T_base_obj_true"] = PoseToJson(s.T_base_obj_true);
  if (s.has_top) {
    j["gt_boxes"] = BoxesJ(s.gt_boxes);
    Json d = Json::object();
    for (const auto& [name, boxes] : s.detections) d[name] = BoxesJ(boxes);
    j["detections"] = d;
    j["detect_ms"] = s.detect_ms;
  }
  Json rs = Json::object();
  for (const auto& [name, r] : s.results) {
    Json x = {{"located", r.located}, {"estimated", r.estimated}, {"error", r.error}};
    if (r.located) {
      x["T_base_flange"] = PoseToJson(r.T_base_flange);
      x["A_base"] = {r.A_base.x(), r.A_base.y(), r.A_base.z()};
      x["cloud_points"] = r.cloud_points;
      x["kept_points"] = r.kept_points;
    }
    if (r.estimated) {
      x["T_base_obj"] = PoseToJson(r.T_base_obj);
      x["T_cam_obj"] = PoseToJson(r.T_cam_obj);
      x["score"] = r.score;
    }
    x["ms"] = {r.detect_ms, r.mapping_ms, r.capture_ms, r.removal_ms, r.ppf_ms, r.total_ms};
    rs[name] = x;
  }
  j["results"] = rs;
  return j;
}

SweepSample SampleFromJson(const Json& j) {
  SweepSample s;
  s.index = j.at("sample").get<size_t>();
  s.obj = j.at("obj").get<int>();
  s.step = j.at("step").get<int>();
  s.rep = j.at("rep").get<int>();
  s.reading_rad = j.at("reading_rad").get<double>();
  s.T_base_obj_true = PoseFromJson(j.at("T_base_obj_true"), "journal", "T_base_obj_true");
  if (j.contains("gt_boxes")) {
    s.has_top = true;
    s.gt_boxes = BoxesFromJ(j.at("gt_boxes"));
    for (auto it = j.at("detections").begin(); it != j.at("detections").end(); ++it) s.detections[it.key()] = BoxesFromJ(*it);
    s.detect_ms = j.at("detect_ms").get<std::map<std::string, double>>();
  }
  for (auto it = j.at("results").begin(); it != j.at("results").end(); ++it) {
    const Json& x = *it;
    SweepResult r;
    r.located = x.at("located").get<bool>();
    r.estimated = x.at("estimated").get<bool>();
    r.error = x.at("error").get<std::string>();
    if (r.located) {
      r.T_base_flange = PoseFromJson(x.at("T_base_flange"), "journal", "T_base_flange");
      r.A_base = Eigen::Vector3d(x.at("A_base").at(0).get<double>(), x.at("A_base").at(1).get<double>(), x.at("A_base").at(2).get<double>());
      r.cloud_points = x.at("cloud_points").get<size_t>();
      r.kept_points = x.at("kept_points").get<size_t>();
    }
    if (r.estimated) {
      r.T_base_obj = PoseFromJson(x.at("T_base_obj"), "journal", "T_base_obj");
      r.T_cam_obj = PoseFromJson(x.at("T_cam_obj"), "journal", "T_cam_obj");
      r.score = x.at("score").get<double>();
    }
    const Json& ms = x.at("ms");
    r.detect_ms = ms.at(0).get<double>();
    r.mapping_ms = ms.at(1).get<double>();
    r.capture_ms = ms.at(2).get<double>();
    r.removal_ms = ms.at(3).get<double>();
    r.ppf_ms = ms.at(4).get<double>();
    r.total_ms = ms.at(5).get<double>();
    s.results[it.key()] = r;
  }
  return s;
}

namespace {

// The configurations a run takes (a detections configuration without its file is skipped, with a note)
// and what they need: detections files, the detector, the estimators.
struct ActiveConfigurations {
  std::vector<const SweepConfiguration*> active;
  std::map<std::string, std::vector<Detection2D>> detection_files;
  bool need_detector = false;
  std::set<std::string> methods;
};

ActiveConfigurations SelectConfigurations(const SweepConfig& config, const SweepOptions& options,
                                          std::vector<std::string>* skipped) {
  ActiveConfigurations a;
  for (const SweepConfiguration& c : config.configurations) {
    if (options.quick && !c.in_quick) {
      skipped->push_back(c.name + ": full protocol only (\"quick\": false)");
      continue;
    }
    if (c.locate == SweepLocate::kDetections) {
      if (!FileExists(c.detections_file)) {
        skipped->push_back(c.name + ": no detections file " + c.detections_file);
        continue;
      }
      if (!a.detection_files.count(c.detections_file)) a.detection_files[c.detections_file] = ReadDetections(c.detections_file);
    }
    a.need_detector |= c.locate == SweepLocate::kDetector;
    a.methods.insert(c.estimator);
    a.active.push_back(&c);
  }
  Require(!a.active.empty(), config.path, "configurations", "nothing to run (every configuration was skipped)");
  if (a.need_detector) {
    Require(!config.detector_model.empty(), config.path, "detector.model",
            "configurations locate with the detector: give the compact model folder (--detector)");
    Require(FileExists((fs::path(config.detector_model) / "compact.onnx").string()), config.detector_model,
            "detector.model", "no compact.onnx (train it with `bash tools/detector.sh`)");
  }
  return a;
}

// The objects' models (the catalogue, as BOP models/) and an estimator of each method over them.
struct SweepModels {
  std::string dir;
  std::map<std::string, std::unique_ptr<PoseEstimator>> store;
  std::map<std::string, const PoseEstimator*> estimators;
  std::map<int, double> diameters;
};

SweepModels PrepareModels(const SweepConfig& config, const SweepOptions& options, const std::set<std::string>& methods) {
  SweepModels m;
  m.dir = (fs::path(options.out_dir) / "models").string();
  if (!FileExists((fs::path(m.dir) / "models_info.json").string()))
    ObjectSet::Get(config.object_set).Export(options.out_dir, CatalogueOptions(), config.objects);
  for (const std::string& method : methods) {
    m.store[method] = MakePoseEstimator(method, m.dir);
    m.estimators[method] = m.store[method].get();
  }
  m.diameters = DiametersFromModelsInfo((fs::path(m.dir) / "models_info.json").string());
  return m;
}

// The samples (object, step, repeat) that at least one active configuration takes, in a fixed order.
std::vector<SampleKey> SweepSampleKeys(const SweepConfig& config, const std::vector<const SweepConfiguration*>& active,
                                       bool quick) {
  const int P = config.MaxRepeats(quick);
  std::vector<SampleKey> keys;
  for (int obj : config.objects)
    for (int step = 0; step < config.steps; ++step)
      for (int rep = 0; rep < P; ++rep) {
        const SampleKey k{obj, step, rep};
        bool any = false;
        for (const SweepConfiguration* c : active) any |= Applies(*c, k, quick);
        if (any) keys.push_back(k);
      }
  return keys;
}

// Runs the samples of `pending` on `threads` rigs, each journalled as it completes (progress per
// configuration, stop_after); returns the number journalled in this run.
struct SweepRunState {
  const SweepConfig* config;
  const SweepOptions* options;
  const RigCalibration* cal;
  const ActiveConfigurations* configs;
  const SweepModels* models;
  const std::vector<SampleKey>* keys;
  std::chrono::steady_clock::time_point t_start;
};

void RunPendingSamples(const SweepRunState& st, const std::vector<size_t>& pending, Journal* journal,
                       std::map<size_t, SweepSample>* done, const std::function<void(const SweepProgress&)>& progress) {
  const SweepConfig& config = *st.config;
  const SweepOptions& options = *st.options;
  const std::vector<SampleKey>& keys = *st.keys;
  const std::vector<const SweepConfiguration*>& active = st.configs->active;
  const int P_full = config.MaxRepeats(false);
  // Progress per configuration.
  std::map<std::string, size_t> total_of, done_of;
  for (size_t i = 0; i < keys.size(); ++i)
    for (const SweepConfiguration* c : active)
      if (Applies(*c, keys[i], options.quick)) {
        ++total_of[c->name];
        if (done->count(i)) ++done_of[c->name];
      }
  std::map<std::string, double> seconds_of;  // measured this run, per configuration
  std::map<std::string, size_t> run_of;
  std::mutex mu;
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  size_t journalled = 0;
  std::exception_ptr failure;
  auto report = [&]() {
    if (!progress) return;
    SweepProgress p;
    p.samples_total = keys.size();
    p.samples_done = done->size();
    p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - st.t_start).count();
    // A configuration's ETA: its own mean time per sample (this run) x its samples left, over the
    // threads; the sweep's is the sum (the configurations share the threads).
    for (const SweepConfiguration* c : active) {
      SweepProgress::Row row{c->name, done_of[c->name], total_of[c->name], 0.0};
      if (run_of[c->name] > 0) row.eta_s = seconds_of[c->name] / run_of[c->name] * (row.total - row.done) / options.threads;
      p.eta_s += row.eta_s;
      p.rows.push_back(row);
    }
    progress(p);
  };
  report();
  auto worker = [&]() {
    try {
      SweepRig rig(config, *st.cal, st.models->estimators, st.models->diameters);
      if (st.configs->need_detector) rig.LoadDetector(config.detector_model);
      while (!stop) {
        const size_t n = next++;
        if (n >= pending.size()) break;
        const size_t i = pending[n];
        std::vector<const SweepConfiguration*> cs;
        for (const SweepConfiguration* c : active)
          if (Applies(*c, keys[i], options.quick)) cs.push_back(c);
        std::map<std::string, double> sec;
        SweepSample s = rig.Process(i, keys[i], cs, st.configs->detection_files, keys[i].step * P_full + keys[i].rep, &sec);
        const std::string line = SampleToJson(s).dump();
        std::lock_guard<std::mutex> lock(mu);
        if (stop) break;
        journal->Append(line);
        for (const SweepConfiguration* c : cs) {
          ++done_of[c->name];
          ++run_of[c->name];
          seconds_of[c->name] += sec[c->name];
        }
        (*done)[i] = std::move(s);
        ++journalled;
        if (options.stop_after > 0 && journalled >= options.stop_after) stop = true;
        report();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!failure) failure = std::current_exception();
      stop = true;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < options.threads; ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

// The GT of each object: its placement calibrated from eye-in-hand views, cached per object in gt/ (with
// the config hash it belongs to), computed on `threads` rigs where missing.
std::map<int, SweepGt> CalibrateSweepGt(const SweepConfig& config, const SweepOptions& options, const RigCalibration& cal,
                                        const SweepModels& models) {
  const std::string gt_dir = (fs::path(options.out_dir) / "gt").string();
  MakeDirectories(gt_dir);
  std::map<int, SweepGt> gt;
  std::vector<int> missing;
  // A cached calibration is kept only for the same config and the same true placement: the rig's code
  // (its seeds) may have placed the object elsewhere since.
  SweepRig probe(config, cal, {}, {});
  for (int obj : config.objects) {
    const std::string path = (fs::path(gt_dir) / ("obj_" + std::to_string(obj) + ".json")).string();
    if (FileExists(path)) {
      try {
        const Json j = Json::parse(ReadFileToString(path));
        const Pose cached_true = PoseFromJson(j.at("T_table_obj_true"), path, "T_table_obj_true");
        const Pose now_true = probe.TruePlacement(obj);
        if (j.at("config_hash").get<std::string>() == config.hash &&
            (cached_true.matrix() - now_true.matrix()).cwiseAbs().maxCoeff() < 1e-6) {
          gt[obj] = {PoseFromJson(j.at("T_table_obj_calibrated"), path, "T_table_obj_calibrated"),
                     PoseFromJson(j.at("T_table_obj_true"), path, "T_table_obj_true"), j.at("rms_mm").get<double>()};
          continue;
        }
      } catch (const std::exception&) {
      }
    }
    missing.push_back(obj);
  }
  std::mutex mu;
  std::exception_ptr failure;
  std::atomic<size_t> next_obj{0};
  auto gt_worker = [&]() {
    try {
      SweepRig rig(config, cal, models.estimators, models.diameters);
      for (size_t n = next_obj++; n < missing.size(); n = next_obj++) {
        const int obj = missing[n];
        const std::vector<PlacementView> views = rig.PlacementViews(obj);
        const PointCloud model = SampleSurfaceUniform(rig.world().Model(obj).mesh, 20000, ProtocolSeed(config.seed, RigStream::kModelSample, obj));
        const Pose nominal = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0.5 * rig.world().object_set().Lookup(obj).size_mm.z()});
        const PlacementResult pl =
            CalibratePlacement(views, model, nominal, cal.T_flange_cam_hand, cal.T_base_table, cal.encoder_offset_rad);
        const SweepGt g{pl.T_table_obj, rig.placed()[0].T_placement, pl.stats.rms};
        const Json j = {{"config_hash", config.hash},
                        {"T_table_obj_calibrated", PoseToJson(g.T_table_obj_calibrated)},
                        {"T_table_obj_true", PoseToJson(g.T_table_obj_true)},
                        {"rms_mm", g.rms_mm},
                        {"views", views.size()}};
        WriteFileAtomic((fs::path(gt_dir) / ("obj_" + std::to_string(obj) + ".json")).string(), j.dump(1) + "\n");
        std::lock_guard<std::mutex> lock(mu);
        gt[obj] = g;
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!failure) failure = std::current_exception();
    }
  };
  std::vector<std::thread> gpool;
  for (int t = 0; t < std::min<int>(options.threads, static_cast<int>(missing.size())); ++t) gpool.emplace_back(gt_worker);
  for (std::thread& t : gpool) t.join();
  if (failure) std::rethrow_exception(failure);
  return gt;
}

// The failure overlays' views, re-rendered on a rig of their own from the samples' seeds: the report
// writer gets images, not the simulator.
void RenderFailureViews(const SweepConfig& config, const RigCalibration& cal, const SweepModels& models, SweepReportInput* in) {
  std::map<size_t, const SweepSample*> by_index;
  for (const SweepSample& s : in->samples) by_index[s.index] = &s;
  std::map<std::string, const SweepConfiguration*> by_name;
  for (const SweepConfiguration* c : in->active) by_name[c->name] = c;
  SweepRig rig(config, cal, models.estimators, models.diameters);
  for (const SweepViewKey& key : SweepFailureViews(*in)) {
    SweepFailureView& v = in->failure_views[key];
    v.rgb = rig.RenderView(*by_index.at(key.first), *by_name.at(key.second), &v.K, &v.T_base_cam);
  }
}
}  // namespace

SweepSummary RunSweep(const SweepConfig& config, const SweepOptions& options,
                      const std::function<void(const SweepProgress&)>& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  if (const std::string e = config.Check(); !e.empty()) ThrowError(config.path, "", e);
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "sweep options", e);
  SweepSummary summary;
  MakeDirectories(options.out_dir);
  const RigLayout layout;
  const RigCalibration cal = LoadCalibration(config, layout);
  const ActiveConfigurations configs = SelectConfigurations(config, options, &summary.skipped);
  const SweepModels models = PrepareModels(config, options, configs.methods);
  const std::vector<SampleKey> keys = SweepSampleKeys(config, configs.active, options.quick);
  summary.samples = keys.size();

  // The journal (this shard's, when sharded): what it holds is done; the rest of this run's samples pend.
  std::map<size_t, SweepSample> done;
  const bool sharded = options.shard_count > 0;
  const std::string header = sharded ? ShardHeader(config, options) : JournalHeader(config, options.quick);
  const std::string journal_path = sharded ? ShardJournalPath(options.out_dir, options.shard_index, options.shard_count)
                                           : (fs::path(options.out_dir) / "journal.jsonl").string();
  if (sharded) MakeDirectories(fs::path(journal_path).parent_path().string());
  Journal journal(journal_path, header, options.resume || sharded, &done);
  summary.resumed_samples = done.size();
  auto mine = [&](size_t i) {
    return !sharded || SweepShardOf(keys[i].obj, keys[i].step, keys[i].rep, options.shard_count) == options.shard_index;
  };
  for (const auto& [i, s] : done)
    Require(i < keys.size() && mine(i) && s.obj == keys[i].obj && s.step == keys[i].step && s.rep == keys[i].rep,
            journal_path, "sample " + std::to_string(i), "does not match the config's sample list");
  std::vector<size_t> pending;
  size_t owned = 0;
  for (size_t i = 0; i < keys.size(); ++i) {
    if (!mine(i)) continue;
    ++owned;
    if (!done.count(i)) pending.push_back(i);
  }
  Require(!options.require_complete || pending.empty(), journal_path, "samples",
          std::to_string(pending.size()) + " of " + std::to_string(owned) + " samples are missing (sample " +
              (pending.empty() ? std::string() : std::to_string(pending.front())) + " first): a shard is incomplete");
  RunPendingSamples({&config, &options, &cal, &configs, &models, &keys, t_start}, pending, &journal, &done, progress);
  if (done.size() < owned || sharded) {
    // A shard writes no reports: `dlppf sweep merge` does, once every shard is complete.
    summary.complete = done.size() == owned;
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return summary;
  }

  // Every sample is journalled: the reports come from the journal as read back, so an interrupted and
  // resumed sweep writes exactly what an uninterrupted one does.
  std::map<size_t, SweepSample> all;
  { Journal reread(journal_path, header, true, &all); }
  SweepReportInput in;
  in.config = &config;
  in.options = &options;
  in.active = configs.active;
  in.skipped = summary.skipped;
  for (auto& [i, s] : all) in.samples.push_back(std::move(s));
  in.gt = CalibrateSweepGt(config, options, cal, models);
  in.calibration = cal;
  in.models_dir = models.dir;
  RenderFailureViews(config, cal, models, &in);
  summary.files = WriteSweepReports(in);
  for (const SweepSample& s : in.samples) summary.results += s.results.size();
  summary.complete = true;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return summary;
}

size_t ExportSweepTopViews(const SweepConfig& config, bool quick, const std::string& out_dir) {
  if (const std::string e = config.Check(); !e.empty()) ThrowError(config.path, "", e);
  const RigLayout layout;
  const RigCalibration cal = LoadCalibration(config, layout);
  const int P = config.MaxRepeats(quick), P_full = config.MaxRepeats(false);
  const fs::path work = out_dir + ".partial";
  std::error_code ec;
  fs::remove_all(work, ec);
  MakeDirectories(work.string());
  ObjectSet::Get(config.object_set).Export(work.string(), CatalogueOptions(), config.objects);
  const BopPaths paths(work.string());
  SweepRig rig(config, cal, {}, {});
  size_t n = 0;
  PinholeIntrinsics K;
  for (int obj : config.objects) {
    SceneCameras cams;
    SceneGt gt;
    SceneGtInfo gt_info;
    for (int step = 0; step < config.steps; ++step)
      for (int rep = 0; rep < P; ++rep) {
        const SampleKey k{obj, step, rep};
        bool any = false;
        for (const SweepConfiguration& c : config.configurations)
          any |= (!quick || c.in_quick) && c.locate != SweepLocate::kNone && Applies(c, k, quick);
        if (!any) continue;
        const int im_id = step * P_full + rep;
        std::vector<GtInstance> g;
        std::vector<GtInfo> info;
        const RgbdFrame top = rig.CaptureTop(k, nullptr, &g, &info);
        WriteRgb(paths.RgbPath("test_top", obj, im_id), top.rgb);
        SceneCamera sc;
        sc.cam_K = top.K.K();
        sc.depth_scale = 1.0;
        const Pose T_cam_base = layout.T_base_cam_top.inverse();
        sc.cam_R_w2c = T_cam_base.linear();
        sc.cam_t_w2c = T_cam_base.translation();
        cams[im_id] = sc;
        gt[im_id] = g;
        gt_info[im_id] = info;
        K = top.K;
        ++n;
      }
    if (cams.empty()) continue;
    WriteSceneCameras(paths.SceneCameraJson("test_top", obj), cams);
    WriteSceneGt(paths.SceneGtJson("test_top", obj), gt);
    WriteSceneGtInfo(paths.SceneGtInfoJson("test_top", obj), gt_info);
  }
  Require(n > 0, config.path, "configurations", "no configuration locates the target: no top views to export");
  CameraInfo ci;
  ci.intrinsics = K;
  ci.depth_scale = 1.0;
  WriteCameraInfo(paths.SplitCameraJson("test_top"), ci);
  const fs::path old = out_dir + ".old";
  fs::remove_all(old, ec);
  if (fs::exists(out_dir)) fs::rename(out_dir, old);
  fs::rename(work, out_dir);
  fs::remove_all(old, ec);
  return n;
}

}  // namespace dlppf

namespace dlppf {

SweepSummary MergeSweepShards(const SweepConfig& config, const SweepOptions& options) {
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "sweep options", e);
  const fs::path dir = fs::path(options.out_dir) / "shards";
  Require(DirectoryExists(dir.string()), dir.string(), "", "no shards here (run `dlppf sweep ... --shard K/N` first)");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file() && entry.path().extension() == ".jsonl") files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());
  Require(!files.empty(), dir.string(), "", "no shard journals (*.jsonl)");
  // Every shard's header: one N, the config's hash and mode, one revision (this binary's), each k once.
  int n = -1;
  std::string revision, command;
  std::map<int, std::string> by_index;
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::string line;
    Require(static_cast<bool>(std::getline(in, line)), f, "header", "empty shard journal");
    Json h;
    try {
      h = Json::parse(line);
    } catch (const std::exception& e) {
      ThrowError(f, "header", std::string("not JSON: ") + e.what());
    }
    Require(h.value("format", "") == "dlppf-sweep-shard-1", f, "header.format", "expected dlppf-sweep-shard-1");
    Require(h.value("config_hash", "") == config.hash, f, "header.config_hash",
            "written for another config (hash " + h.value("config_hash", "") + ", this config's is " + config.hash + ")");
    Require(h.value("quick", !options.quick) == options.quick, f, "header.quick",
            std::string("written in ") + (options.quick ? "full" : "quick") + " mode");
    Require(h.contains("shard") && h["shard"].is_array() && h["shard"].size() == 2, f, "header.shard", "expected [k, n]");
    const int k = h["shard"][0].get<int>(), nn = h["shard"][1].get<int>();
    if (n < 0) {
      n = nn;
      revision = h.value("revision", "");
      command = h.value("command", "");
    }
    Require(nn == n, f, "header.shard", "a shard of " + std::to_string(nn) + ", the others are of " + std::to_string(n));
    Require(h.value("revision", "") == revision, f, "header.revision",
            "from revision " + h.value("revision", "") + ", the others from " + revision);
    const auto dup = by_index.find(k);
    if (dup != by_index.end())
      ThrowError(f, "header.shard", "shard " + std::to_string(k) + "/" + std::to_string(n) + " duplicated (also " + dup->second + ")");
    by_index[k] = f;
  }
  Require(revision == GitRevision(), files.front(), "header.revision",
          "the shards are from revision " + revision + ", this dlppf from " + GitRevision() + ": merge with the binary that ran them");
  for (int k = 0; k < n; ++k)
    Require(by_index.count(k), dir.string(), "shards", "shard " + std::to_string(k) + "/" + std::to_string(n) + " is missing");

  std::map<size_t, std::string> lines;
  for (const auto& [k, f] : by_index) {
    std::map<size_t, SweepSample> samples;
    {
      std::ifstream in(f, std::ios::binary);
      std::string first;
      std::getline(in, first);
      Journal j(f, first, true, &samples);
    }
    for (const auto& [i, s] : samples) {
      const int owner = SweepShardOf(s.obj, s.step, s.rep, n);
      Require(owner == k, f, "sample " + std::to_string(i), "belongs to shard " + std::to_string(owner));
      Require(!lines.count(i), f, "sample " + std::to_string(i), "duplicated across shards");
      lines[i] = SampleToJson(s).dump();
    }
  }
  // The merged journal (samples in order) is what a single run leaves; RunSweep then finds nothing to do
  // and writes the reports from it, exactly as after an uninterrupted run.
  std::string journal = JournalHeader(config, options.quick) + "\n";
  for (const auto& [i, line] : lines) journal += line + "\n";
  const std::string journal_path = (fs::path(options.out_dir) / "journal.jsonl").string();
  WriteFileAtomic(journal_path, journal);
  SweepOptions ro = options;
  ro.resume = true;
  ro.shard_count = 0;
  ro.command = command;
  ro.stop_after = 0;
  ro.require_complete = true;
  try {
    return RunSweep(config, ro);
  } catch (...) {
    std::error_code ec;
    fs::remove(journal_path, ec);  // nothing half-merged stays behind
    throw;
  }
}

}  // namespace dlppf
