#include "src/rig/collect.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>

#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {

namespace fs = std::filesystem;

Pose ProtocolHandView(const Eigen::Vector3d& axis_point, const Eigen::Vector3d& top_point, double distance_mm,
                      double far_view_tilt_deg, double close_distance_mm) {
  if (distance_mm > close_distance_mm) {
    const double t = far_view_tilt_deg * M_PI / 180.0;
    const Eigen::Vector3d view(-std::sin(t), 0.0, std::cos(t));  // from the target towards the robot, up
    return LookAt(axis_point + distance_mm * view, axis_point, {1, 0, 0});
  }
  return LookAt(top_point + Eigen::Vector3d(0, 0, distance_mm), top_point, {1, 0, 0});
}

std::string CollectOptions::Check() const {
  const RecordingProtocol& p = protocol;
  if (p.objects.empty()) return "no objects";
  if (std::set<int>(p.objects.begin(), p.objects.end()).size() != p.objects.size()) return "an object is listed twice";
  if (p.steps < 1 || p.steps > 360) return "steps must be in [1, 360]";
  if (!(p.step_deg > 0 && p.step_deg * p.steps <= 360.0 + 1e-9)) return "step_deg must be > 0 with steps x step_deg <= 360";
  if (p.repeats < 1 || p.repeats > 1000) return "repeats must be in [1, 1000]";
  if (p.distances_mm.empty() && !p.top_view) return "nothing to capture: no distance and no top view";
  for (double d : p.distances_mm)
    if (!(d >= 100 && d <= 2000)) return "distances must be in [100, 2000] mm";
  if (std::set<double>(p.distances_mm.begin(), p.distances_mm.end()).size() != p.distances_mm.size())
    return "a distance is listed twice";
  if (!(p.far_view_tilt_deg >= 0 && p.far_view_tilt_deg < 80)) return "far_view_tilt_deg must be in [0, 80)";
  for (int obj : p.objects) {
    const auto it = object_height_mm.find(obj);
    if (it == object_height_mm.end()) return "no height for object " + std::to_string(obj) + " (its models_info entry)";
    if (!(it->second > 0 && it->second < 2000)) return "object " + std::to_string(obj) + "'s height must be in (0, 2000) mm";
  }
  if (!(depth_scale > 0 && depth_scale <= 10)) return "depth_scale must be in (0, 10] mm per unit";
  return "";
}

CollectSummary CollectRecording(const std::string& dir, const CollectOptions& options, const CollectRig& rig,
                                bool resume, const std::function<void(const CollectProgress&)>& progress) {
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "collect options", e);
  const RecordingProtocol& p = options.protocol;
  Require(rig.robot && rig.turntable && rig.place, "", "collect", "the rig needs a robot, a turntable and a placer");
  Require(!p.top_view || rig.top, "", "collect", "the top view needs a top camera");
  Require(p.distances_mm.empty() || rig.hand, "", "collect", "eye-in-hand views need a hand camera");
  const auto t0 = std::chrono::steady_clock::now();
  CollectSummary summary;

  // What an interrupted run of the same protocol left: its finished objects.
  std::vector<RecordedFrameInfo> infos;
  std::set<int> finished;
  const std::string captures = (fs::path(dir) / "captures.json").string();
  if (FileExists(captures)) {
    const std::shared_ptr<RecordedSession> old = RecordedSession::Open(dir);
    if (!resume) ThrowError(captures, "", "a recording is already here: --resume continues it, or choose another folder");
    if (!old->protocol()) ThrowError(captures, "protocol", "not a recording of dlppf collect: it cannot be resumed");
    if (!(*old->protocol() == p))
      ThrowError(captures, "protocol", "the recording was collected with another protocol (objects, steps, repeats, "
                                       "distances or views differ): it cannot be resumed with these options");
    if (old->protocol()->complete) ThrowError(captures, "protocol.complete", "the recording is complete already");
    infos = old->frames();
    for (const RecordedFrameInfo& f : infos)
      if (f.obj_id) finished.insert(*f.obj_id);
    summary.resumed_frames = infos.size();
  } else {
    MakeDirectories(dir);
  }
  std::map<std::string, int> counters;
  for (const RecordedFrameInfo& f : infos) ++counters[f.camera];

  RecordingProtocol written = p;
  written.rig = rig.name;
  written.complete = false;
  const size_t per_object = static_cast<size_t>(p.steps) * p.repeats * ((p.top_view ? 1 : 0) + p.distances_mm.size());
  CollectProgress prog{infos.size(), per_object * p.objects.size(), 0};
  if (progress) progress(prog);

  const Eigen::Vector3d disc = options.T_base_table.translation();
  const Eigen::Vector3d up = options.T_base_table.linear().col(2);
  for (int obj : p.objects) {
    if (finished.count(obj)) continue;
    prog.obj_id = obj;
    rig.place(obj);
    // The views aim at the disc's axis at the object's top (where it was meant to stand).
    const Eigen::Vector3d top = disc + options.object_height_mm.at(obj) * up;
    for (int step = 0; step < p.steps; ++step) {
      rig.turntable->RotateTo(step * p.step_deg * M_PI / 180.0);
      const double reading = rig.turntable->Angle();
      for (int rep = 0; rep < p.repeats; ++rep) {
        auto record = [&](Camera* cam, const std::string& name, std::optional<double> distance) {
          RecordedFrameInfo fi;
          fi.camera = name;
          fi.depth_scale = options.depth_scale;
          fi.turntable_angle_rad = reading;
          fi.obj_id = obj;
          fi.step = step;
          fi.repeat = rep;
          fi.distance_mm = distance;
          if (distance) fi.T_base_flange = rig.robot->CurrentPose();  // what the controller reports
          const RgbdFrame frame = cam->Capture();
          WriteRecordedFrameImages(dir, counters[name]++, frame, &fi);
          infos.push_back(std::move(fi));
          ++prog.done;
          if (progress) progress(prog);
        };
        if (p.top_view) record(rig.top, "top", std::nullopt);
        for (double d : p.distances_mm) {
          const Pose T_base_cam = ProtocolHandView(top, top, d, p.far_view_tilt_deg, p.close_distance_mm);
          rig.robot->MoveTo(T_base_cam * options.T_flange_cam_hand.inverse());
          record(rig.hand, "hand", d);
        }
      }
    }
    summary.objects_collected.push_back(obj);
    WriteCapturesJson(dir, infos, written);
  }
  written.complete = true;
  WriteCapturesJson(dir, infos, written);
  summary.frames = infos.size();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace dlppf
