// Readers and writers of the BOP JSON files (bop.h).
#include <algorithm>
#include <cmath>
#include <tuple>

#include "datasets/bop.h"
#include "datasets/json_util.h"
#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace {

using json_util::Json;
namespace ju = json_util;

// The object at the top of a per-image file ({"0": ..., "1": ...}).
const Json& TopObject(const Json& j, const std::string& file) {
  if (!j.is_object()) ThrowError(file, "", "expected a JSON object keyed by id");
  return j;
}

std::string ImField(const std::string& key) { return "[\"" + key + "\"]"; }

}  // namespace

std::optional<Pose> SceneCamera::T_cam_world() const {
  if (!cam_R_w2c || !cam_t_w2c) return std::nullopt;
  return MakePose(*cam_R_w2c, *cam_t_w2c);
}

GtInstance GtInstance::FromPose(int obj_id, const Pose& T_cam_obj) {
  GtInstance g;
  g.obj_id = obj_id;
  g.cam_R_m2c = T_cam_obj.linear();
  g.cam_t_m2c = T_cam_obj.translation();
  return g;
}

// ---------------------------------------------------------------------------------------------------
// camera.json

CameraInfo ReadCameraInfo(const std::string& path) {
  const Json j = ju::ParseFile(path);
  if (!j.is_object()) ThrowError(path, "", "expected a JSON object");
  CameraInfo c;
  c.intrinsics.width = ju::Int(ju::Member(j, "width", path, ""), path, "width");
  c.intrinsics.height = ju::Int(ju::Member(j, "height", path, ""), path, "height");
  c.intrinsics.fx = ju::Number(ju::Member(j, "fx", path, ""), path, "fx");
  c.intrinsics.fy = ju::Number(ju::Member(j, "fy", path, ""), path, "fy");
  c.intrinsics.cx = ju::Number(ju::Member(j, "cx", path, ""), path, "cx");
  c.intrinsics.cy = ju::Number(ju::Member(j, "cy", path, ""), path, "cy");
  const std::string problem = c.intrinsics.Check();
  if (!problem.empty()) ThrowError(path, "", problem);
  if (j.contains("depth_scale")) {
    c.depth_scale = ju::Number(j["depth_scale"], path, "depth_scale");
    Require(*c.depth_scale > 0, path, "depth_scale", "expected a positive number");
  }
  if (j.contains("depth_decimation")) {
    c.depth_decimation = ju::Int(j["depth_decimation"], path, "depth_decimation");
    Require(*c.depth_decimation >= 1 && *c.depth_decimation <= 8, path, "depth_decimation",
            "expected an integer in [1, 8] (librealsense's decimation magnitude)");
  }
  return c;
}

void WriteCameraInfo(const std::string& path, const CameraInfo& c) {
  const std::string problem = c.intrinsics.Check();
  if (!problem.empty()) ThrowError(path, "", problem);
  Json j = Json::object();
  j["cx"] = c.intrinsics.cx;
  j["cy"] = c.intrinsics.cy;
  j["fx"] = c.intrinsics.fx;
  j["fy"] = c.intrinsics.fy;
  j["width"] = c.intrinsics.width;
  j["height"] = c.intrinsics.height;
  if (c.depth_scale) j["depth_scale"] = *c.depth_scale;
  if (c.depth_decimation) j["depth_decimation"] = *c.depth_decimation;
  // bop_toolkit writes camera.json as a dict of non-id keys: sorted as strings.
  WriteFileAtomic(path, ju::DumpBop(j, /*numeric_keys=*/false));
}

// ---------------------------------------------------------------------------------------------------
// scene_camera.json

