// JSON and Markdown renderings of an EvalReport (scoring.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "datasets/bop_dataset.h"
#include "datasets/json_util.h"
#include "eval/scoring.h"
#include "src/core/error.h"
#include "src/core/format.h"
#include "src/core/file_io.h"

namespace dlppf {

std::string ReportJson(const EvalReport& r) {
  using Json = nlohmann::ordered_json;
  Json j;
  j["dataset"] = r.dataset;
  j["split"] = r.split;
  j["num_targets"] = r.num_targets;
  j["num_estimates"] = r.num_estimates;
  Json tpo = Json::object();
  for (const auto& [obj, n] : r.targets_per_object) tpo[std::to_string(obj)] = n;
  j["targets_per_object"] = tpo;
  Json metrics = Json::object();
  for (const MetricScore& m : r.metrics) {
    Json per = Json::object();
    for (const auto& [obj, v] : m.recall_per_object) per[std::to_string(obj)] = v;
    double mean_of_objects = 0.0;
    for (const auto& kv : m.recall_per_object) mean_of_objects += kv.second / m.recall_per_object.size();
    metrics[m.name] = {{"recall", m.recall}, {"recall_is", "mean over all targets (BOP's)"},
                       {"mean_over_objects", mean_of_objects}, {"thresholds", m.thresholds},
                       {"recall_per_threshold", m.recall_per_threshold}, {"recall_per_object", per}};
  }
  j["metrics"] = metrics;
  if (r.ar) j["AR"] = *r.ar;
  Json samples = Json::array();
  for (const SampleErrors& s : r.samples) {
    Json e = {{"scene_id", s.scene_id}, {"im_id", s.im_id}, {"obj_id", s.obj_id}, {"gt_index", s.gt_index},
              {"score", s.score}, {"te_mm", s.te_mm}, {"re_deg", s.re_deg},
              {"te_axis_mm", {s.te_axis_mm.x(), s.te_axis_mm.y(), s.te_axis_mm.z()}},
              {"re_axis_deg", {s.re_axis_deg.x(), s.re_axis_deg.y(), s.re_axis_deg.z()}}};
    for (const auto& [k, v] : s.errors) e[k] = v;
    if (!s.vsd.empty()) e["vsd"] = s.vsd;
    samples.push_back(e);
  }
  j["samples"] = samples;
  return j.dump(1) + "\n";
}

std::string ReportMarkdown(const EvalReport& r, bool per_object, const std::map<int, std::string>& names) {
  auto label = [](const std::string& m) -> std::string {
    if (m == "5cm5deg") return "5cm5°";
    if (m == "3cm3deg") return "3cm3°";
    if (m == "add") return "ADD (0.1d)";
    if (m == "adds") return "ADD-S (0.1d)";
    if (m == "add-s") return "ADD(-S) (0.1d)";
    if (m == "vsd") return "AR_VSD";
    if (m == "mssd") return "AR_MSSD";
    if (m == "mspd") return "AR_MSPD";
    return m;
  };
  std::string s = "| Metric (%) |";
  std::string sep = "|---|";
  for (const auto& kv : r.targets_per_object) {
    if (!per_object) break;
    auto it = names.find(kv.first);
    s += " " + (it != names.end() ? it->second : "obj_" + Id6(kv.first)) + " |";
    sep += "---:|";
  }
  s += " Average |\n" + sep + "---:|\n";
  char buf[32];
  for (const MetricScore& m : r.metrics) {
    s += "| " + label(m.name) + " |";
    double sum = 0;
    for (const auto& kv : r.targets_per_object) {
      const auto it = m.recall_per_object.find(kv.first);
      const double v = it == m.recall_per_object.end() ? 0.0 : it->second;
      sum += v;
      if (!per_object) continue;
      std::snprintf(buf, sizeof(buf), " %.2f |", 100.0 * v);
      s += buf;
    }
    std::snprintf(buf, sizeof(buf), " %.2f |\n", r.targets_per_object.empty() ? 0.0 : 100.0 * sum / r.targets_per_object.size());
    s += buf;
  }
  s += "\nAverage: the mean of the per-object recalls (the paper's Table 3 average). The JSON's \"recall\" and\n"
       "BOP's AR are means over all targets, so objects with more targets weigh more there.\n";
  if (r.ar) {
    std::snprintf(buf, sizeof(buf), "%.4f", *r.ar);
    s += "\nAR (BOP19, mean of AR_VSD, AR_MSSD, AR_MSPD over all targets): " + std::string(buf) + "\n";
  }
  return s;
}

namespace {

// A float as Python's json.dumps writes it (repr; inf as Infinity).
std::string PyFloat(double v) {
  if (std::isinf(v)) return v > 0 ? "Infinity" : "-Infinity";
  return json_util::FormatDouble(v);
}

// One record as json.dumps(record, sort_keys=True): keys in alphabetical order, the gt ids (Python ints)
// in numeric order.
std::string RecordLine(const BopErrorRecord& r, const std::string& type, int vsd_index) {
  std::string errors = "{", visib = "{";
  for (const auto& [gt_id, by_type] : r.errors) {
    const auto it = by_type.find(type);
    if (it == by_type.end()) continue;
    std::string values = "[";
    if (vsd_index >= 0) {
      values += PyFloat(it->second.at(vsd_index));
    } else {
      for (size_t k = 0; k < it->second.size(); ++k) values += (k ? ", " : "") + PyFloat(it->second[k]);
    }
    errors += (errors.size() > 1 ? ", \"" : "\"") + std::to_string(gt_id) + "\": " + values + "]";
  }
  for (const auto& [gt_id, f] : r.gt_visib_fracts)
    visib += (visib.size() > 1 ? ", \"" : "\"") + std::to_string(gt_id) + "\": " + PyFloat(f);
  return "{\"errors\": " + errors + "}, \"est_id\": " + std::to_string(r.est_id) + ", \"gt_visib_fracts\": " + visib +
         "}, \"im_id\": " + std::to_string(r.im_id) + ", \"obj_id\": " + std::to_string(r.obj_id) +
         ", \"scene_id\": " + std::to_string(r.scene_id) + ", \"score\": " + PyFloat(r.score) + "}";
}

}  // namespace

void WriteBopErrors(const EvalReport& report, const std::string& dir) {
  namespace fs = std::filesystem;
  // (folder name, error type, vsd tau index or -1)
  std::vector<std::tuple<std::string, std::string, int>> kinds;
  std::map<std::string, bool> present;
  for (const BopErrorRecord& r : report.bop_errors)
    for (const auto& kv : r.errors)
      for (const auto& tv : kv.second) present[tv.first] = true;
  for (const char* type : {"re", "te", "rete", "add", "adi", "mssd", "mspd"})
    if (present.count(type)) kinds.emplace_back(std::string("error=") + type + "_ntop=-1", type, -1);
  if (present.count("vsd")) {
    for (size_t k = 0; k < report.vsd_taus.size(); ++k)
      kinds.emplace_back("error=vsd_ntop=-1_delta=" + FormatFixed(report.vsd_delta_mm, 3) + "_tau=" + FormatFixed(report.vsd_taus[k], 3),
                         "vsd", static_cast<int>(k));
  }
  // Staged beside DIR and renamed into place, so a failure leaves no half-written folder.
  const fs::path out(dir), staging(dir + ".partial");
  std::error_code ec;
  if (fs::exists(out)) {
    for (const auto& entry : fs::directory_iterator(out))
      if (!entry.is_directory() || entry.path().filename().string().rfind("error=", 0) != 0)
        ThrowError(dir, "--bop-errors", "exists and holds " + entry.path().filename().string() +
                   ", not only error=* folders: refusing to replace it");
  }
  fs::remove_all(staging, ec);
  std::map<int, std::vector<const BopErrorRecord*>> by_scene;
  for (const BopErrorRecord& r : report.bop_errors) by_scene[r.scene_id].push_back(&r);
  for (const auto& [folder, type, vsd_index] : kinds) {
    for (const auto& [scene_id, records] : by_scene) {
      std::string text = "[\n";
      for (size_t i = 0; i < records.size(); ++i)
        text += "  " + RecordLine(*records[i], type, vsd_index) + (i + 1 < records.size() ? ",\n" : "\n");
      text += "]";
      char name[64];
      std::snprintf(name, sizeof(name), "errors_%06d.json", scene_id);
      const fs::path path = staging / folder / name;
      fs::create_directories(path.parent_path());
      WriteFileAtomic(path.string(), text);
    }
  }
  fs::create_directories(staging);
  fs::remove_all(out, ec);
  fs::rename(staging, out, ec);
  if (ec) ThrowError(dir, "--bop-errors", "cannot move " + staging.string() + " into place: " + ec.message());
}

}  // namespace dlppf
