#include "src/rig/recorded.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <utility>

#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "datasets/json_util.h"
#include "src/core/error.h"
#include "src/core/pose_json.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace ju = json_util;
using ju::Json;
namespace fs = std::filesystem;

std::shared_ptr<RecordedSession> RecordedSession::Open(const std::string& dir) {
  const std::string path = (fs::path(dir) / "captures.json").string();
  const Json j = ju::ParseFile(path);
  if (!j.is_object()) ThrowError(path, "", "expected a JSON object");
  const Json& fmt = ju::Member(j, "format", path, "");
  if (!fmt.is_string() || fmt.get<std::string>() != "dlppf-recording-1") {
    ThrowError(path, "format", "expected \"dlppf-recording-1\"");
  }
  const Json& frames = ju::Member(j, "frames", path, "");
  if (!frames.is_array()) ThrowError(path, "frames", "expected a list");
  auto session = std::make_shared<RecordedSession>();
  session->dir_ = dir;
  for (size_t i = 0; i < frames.size(); ++i) {
    const std::string f = "frames[" + std::to_string(i) + "]";
    const Json& e = frames[i];
    RecordedFrameInfo info;
    auto str = [&](const char* key) {
      const Json& v = ju::Member(e, key, path, f);
      if (!v.is_string() || v.get<std::string>().empty()) ThrowError(path, f + "." + key, "expected a non-empty string");
      return v.get<std::string>();
    };
    info.camera = str("camera");
    info.rgb = str("rgb");
    info.depth = str("depth");
    for (const std::string& rel : {info.rgb, info.depth}) {
      if (fs::path(rel).is_absolute() || rel.find("..") != std::string::npos) {
        ThrowError(path, f, "image paths must be relative to the recording folder, got '" + rel + "'");
      }
    }
    info.depth_scale = ju::Number(ju::Member(e, "depth_scale", path, f), path, f + ".depth_scale");
    Require(info.depth_scale > 0, path, f + ".depth_scale", "expected a positive number");
    const Eigen::Matrix3d K = ju::Matrix3RowMajor(ju::Member(e, "cam_K", path, f), path, f + ".cam_K");
    const int w = ju::Int(ju::Member(e, "width", path, f), path, f + ".width");
    const int h = ju::Int(ju::Member(e, "height", path, f), path, f + ".height");
    info.K = PinholeIntrinsics::FromK(K, w, h);
    const std::string problem = info.K.Check();
    if (!problem.empty()) ThrowError(path, f + ".cam_K", problem);
    if (e.contains("depth_cam_K") || e.contains("depth_width") || e.contains("depth_height")) {
      const Eigen::Matrix3d Kd = ju::Matrix3RowMajor(ju::Member(e, "depth_cam_K", path, f), path, f + ".depth_cam_K");
      const int dw = ju::Int(ju::Member(e, "depth_width", path, f), path, f + ".depth_width");
      const int dh = ju::Int(ju::Member(e, "depth_height", path, f), path, f + ".depth_height");
      info.K_depth = PinholeIntrinsics::FromK(Kd, dw, dh);
      const std::string bad = info.K_depth->Check();
      if (!bad.empty()) ThrowError(path, f + ".depth_cam_K", bad);
    }
    if (e.contains("T_base_flange")) {
      info.T_base_flange = PoseFromJson(e["T_base_flange"], path, f + ".T_base_flange");
    }
    if (e.contains("turntable_angle_deg")) {
      info.turntable_angle_rad = ju::Number(e["turntable_angle_deg"], path, f + ".turntable_angle_deg") * M_PI / 180.0;
    }
    if (e.contains("timestamp_s")) info.timestamp_s = ju::Number(e["timestamp_s"], path, f + ".timestamp_s");
    for (const auto& [key, field] : {std::pair<const char*, std::optional<int>*>{"obj_id", &info.obj_id},
                                     {"step", &info.step}, {"repeat", &info.repeat}}) {
      if (!e.contains(key)) continue;
      const int v = ju::Int(e[key], path, f + "." + key);
      Require(v >= 0, path, f + "." + key, "expected a non-negative integer");
      *field = v;
    }
    if (e.contains("distance_mm")) {
      info.distance_mm = ju::Number(e["distance_mm"], path, f + ".distance_mm");
      Require(*info.distance_mm > 0, path, f + ".distance_mm", "expected a positive number");
    }
    session->frames_.push_back(info);
  }
  if (j.contains("protocol")) {
    const Json& p = j["protocol"];
    const std::string w = "protocol";
    if (!p.is_object()) ThrowError(path, w, "expected an object");
    RecordingProtocol rp;
    const Json& objs = ju::Member(p, "objects", path, w);
    if (!objs.is_array() || objs.empty()) ThrowError(path, w + ".objects", "expected a non-empty list of ids");
    for (size_t i = 0; i < objs.size(); ++i) rp.objects.push_back(ju::Int(objs[i], path, w + ".objects"));
    rp.steps = ju::Int(ju::Member(p, "steps", path, w), path, w + ".steps");
    rp.step_deg = ju::Number(ju::Member(p, "step_deg", path, w), path, w + ".step_deg");
    rp.repeats = ju::Int(ju::Member(p, "repeats", path, w), path, w + ".repeats");
    Require(rp.steps >= 1 && rp.repeats >= 1, path, w, "steps and repeats must be >= 1");
    const Json& ds = ju::Member(p, "distances_mm", path, w);
    if (!ds.is_array()) ThrowError(path, w + ".distances_mm", "expected a list of mm");
    for (size_t i = 0; i < ds.size(); ++i) rp.distances_mm.push_back(ju::Number(ds[i], path, w + ".distances_mm"));
    const Json& tv = ju::Member(p, "top_view", path, w);
    const Json& done = ju::Member(p, "complete", path, w);
    if (!tv.is_boolean() || !done.is_boolean()) ThrowError(path, w, "top_view and complete must be true or false");
    rp.top_view = tv.get<bool>();
    rp.complete = done.get<bool>();
    rp.far_view_tilt_deg = ju::Number(ju::Member(p, "far_view_tilt_deg", path, w), path, w + ".far_view_tilt_deg");
    rp.close_distance_mm = ju::Number(ju::Member(p, "close_distance_mm", path, w), path, w + ".close_distance_mm");
    if (p.contains("rig") && p["rig"].is_string()) rp.rig = p["rig"].get<std::string>();
    session->protocol_ = rp;
  }
  return session;
}