SceneCameras ReadSceneCameras(const std::string& path) {
  const Json j = ju::ParseFile(path);
  TopObject(j, path);
  SceneCameras out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const int im_id = ju::IdKey(it.key(), path);
    const std::string f = ImField(it.key());
    const Json& e = it.value();
    if (!e.is_object()) ThrowError(path, f, "expected an object");
    SceneCamera c;
    c.cam_K = ju::Matrix3RowMajor(ju::Member(e, "cam_K", path, f), path, f + ".cam_K");
    Require(c.cam_K(0, 0) > 0 && c.cam_K(1, 1) > 0 && c.cam_K(2, 2) == 1.0, path, f + ".cam_K",
            "expected [fx, 0, cx, 0, fy, cy, 0, 0, 1] with positive focal lengths");
    if (e.contains("depth_scale")) {
      c.depth_scale = ju::Number(e["depth_scale"], path, f + ".depth_scale");
      Require(c.depth_scale > 0, path, f + ".depth_scale", "expected a positive number");
    }
    if (e.contains("cam_R_w2c")) c.cam_R_w2c = ju::Matrix3RowMajor(e["cam_R_w2c"], path, f + ".cam_R_w2c");
    if (e.contains("cam_t_w2c")) c.cam_t_w2c = ju::Vector3(e["cam_t_w2c"], path, f + ".cam_t_w2c");
    if (e.contains("view_level")) c.view_level = ju::Int(e["view_level"], path, f + ".view_level");
    out[im_id] = c;
  }
  return out;
}

std::string SerializeSceneCameras(const SceneCameras& cameras) {
  Json j = Json::object();
  for (const auto& [im_id, c] : cameras) {
    const std::string f = ImField(std::to_string(im_id));
    Json e = Json::object();
    e["cam_K"] = ju::ToJson(c.cam_K, "", f + ".cam_K");
    e["depth_scale"] = ju::Finite(c.depth_scale, "", f + ".depth_scale");
    if (c.cam_R_w2c) e["cam_R_w2c"] = ju::ToJson(*c.cam_R_w2c, "", f + ".cam_R_w2c");
    if (c.cam_t_w2c) e["cam_t_w2c"] = ju::ToJson(*c.cam_t_w2c, "", f + ".cam_t_w2c");
    if (c.view_level) e["view_level"] = *c.view_level;
    j[std::to_string(im_id)] = e;
  }
  return ju::DumpBop(j);
}

void WriteSceneCameras(const std::string& path, const SceneCameras& cameras) {
  WriteSerializedAtomic(path, [&]() { return SerializeSceneCameras(cameras); });
}

// ---------------------------------------------------------------------------------------------------
// scene_gt.json

SceneGt ReadSceneGt(const std::string& path) {
  const Json j = ju::ParseFile(path);
  TopObject(j, path);
  SceneGt out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const int im_id = ju::IdKey(it.key(), path);
    const std::string f = ImField(it.key());
    if (!it.value().is_array()) ThrowError(path, f, "expected a list of instances");
    std::vector<GtInstance>& list = out[im_id];
    for (size_t i = 0; i < it.value().size(); ++i) {
      const Json& e = it.value()[i];
      const std::string fi = f + "[" + std::to_string(i) + "]";
      GtInstance g;
      g.obj_id = ju::Int(ju::Member(e, "obj_id", path, fi), path, fi + ".obj_id");
      Require(g.obj_id > 0, path, fi + ".obj_id", "expected a positive object id");
      g.cam_R_m2c = ju::Matrix3RowMajor(ju::Member(e, "cam_R_m2c", path, fi), path, fi + ".cam_R_m2c");
      g.cam_t_m2c = ju::Vector3(ju::Member(e, "cam_t_m2c", path, fi), path, fi + ".cam_t_m2c");
      list.push_back(g);
    }
  }
  return out;
}

std::string SerializeSceneGt(const SceneGt& gt) {
  Json j = Json::object();
  for (const auto& [im_id, list] : gt) {
    Json a = Json::array();
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string f = ImField(std::to_string(im_id)) + "[" + std::to_string(i) + "]";
      Json e = Json::object();
      e["cam_R_m2c"] = ju::ToJson(list[i].cam_R_m2c, "", f + ".cam_R_m2c");
      e["cam_t_m2c"] = ju::ToJson(list[i].cam_t_m2c, "", f + ".cam_t_m2c");
      e["obj_id"] = list[i].obj_id;
      a.push_back(e);
    }
    j[std::to_string(im_id)] = a;
  }
  return ju::DumpBop(j);
}

void WriteSceneGt(const std::string& path, const SceneGt& gt) {
  WriteSerializedAtomic(path, [&]() { return SerializeSceneGt(gt); });
}

// ---------------------------------------------------------------------------------------------------
// scene_gt_info.json

