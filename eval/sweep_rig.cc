#include "eval/sweep_rig.h"

#include <chrono>
#include <cmath>

#include "src/core/error.h"
#include "src/detect/ooidh.h"
#include "src/rig/recording_dataset.h"

namespace dlppf {

namespace {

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

}  // namespace

RigCalibration LoadSweepCalibration(const SweepConfig& config, const RigLayout& layout) {
  if (config.calibration == "nominal") return NominalCalibration(layout);
  return RigCalibration::Load(config.calibration, RigCalibration::kAll);
}

bool Applies(const SweepConfiguration& c, const SampleKey& k, bool quick) {
  const int reps = quick ? c.quick_repeats : c.repeats;
  const int stride = quick ? c.quick_step_stride : c.step_stride;
  return k.rep < reps && k.step % stride == 0;
}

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

}  // namespace dlppf
