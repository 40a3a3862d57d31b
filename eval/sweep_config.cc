// Reading and validating sweep configs (format dlppf-sweep-1).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include <nlohmann/json.hpp>

#include "eval/sweep.h"
#include "datasets/objects/object_set.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/ppf/estimator.h"

namespace dlppf {

namespace {

using Json = nlohmann::json;

// Each mode's names in the config files.
constexpr std::pair<SweepView, const char*> kViews[] = {{SweepView::kFar, "far"}, {SweepView::kMove, "move"}};
constexpr std::pair<SweepLocate, const char*> kLocates[] = {{SweepLocate::kNone, "none"},
                                                            {SweepLocate::kDetector, "detector"},
                                                            {SweepLocate::kDetections, "detections"},
                                                            {SweepLocate::kOracle, "oracle"}};
constexpr std::pair<SweepCrop, const char*> kCrops[] = {
    {SweepCrop::kNone, "none"}, {SweepCrop::kSize, "size"}, {SweepCrop::kPlanes, "planes"}};
constexpr std::pair<HandStereo, const char*> kStereos[] = {{HandStereo::kAnalytic, "analytic"},
                                                           {HandStereo::kSgbm, "sgbm"}};

template <typename E, size_t N>
const char* NameIn(const std::pair<E, const char*> (&table)[N], E mode) {
  for (const auto& [m, n] : table)
    if (m == mode) return n;
  return "?";
}
template <typename E, size_t N>
bool ParseIn(const std::pair<E, const char*> (&table)[N], const std::string& name, E* mode) {
  for (const auto& [m, n] : table) {
    if (name == n) {
      *mode = m;
      return true;
    }
  }
  return false;
}
template <typename E, size_t N>
std::vector<E> ModesIn(const std::pair<E, const char*> (&table)[N]) {
  std::vector<E> out;
  for (const auto& [m, n] : table) out.push_back(m);
  return out;
}
template <typename E>
std::vector<E> AllModes();
template <>
std::vector<SweepView> AllModes() { return ModesIn(kViews); }
template <>
std::vector<SweepLocate> AllModes() { return ModesIn(kLocates); }
template <>
std::vector<SweepCrop> AllModes() { return ModesIn(kCrops); }
template <>
std::vector<HandStereo> AllModes() { return ModesIn(kStereos); }

// A JSON object read key by key: every key must be known, every value of the expected type and range;
// errors name the file and the key's path.
class Reader {
 public:
  Reader(const Json& j, std::string file, std::string path) : j_(j), file_(std::move(file)), path_(std::move(path)) {
    if (!j_.is_object()) Fail("", "expected an object");
  }
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    ThrowError(file_, Key(key), what);
  }
  std::string Key(const std::string& key) const { return path_.empty() ? key : key.empty() ? path_ : path_ + "." + key; }
  bool Has(const std::string& key) const { return j_.contains(key); }
  const Json& At(const std::string& key) const { return j_.at(key); }
  void Known(const std::set<std::string>& keys) const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!keys.count(it.key())) Fail(it.key(), "unknown key");
  }
  double Number(const std::string& key, double fallback, double lo, double hi) const {
    if (!Has(key)) return fallback;
    const Json& v = At(key);
    if (!v.is_number() || !(v.get<double>() >= lo && v.get<double>() <= hi))
      Fail(key, "expected a number in [" + Fmt(lo) + ", " + Fmt(hi) + "], got " + v.dump());
    return v.get<double>();
  }
  int Int(const std::string& key, int fallback, int lo, int hi) const {
    if (!Has(key)) return fallback;
    const Json& v = At(key);
    if (!v.is_number_integer() || v.get<int64_t>() < lo || v.get<int64_t>() > hi)
      Fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + v.dump());
    return v.get<int>();
  }
  std::string String(const std::string& key, const std::string& fallback, const std::set<std::string>& allowed = {}) const {
    if (!Has(key)) return fallback;
    const Json& v = At(key);
    if (!v.is_string()) Fail(key, "expected a string, got " + v.dump());
    const std::string s = v.get<std::string>();
    if (!allowed.empty() && !allowed.count(s)) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(key, "expected one of " + list + ", got '" + s + "'");
    }
    return s;
  }
  // A mode by its name; `allowed` (default: every name of the mode) lists those this key accepts.
  template <typename E>
  E Mode(const std::string& key, E fallback, std::vector<E> allowed = {}) const {
    if (allowed.empty()) allowed = AllModes<E>();
    std::set<std::string> names;
    for (E m : allowed) names.insert(ModeName(m));
    E mode = fallback;
    if (Has(key)) ParseMode(String(key, "", names), &mode);
    return mode;
  }
  std::vector<int> IntList(const std::string& key, const std::vector<int>& fallback, int lo, int hi) const {
    if (!Has(key)) return fallback;
    const Json& v = At(key);
    if (!v.is_array() || v.empty()) Fail(key, "expected a non-empty array of integers");
    std::vector<int> out;
    for (const Json& e : v) {
      if (!e.is_number_integer() || e.get<int64_t>() < lo || e.get<int64_t>() > hi)
        Fail(key, "expected integers in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + e.dump());
      out.push_back(e.get<int>());
    }
    return out;
  }
  Reader Object(const std::string& key) const {
    static const Json kEmpty = Json::object();
    return Reader(Has(key) ? At(key) : kEmpty, file_, Key(key));
  }

 private:
  static std::string Fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof(b), "%g", v);
    return b;
  }
  const Json& j_;
  std::string file_, path_;
};