namespace {
std::array<int, 4> ReadBox(const Json& j, const std::string& path, const std::string& f) {
  if (!j.is_array() || j.size() != 4) ThrowError(path, f, "expected [x, y, w, h]");
  std::array<int, 4> b;
  for (int k = 0; k < 4; ++k) b[k] = ju::Int(j[k], path, f + "[" + std::to_string(k) + "]");
  return b;
}
}  // namespace

SceneGtInfo ReadSceneGtInfo(const std::string& path) {
  const Json j = ju::ParseFile(path);
  TopObject(j, path);
  SceneGtInfo out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const int im_id = ju::IdKey(it.key(), path);
    const std::string f = ImField(it.key());
    if (!it.value().is_array()) ThrowError(path, f, "expected a list of instances");
    std::vector<GtInfo>& list = out[im_id];
    for (size_t i = 0; i < it.value().size(); ++i) {
      const Json& e = it.value()[i];
      const std::string fi = f + "[" + std::to_string(i) + "]";
      GtInfo g;
      g.bbox_obj = ReadBox(ju::Member(e, "bbox_obj", path, fi), path, fi + ".bbox_obj");
      g.bbox_visib = ReadBox(ju::Member(e, "bbox_visib", path, fi), path, fi + ".bbox_visib");
      g.px_count_all = ju::Int(ju::Member(e, "px_count_all", path, fi), path, fi + ".px_count_all");
      g.px_count_valid = ju::Int(ju::Member(e, "px_count_valid", path, fi), path, fi + ".px_count_valid");
      g.px_count_visib = ju::Int(ju::Member(e, "px_count_visib", path, fi), path, fi + ".px_count_visib");
      g.visib_fract = ju::Number(ju::Member(e, "visib_fract", path, fi), path, fi + ".visib_fract");
      Require(g.px_count_all >= 0 && g.px_count_valid >= 0 && g.px_count_visib >= 0, path, fi,
              "pixel counts must be non-negative");
      Require(g.visib_fract >= 0.0 && g.visib_fract <= 1.0 + 1e-9, path, fi + ".visib_fract",
              "expected a value in [0, 1]");
      list.push_back(g);
    }
  }
  return out;
}

std::string SerializeSceneGtInfo(const SceneGtInfo& info) {
  Json j = Json::object();
  for (const auto& [im_id, list] : info) {
    Json a = Json::array();
    for (const GtInfo& g : list) {
      Json e = Json::object();
      e["bbox_obj"] = g.bbox_obj;
      e["bbox_visib"] = g.bbox_visib;
      e["px_count_all"] = g.px_count_all;
      e["px_count_valid"] = g.px_count_valid;
      e["px_count_visib"] = g.px_count_visib;
      e["visib_fract"] = ju::Finite(g.visib_fract, "", "visib_fract");
      a.push_back(e);
    }
    j[std::to_string(im_id)] = a;
  }
  return ju::DumpBop(j);
}

void WriteSceneGtInfo(const std::string& path, const SceneGtInfo& info) {
  WriteSerializedAtomic(path, [&]() { return SerializeSceneGtInfo(info); });
}

// ---------------------------------------------------------------------------------------------------
// models_info.json

