// JSON and Markdown renderings of an EvalReport (scoring.h).
#include <cstdio>
#include <nlohmann/json.hpp>

#include "eval/scoring.h"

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
    metrics[m.name] = {{"recall", m.recall}, {"thresholds", m.thresholds},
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
    s += " " + (it != names.end() ? it->second : std::to_string(kv.first)) + " |";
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
  if (r.ar) {
    std::snprintf(buf, sizeof(buf), "%.4f", *r.ar);
    s += "\nAR (BOP19, mean of AR_VSD, AR_MSSD, AR_MSPD over all targets): " + std::string(buf) + "\n";
  }
  return s;
}

}  // namespace dlppf