const std::set<std::string> kSampling = {"repeats", "step_stride", "quick_repeats", "quick_step_stride", "quick"};

struct SamplingDefaults {
  int repeats = 25, step_stride = 1, quick_repeats = 2, quick_step_stride = 1;
};

void ReadSampling(const Reader& r, const SamplingDefaults& d, SweepConfiguration* c) {
  c->repeats = r.Int("repeats", d.repeats, 1, 1000);
  c->step_stride = r.Int("step_stride", d.step_stride, 1, 1000);
  c->quick_repeats = r.Int("quick_repeats", std::min(d.quick_repeats, c->repeats), 1, 1000);
  c->quick_step_stride = r.Int("quick_step_stride", d.quick_step_stride, 1, 1000);
  if (r.Has("quick")) {
    if (!r.At("quick").is_boolean()) r.Fail("quick", "expected true or false");
    c->in_quick = r.At("quick").get<bool>();
  }
}

std::set<std::string> Methods() {
  const std::vector<std::string> m = PoseEstimatorMethods();
  return std::set<std::string>(m.begin(), m.end());
}

SweepConfiguration ReadConfiguration(const Reader& r, const SamplingDefaults& d) {
  r.Known({"name", "group", "view", "distance_mm", "locate", "detections_file", "crop", "estimator", "repeats",
           "step_stride", "quick_repeats", "quick_step_stride", "quick"});
  SweepConfiguration c;
  if (!r.Has("name")) r.Fail("name", "missing");
  c.name = r.String("name", "");
  c.group = r.String("group", "main", {"main", "ablation", "curve", "estimators"});
  c.view = r.Mode("view", SweepView::kFar);
  c.auto_distance = r.Has("distance_mm") && r.At("distance_mm").is_string();
  if (c.auto_distance) {
    if (r.String("distance_mm", "") != "auto") r.Fail("distance_mm", "expected a number in [150, 1500] or \"auto\"");
    c.distance_mm = 0.0;
  } else {
    c.distance_mm = r.Number("distance_mm", 1000.0, 150.0, 1500.0);
  }
  c.locate = r.Mode("locate", SweepLocate::kNone);
  c.detections_file = r.String("detections_file", "");
  c.crop = r.Mode("crop", SweepCrop::kNone);
  c.estimator = r.String("estimator", "ppf", Methods());
  ReadSampling(r, d, &c);
  if (const std::string e = c.Check(); !e.empty()) r.Fail("", e);
  return c;
}

uint64_t Fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char ch : s) {
    h ^= ch;
    h *= 1099511628211ULL;
  }
  return h;
}

// Everything that changes the results, in a fixed order.
std::string CanonicalJson(const SweepConfig& c) {
  Json j;
  if (c.object_set != "paper") j["object_set"] = c.object_set;  // paper configs keep their hashes
  j["objects"] = c.objects;
  j["steps"] = c.steps;
  j["step_deg"] = c.step_deg;
  j["occluders"] = c.occluders;
  j["placement"] = {c.placement_sigma_mm, c.placement_sigma_deg};
  j["seed"] = c.seed;
  j["tilt"] = c.far_view_tilt_deg;
  j["noise"] = {c.robot_translation_sigma_mm, c.robot_rotation_sigma_deg, c.turntable_offset_deg, c.turntable_sigma_deg};
  j["hand_mode"] = D435ModeName(c.hand_mode);
  if (c.hand_stereo != HandStereo::kAnalytic) j["hand_stereo"] = ModeName(c.hand_stereo);  // older configs keep their hash
  j["calibration"] = c.calibration;
  j["detector"] = {c.detector_model, c.detector_min_score};
  Json cs = Json::array();
  for (const SweepConfiguration& s : c.configurations) {
    // An auto distance is written as the string (numbers keep the hashes of the configs before it).
    const Json distance = s.auto_distance ? Json("auto") : Json(s.distance_mm);
    cs.push_back({s.name, s.group, ModeName(s.view), distance, ModeName(s.locate), s.detections_file, ModeName(s.crop),
                  s.estimator, s.repeats, s.step_stride, s.quick_repeats, s.quick_step_stride, s.in_quick});
  }
  j["configurations"] = cs;
  return j.dump();
}

}  // namespace