ModelsInfo ReadModelsInfo(const std::string& path) {
  const Json j = ju::ParseFile(path);
  TopObject(j, path);
  ModelsInfo out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const int obj_id = ju::IdKey(it.key(), path);
    const std::string f = ImField(it.key());
    const Json& e = it.value();
    ModelInfo m;
    m.diameter = ju::Number(ju::Member(e, "diameter", path, f), path, f + ".diameter");
    Require(m.diameter > 0, path, f + ".diameter", "expected a positive number");
    const char* kMin[3] = {"min_x", "min_y", "min_z"};
    const char* kSize[3] = {"size_x", "size_y", "size_z"};
    for (int k = 0; k < 3; ++k) {
      m.min[k] = ju::Number(ju::Member(e, kMin[k], path, f), path, f + "." + kMin[k]);
      m.size[k] = ju::Number(ju::Member(e, kSize[k], path, f), path, f + "." + kSize[k]);
      Require(m.size[k] >= 0, path, f + "." + kSize[k], "expected a non-negative number");
    }
    if (e.contains("symmetries_discrete")) {
      const Json& s = e["symmetries_discrete"];
      const std::string fs = f + ".symmetries_discrete";
      if (!s.is_array()) ThrowError(path, fs, "expected a list of 16-number lists");
      for (size_t i = 0; i < s.size(); ++i) {
        const std::string fsi = fs + "[" + std::to_string(i) + "]";
        const std::vector<double> v = ju::Numbers(s[i], 16, path, fsi);
        Eigen::Matrix4d T;
        for (int r = 0; r < 4; ++r)
          for (int c = 0; c < 4; ++c) T(r, c) = v[r * 4 + c];
        Require(IsRotation(T.topLeftCorner<3, 3>(), 1e-3), path, fsi, "rotation part is not orthonormal");
        m.symmetries_discrete.push_back(T);
      }
    }
    if (e.contains("symmetries_continuous")) {
      const Json& s = e["symmetries_continuous"];
      const std::string fs = f + ".symmetries_continuous";
      if (!s.is_array()) ThrowError(path, fs, "expected a list of {axis, offset}");
      for (size_t i = 0; i < s.size(); ++i) {
        const std::string fsi = fs + "[" + std::to_string(i) + "]";
        ContinuousSymmetry c;
        c.axis = ju::Vector3(ju::Member(s[i], "axis", path, fsi), path, fsi + ".axis");
        c.offset = ju::Vector3(ju::Member(s[i], "offset", path, fsi), path, fsi + ".offset");
        Require(c.axis.norm() > 1e-9, path, fsi + ".axis", "expected a non-zero axis");
        m.symmetries_continuous.push_back(c);
      }
    }
    out[obj_id] = m;
  }
  return out;
}

std::string SerializeModelsInfo(const ModelsInfo& info) {
  Json j = Json::object();
  for (const auto& [obj_id, m] : info) {
    const std::string f = ImField(std::to_string(obj_id));
    Json e = Json::object();
    e["diameter"] = ju::Finite(m.diameter, "", f + ".diameter");
    const char* kMin[3] = {"min_x", "min_y", "min_z"};
    const char* kSize[3] = {"size_x", "size_y", "size_z"};
    for (int k = 0; k < 3; ++k) {
      e[kMin[k]] = ju::Finite(m.min[k], "", f + "." + kMin[k]);
      e[kSize[k]] = ju::Finite(m.size[k], "", f + "." + kSize[k]);
    }
    if (!m.symmetries_discrete.empty()) {
      Json s = Json::array();
      for (const Eigen::Matrix4d& T : m.symmetries_discrete) {
        Json row = Json::array();
        for (int r = 0; r < 4; ++r)
          for (int c = 0; c < 4; ++c) row.push_back(ju::Finite(T(r, c), "", f + ".symmetries_discrete"));
        s.push_back(row);
      }
      e["symmetries_discrete"] = s;
    }
    if (!m.symmetries_continuous.empty()) {
      Json s = Json::array();
      for (const ContinuousSymmetry& c : m.symmetries_continuous) {
        s.push_back({{"axis", ju::ToJson(c.axis, "", f)}, {"offset", ju::ToJson(c.offset, "", f)}});
      }
      e["symmetries_continuous"] = s;
    }
    j[std::to_string(obj_id)] = e;
  }
  return ju::DumpBop(j);
}

void WriteModelsInfo(const std::string& path, const ModelsInfo& info) {
  WriteSerializedAtomic(path, [&]() { return SerializeModelsInfo(info); });
}

// ---------------------------------------------------------------------------------------------------
// test targets

std::vector<TestTarget> ReadTestTargets(const std::string& path) {
  const Json j = ju::ParseFile(path);
  if (!j.is_array()) ThrowError(path, "", "expected a list of targets");
  std::vector<TestTarget> out;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string f = "[" + std::to_string(i) + "]";
    TestTarget t;
    t.scene_id = ju::Int(ju::Member(j[i], "scene_id", path, f), path, f + ".scene_id");
    t.im_id = ju::Int(ju::Member(j[i], "im_id", path, f), path, f + ".im_id");
    t.obj_id = ju::Int(ju::Member(j[i], "obj_id", path, f), path, f + ".obj_id");
    t.inst_count = ju::Int(ju::Member(j[i], "inst_count", path, f), path, f + ".inst_count");
    Require(t.inst_count >= 1, path, f + ".inst_count", "expected a positive count");
    out.push_back(t);
  }
  return out;
}