bool RecordingProtocol::operator==(const RecordingProtocol& o) const {
  return objects == o.objects && steps == o.steps && step_deg == o.step_deg && repeats == o.repeats &&
         distances_mm == o.distances_mm && top_view == o.top_view && far_view_tilt_deg == o.far_view_tilt_deg &&
         close_distance_mm == o.close_distance_mm;
}

RgbdFrame RecordedSession::LoadFrame(size_t index) const {
  const RecordedFrameInfo& info = frames_.at(index);
  RgbdFrame f;
  f.K = info.K;
  f.K_depth = info.K_depth ? *info.K_depth : info.K;
  f.rgb = ReadRgb((fs::path(dir_) / info.rgb).string());
  f.depth = ReadDepthPng((fs::path(dir_) / info.depth).string(), info.depth_scale);
  const std::string where = (fs::path(dir_) / "captures.json").string();
  if (f.rgb.width != info.K.width || f.rgb.height != info.K.height) {
    ThrowError(where, "frames[" + std::to_string(index) + "]", "rgb must be width x height");
  }
  if (f.depth.width != f.K_depth.width || f.depth.height != f.K_depth.height) {
    ThrowError(where, "frames[" + std::to_string(index) + "]",
               info.K_depth ? "depth must be depth_width x depth_height" : "depth must be width x height");
  }
  f.timestamp_s = info.timestamp_s;
  return f;
}

void WriteRecordedFrameImages(const std::string& dir, int index, const RgbdFrame& frame, RecordedFrameInfo* info) {
  info->rgb = info->camera + "/rgb/" + Id6(index) + ".png";
  info->depth = info->camera + "/depth/" + Id6(index) + ".png";
  info->K = frame.K;
  const PinholeIntrinsics& K_depth = DepthIntrinsics(frame);
  info->K_depth.reset();
  if (K_depth.width != frame.K.width || K_depth.height != frame.K.height || K_depth.K() != frame.K.K())
    info->K_depth = K_depth;
  info->timestamp_s = frame.timestamp_s;
  WriteRgb((fs::path(dir) / info->rgb).string(), frame.rgb);
  WriteDepthPng((fs::path(dir) / info->depth).string(), frame.depth, info->depth_scale);
}