const char* ModeName(SweepView mode) { return NameIn(kViews, mode); }
const char* ModeName(SweepLocate mode) { return NameIn(kLocates, mode); }
const char* ModeName(SweepCrop mode) { return NameIn(kCrops, mode); }
const char* ModeName(HandStereo mode) { return NameIn(kStereos, mode); }
bool ParseMode(const std::string& name, SweepView* mode) { return ParseIn(kViews, name, mode); }
bool ParseMode(const std::string& name, SweepLocate* mode) { return ParseIn(kLocates, name, mode); }
bool ParseMode(const std::string& name, SweepCrop* mode) { return ParseIn(kCrops, name, mode); }
bool ParseMode(const std::string& name, HandStereo* mode) { return ParseIn(kStereos, name, mode); }

std::string SweepConfiguration::Check() const {
  if (name.empty() || name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-.@") != std::string::npos)
    return "name must be non-empty, of a-z 0-9 _ - . @, got '" + name + "'";
  if (view == SweepView::kMove && locate == SweepLocate::kNone)
    return "a move view needs a located target (locate detector, detections or oracle)";
  if (crop == SweepCrop::kSize && locate == SweepLocate::kNone) return "crop size needs a located target";
  if (locate == SweepLocate::kDetections && detections_file.empty()) return "locate detections needs detections_file";
  if (!Methods().count(estimator)) return "estimator: unknown method '" + estimator + "'";
  if (auto_distance && view != SweepView::kMove) return "distance_mm \"auto\" is for move views (the far views have no target class yet)";
  if (!auto_distance && !(distance_mm >= 150 && distance_mm <= 1500)) return "distance_mm must be in [150, 1500]";
  if (repeats < 1 || step_stride < 1 || quick_repeats < 1 || quick_step_stride < 1) return "repeats and strides must be >= 1";
  if (quick_repeats > repeats) return "quick_repeats must not exceed repeats";
  return "";
}

std::string SweepConfiguration::Signature() const {
  char b[64];
  if (auto_distance)
    std::snprintf(b, sizeof(b), "auto");
  else
    std::snprintf(b, sizeof(b), "%.3f", distance_mm);
  return std::string(ModeName(view)) + "|" + b + "|" + ModeName(locate) + "|" + detections_file + "|" + ModeName(crop) +
         "|" + estimator;
}

std::string SweepConfig::Check() const {
  if (objects.empty()) return "objects: at least one";
  std::vector<int> set_ids;
  try {
    set_ids = ObjectSet::Get(object_set).Ids();
  } catch (const Error& e) {
    return std::string("protocol.object_set: ") + e.what();
  }
  std::set<int> seen;
  for (int o : objects) {
    if (std::find(set_ids.begin(), set_ids.end(), o) == set_ids.end())
      return "objects: " + std::to_string(o) + " is not an id of the " + object_set + " set";
    if (!seen.insert(o).second) return "objects: " + std::to_string(o) + " twice";
  }
  if (steps < 1 || steps > 360) return "steps must be in [1, 360]";
  if (occluders < 0 || occluders > 4) return "occluders must be in [0, 4]";
  if (configurations.empty()) return "configurations: at least one";
  std::set<std::string> names;
  for (const SweepConfiguration& c : configurations) {
    if (const std::string e = c.Check(); !e.empty()) return "configuration " + c.name + ": " + e;
    if (!names.insert(c.name).second) return "configurations: the name " + c.name + " twice";
  }
  return "";
}

int SweepConfig::MaxRepeats(bool quick) const {
  int r = 1;
  for (const SweepConfiguration& c : configurations)
    if (!quick || c.in_quick) r = std::max(r, quick ? c.quick_repeats : c.repeats);
  return r;
}

std::string SweepOptions::Check() const {
  if (out_dir.empty()) return "out_dir is required";
  if (threads < 1 || threads > 256) return "threads must be in [1, 256]";
  if (shard_count < 0 || shard_count > 100000) return "shard count must be in [0, 100000]";
  if (shard_count > 0 && (shard_index < 0 || shard_index >= shard_count))
    return "shard index must be in [0, " + std::to_string(shard_count) + ")";
  return "";
}

namespace {

// The working-distance curve: the proposed pipeline's steps with the move to each distance.
void ExpandCurve(const Reader& root, const SamplingDefaults& sd, SweepConfig* config) {
  SweepConfig& c = *config;
  const Reader cu = root.Object("curve");
  std::set<std::string> keys = {"from_mm", "to_mm", "step_mm", "locate", "crop", "estimator"};
  keys.insert(kSampling.begin(), kSampling.end());
  cu.Known(keys);
  const double from = cu.Number("from_mm", 200, 150, 1500), to = cu.Number("to_mm", 1000, 150, 1500),
               step = cu.Number("step_mm", 100, 10, 1000);
  if (to < from) cu.Fail("to_mm", "must not be below from_mm");
  for (double dist = from; dist <= to + 1e-6; dist += step) {
    SweepConfiguration k;
    k.name = "curve_" + std::to_string(static_cast<int>(std::lround(dist)));
    k.group = "curve";
    k.view = SweepView::kMove;
    k.distance_mm = dist;
    k.locate = cu.Mode("locate", SweepLocate::kDetector, {SweepLocate::kDetector, SweepLocate::kOracle});
    k.crop = cu.Mode("crop", SweepCrop::kSize, {SweepCrop::kNone, SweepCrop::kSize});
    k.estimator = cu.String("estimator", "ppf", Methods());
    ReadSampling(cu, sd, &k);
    c.configurations.push_back(k);
  }
}

// The estimator comparison: each method on the captures of the named configurations.
void ExpandEstimators(const Reader& root, const SamplingDefaults& sd, SweepConfig* config) {
  SweepConfig& c = *config;
  const Reader es = root.Object("estimators");
  std::set<std::string> keys = {"methods", "on"};
  keys.insert(kSampling.begin(), kSampling.end());
  es.Known(keys);
  if (!es.Has("methods") || !es.At("methods").is_array() || !es.Has("on") || !es.At("on").is_array())
    es.Fail("", "expected arrays \"methods\" and \"on\"");
  const std::set<std::string> methods = Methods();
  const std::vector<SweepConfiguration> bases = c.configurations;
  for (const Json& on : es.At("on")) {
    const SweepConfiguration* base = nullptr;
    for (const SweepConfiguration& b : bases)
      if (on.is_string() && b.name == on.get<std::string>()) base = &b;
    if (!base) es.Fail("on", "expected names of configurations, got " + on.dump());
    for (const Json& m : es.At("methods")) {
      if (!m.is_string() || !methods.count(m.get<std::string>())) es.Fail("methods", "unknown method " + m.dump());
      SweepConfiguration k = *base;
      k.estimator = m.get<std::string>();
      k.name = "est_" + k.estimator + "@" + base->name;
      k.group = "estimators";
      ReadSampling(es, sd, &k);
      c.configurations.push_back(k);
    }
  }
}

}  // namespace

SweepConfig ParseSweepConfig(const std::string& text, const std::string& name) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const std::exception& e) {
    ThrowError(name, "", std::string("not valid JSON: ") + e.what());
  }
  const Reader root(j, name, "");
  root.Known({"format", "description", "protocol", "noise", "sensors", "calibration", "detector", "defaults",
              "configurations", "curve", "estimators"});
  if (root.String("format", "") != "dlppf-sweep-1") root.Fail("format", "expected \"dlppf-sweep-1\"");
  SweepConfig c;
  c.path = name;
  const Reader p = root.Object("protocol");
  p.Known({"object_set", "objects", "steps", "step_deg", "occluders", "placement_sigma_mm", "placement_sigma_deg",
           "seed", "far_view_tilt_deg"});
  // paper, lmo, or a models folder (relative to the config file's folder unless absolute).
  c.object_set = p.String("object_set", c.object_set);
  if (c.object_set != "paper" && c.object_set != "lmo" && !std::filesystem::path(c.object_set).is_absolute())
    c.object_set = (std::filesystem::path(name).parent_path() / c.object_set).lexically_normal().string();
  std::vector<int> set_ids;
  try {
    set_ids = ObjectSet::Get(c.object_set).Ids();
  } catch (const Error& e) {
    p.Fail("object_set", e.what());
  }
  c.objects = p.IntList("objects", set_ids, 0, 1 << 30);
  for (int id : c.objects) {
    if (std::find(set_ids.begin(), set_ids.end(), id) != set_ids.end()) continue;
    std::string valid;
    for (int v : set_ids) valid += (valid.empty() ? "" : ", ") + std::to_string(v);
    p.Fail("objects", "expected ids of the " + c.object_set + " set (" + valid + "), got " + std::to_string(id));
  }
  c.steps = p.Int("steps", c.steps, 1, 360);
  c.step_deg = p.Number("step_deg", c.step_deg, 0.0, 360.0);
  c.occluders = p.Int("occluders", c.occluders, 0, 4);
  c.placement_sigma_mm = p.Number("placement_sigma_mm", c.placement_sigma_mm, 0.0, 50.0);
  c.placement_sigma_deg = p.Number("placement_sigma_deg", c.placement_sigma_deg, 0.0, 45.0);
  c.seed = static_cast<uint64_t>(p.Int("seed", 1, 0, 1 << 30));
  c.far_view_tilt_deg = p.Number("far_view_tilt_deg", c.far_view_tilt_deg, 0.0, 60.0);
  const Reader n = root.Object("noise");
  n.Known({"robot_translation_sigma_mm", "robot_rotation_sigma_deg", "turntable_offset_deg", "turntable_sigma_deg"});
  c.robot_translation_sigma_mm = n.Number("robot_translation_sigma_mm", c.robot_translation_sigma_mm, 0.0, 10.0);
  c.robot_rotation_sigma_deg = n.Number("robot_rotation_sigma_deg", c.robot_rotation_sigma_deg, 0.0, 5.0);
  c.turntable_offset_deg = n.Number("turntable_offset_deg", c.turntable_offset_deg, -180.0, 180.0);
  c.turntable_sigma_deg = n.Number("turntable_sigma_deg", c.turntable_sigma_deg, 0.0, 5.0);
  const Reader s = root.Object("sensors");
  s.Known({"hand_mode", "hand_stereo"});
  D435ModeFromName(s.String("hand_mode", D435ModeName(c.hand_mode), {"320x240", "424x240", "640x480", "848x480"}), &c.hand_mode);
  c.hand_stereo = s.Mode("hand_stereo", c.hand_stereo);
  c.calibration = root.String("calibration", c.calibration);
  if (c.calibration.empty()) root.Fail("calibration", "expected a calibration folder or \"nominal\"");
  const Reader d = root.Object("detector");
  d.Known({"model", "min_score"});
  c.detector_model = d.String("model", "");
  c.detector_min_score = d.Number("min_score", c.detector_min_score, 0.0, 1.0);

  const Reader def = root.Object("defaults");
  def.Known({"repeats", "step_stride", "quick_repeats", "quick_step_stride"});
  SamplingDefaults sd;
  sd.repeats = def.Int("repeats", sd.repeats, 1, 1000);
  sd.step_stride = def.Int("step_stride", sd.step_stride, 1, 1000);
  sd.quick_repeats = def.Int("quick_repeats", sd.quick_repeats, 1, 1000);
  sd.quick_step_stride = def.Int("quick_step_stride", sd.quick_step_stride, 1, 1000);

  if (!root.Has("configurations") || !root.At("configurations").is_array() || root.At("configurations").empty())
    root.Fail("configurations", "expected a non-empty array of configurations");
  const Json& cs = root.At("configurations");
  for (size_t i = 0; i < cs.size(); ++i)
    c.configurations.push_back(ReadConfiguration(Reader(cs[i], name, "configurations[" + std::to_string(i) + "]"), sd));

  if (root.Has("curve")) ExpandCurve(root, sd, &c);
  if (root.Has("estimators")) ExpandEstimators(root, sd, &c);
  if (const std::string e = c.Check(); !e.empty()) ThrowError(name, "", e);
  c.hash = SweepConfigHash(c);
  return c;
}

std::string SweepConfigHash(const SweepConfig& config) {
  char hex[32];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(Fnv1a(CanonicalJson(config))));
  return hex;
}

SweepConfig ReadSweepConfig(const std::string& path) {
  Require(FileExists(path), path, "", "no such sweep config");
  return ParseSweepConfig(ReadFileToString(path), path);
}

}  // namespace dlppf