void WriteTestTargets(const std::string& path, const std::vector<TestTarget>& targets) {
  Json j = Json::array();
  for (const TestTarget& t : targets) {
    j.push_back({{"im_id", t.im_id}, {"inst_count", t.inst_count}, {"obj_id", t.obj_id}, {"scene_id", t.scene_id}});
  }
  WriteFileAtomic(path, ju::DumpBop(j));
}

bool WriteDefaultTestTargets(const std::string& dataset_dir, const std::vector<std::vector<TestTarget>>& per_split) {
  if (per_split.empty()) return false;
  auto key = [](const TestTarget& t) { return std::make_tuple(t.scene_id, t.im_id, t.obj_id, t.inst_count); };
  std::vector<std::vector<std::tuple<int, int, int, int>>> keys;
  for (const std::vector<TestTarget>& split : per_split) {
    keys.emplace_back();
    for (const TestTarget& t : split) keys.back().push_back(key(t));
    std::sort(keys.back().begin(), keys.back().end());
  }
  for (const auto& k : keys)
    if (k != keys.front()) return false;
  std::vector<TestTarget> sorted = per_split.front();
  std::sort(sorted.begin(), sorted.end(), [&](const TestTarget& a, const TestTarget& b) { return key(a) < key(b); });
  WriteTestTargets(dataset_dir + "/test_targets_bop19.json", sorted);
  return true;
}

std::vector<ImageTarget> ReadImageTargets(const std::string& path) {
  const Json j = ju::ParseFile(path);
  if (!j.is_array()) ThrowError(path, "", "expected a list of targets");
  std::vector<ImageTarget> out;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string f = "[" + std::to_string(i) + "]";
    ImageTarget t;
    t.scene_id = ju::Int(ju::Member(j[i], "scene_id", path, f), path, f + ".scene_id");
    t.im_id = ju::Int(ju::Member(j[i], "im_id", path, f), path, f + ".im_id");
    out.push_back(t);
  }
  return out;
}

void WriteImageTargets(const std::string& path, const std::vector<ImageTarget>& targets) {
  Json j = Json::array();
  for (const ImageTarget& t : targets) j.push_back({{"im_id", t.im_id}, {"scene_id", t.scene_id}});
  WriteFileAtomic(path, ju::DumpBop(j));
}

// ---------------------------------------------------------------------------------------------------

std::vector<Pose> GetSymmetryTransformations(const ModelInfo& info, double max_sym_disc_step) {
  std::vector<Pose> discrete = {Pose::Identity()};
  for (const Eigen::Matrix4d& T : info.symmetries_discrete) {
    discrete.push_back(MakePose(T.topLeftCorner<3, 3>(), T.topRightCorner<3, 1>()));
  }
  std::vector<Pose> continuous;
  for (const ContinuousSymmetry& c : info.symmetries_continuous) {
    const int n = static_cast<int>(std::ceil(M_PI / max_sym_disc_step));
    const double step = 2.0 * M_PI / n;
    const Eigen::Vector3d axis = c.axis.normalized();
    for (int i = 0; i < n; ++i) {
      const Eigen::Matrix3d R = Eigen::AngleAxisd(i * step, axis).toRotationMatrix();
      continuous.push_back(MakePose(R, -R * c.offset + c.offset));
    }
  }
  if (continuous.empty()) return discrete;
  std::vector<Pose> out;
  for (const Pose& d : discrete) {
    for (const Pose& c : continuous) {
      out.push_back(MakePose(c.linear() * d.linear(), c.linear() * d.translation() + c.translation()));
    }
  }
  return out;
}

std::vector<TestTarget> EnumerateTestTargets(int scene_id, const SceneGt& gt, const SceneGtInfo& info,
                                             double min_visib_fract) {
  std::vector<TestTarget> out;
  for (const auto& [im_id, list] : gt) {
    auto it = info.find(im_id);
    if (it == info.end() || it->second.size() != list.size()) {
      ThrowError("", "scene " + std::to_string(scene_id) + " image " + std::to_string(im_id),
                 "scene_gt and scene_gt_info disagree on the number of instances");
    }
    std::map<int, int> counts;
    for (size_t i = 0; i < list.size(); ++i) {
      if (it->second[i].visib_fract >= min_visib_fract) counts[list[i].obj_id]++;
    }
    for (const auto& [obj_id, n] : counts) out.push_back({scene_id, im_id, obj_id, n});
  }
  return out;
}

}  // namespace dlppf
