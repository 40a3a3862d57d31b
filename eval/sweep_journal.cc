// The sweep's journal: a header line, then one JSON line per finished sample (SampleToJson), appended
// and synced; resumable; and the shards' journals and their assignment of samples.
#include <filesystem>
#include <fstream>

#include "eval/sweep_internal.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/pose_json.h"
#include "src/core/provenance.h"
#include "src/core/seed.h"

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

}  // namespace

SweepJournal::SweepJournal(const std::string& path, const std::string& header_line, bool resume,
                           std::map<size_t, SweepSample>* samples) {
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

void SweepJournal::Append(const std::string& line) { file_->Append(line); }

std::string JournalHeader(const SweepConfig& config, bool quick) {
  return Json({{"format", "dlppf-sweep-journal-1"}, {"config_hash", config.hash}, {"quick", quick}}).dump();
}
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

}  // namespace dlppf