void WriteCapturesJson(const std::string& dir, const std::vector<RecordedFrameInfo>& infos,
                       const std::optional<RecordingProtocol>& protocol) {
  Json list = Json::array();
  for (const RecordedFrameInfo& info : infos) {
    Json e = {{"camera", info.camera}, {"rgb", info.rgb}, {"depth", info.depth}, {"depth_scale", info.depth_scale},
              {"width", info.K.width}, {"height", info.K.height}, {"timestamp_s", info.timestamp_s}};
    e["cam_K"] = ju::ToJson(info.K.K(), dir, "cam_K");
    if (info.K_depth) {
      e["depth_cam_K"] = ju::ToJson(info.K_depth->K(), dir, "depth_cam_K");
      e["depth_width"] = info.K_depth->width;
      e["depth_height"] = info.K_depth->height;
    }
    if (info.T_base_flange) e["T_base_flange"] = PoseToJson(*info.T_base_flange);
    if (info.turntable_angle_rad) e["turntable_angle_deg"] = *info.turntable_angle_rad * 180.0 / M_PI;
    if (info.obj_id) e["obj_id"] = *info.obj_id;
    if (info.step) e["step"] = *info.step;
    if (info.repeat) e["repeat"] = *info.repeat;
    if (info.distance_mm) e["distance_mm"] = *info.distance_mm;
    list.push_back(e);
  }
  Json j = {{"format", "dlppf-recording-1"}, {"frames", list}};
  if (protocol) {
    j["protocol"] = {{"objects", protocol->objects},
                     {"steps", protocol->steps},
                     {"step_deg", protocol->step_deg},
                     {"repeats", protocol->repeats},
                     {"distances_mm", protocol->distances_mm},
                     {"top_view", protocol->top_view},
                     {"far_view_tilt_deg", protocol->far_view_tilt_deg},
                     {"close_distance_mm", protocol->close_distance_mm},
                     {"rig", protocol->rig},
                     {"complete", protocol->complete}};
  }
  WriteFileAtomic((fs::path(dir) / "captures.json").string(), j.dump(1) + "\n");
}

void WriteRecording(const std::string& dir, std::vector<RecordedFrameInfo> infos, const std::vector<RgbdFrame>& frames) {
  if (infos.size() != frames.size()) ThrowError(dir, "", "one RecordedFrameInfo per frame is needed");
  std::map<std::string, int> counters;
  for (size_t i = 0; i < infos.size(); ++i) WriteRecordedFrameImages(dir, counters[infos[i].camera]++, frames[i], &infos[i]);
  WriteCapturesJson(dir, infos);
}

RecordedCamera::RecordedCamera(std::shared_ptr<const RecordedSession> session, std::string name)
    : session_(std::move(session)), name_(std::move(name)) {
  for (size_t i = 0; i < session_->frames().size(); ++i)
    if (session_->frames()[i].camera == name_) indices_.push_back(i);
}

RgbdFrame RecordedCamera::Capture() {
  if (next_ >= indices_.size()) {
    ThrowError(session_->dir(), "camera " + name_, "no more recorded frames (" + std::to_string(indices_.size()) + " in all)");
  }
  return session_->LoadFrame(indices_[next_++]);
}

RecordedRobot::RecordedRobot(std::shared_ptr<const RecordedSession> session) : session_(std::move(session)) {
  for (size_t i = 0; i < session_->frames().size(); ++i)
    if (session_->frames()[i].T_base_flange) indices_.push_back(i);
}

void RecordedRobot::MoveTo(const Pose& T_base_flange) {
  if (next_ >= indices_.size()) ThrowError(session_->dir(), "robot", "no more recorded robot poses");
  commanded_ = T_base_flange;
  current_ = *session_->frames()[indices_[next_++]].T_base_flange;
}

RecordedTurntable::RecordedTurntable(std::shared_ptr<const RecordedSession> session) {
  for (const RecordedFrameInfo& f : session->frames()) {
    if (f.turntable_angle_rad && (angles_.empty() || std::abs(angles_.back() - *f.turntable_angle_rad) > 1e-12)) {
      angles_.push_back(*f.turntable_angle_rad);
    }
  }
}

void RecordedTurntable::RotateTo(double) {
  if (next_ >= angles_.size()) ThrowError("", "turntable", "no more recorded turntable angles");
  angle_ = angles_[next_++];
}

}  // namespace dlppf
