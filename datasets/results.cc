#include "datasets/results.h"

#include <array>
#include <cmath>
#include <cstdlib>
#include <algorithm>
#include <map>
#include <tuple>
#include <sstream>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/json_util.h"
#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace ju = json_util;
using ju::Json;

namespace {

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

double ParseDouble(const std::string& tok, const std::string& file, const std::string& field) {
  const char* b = tok.c_str();
  while (*b == ' ') ++b;
  char* end = nullptr;
  const double v = std::strtod(b, &end);
  while (end && *end == ' ') ++end;
  if (end == b || *end != '\0') ThrowError(file, field, "expected a number, got '" + tok.substr(0, 32) + "'");
  if (!std::isfinite(v)) ThrowError(file, field, "expected a finite number");
  return v;
}

int ParseInt(const std::string& tok, const std::string& file, const std::string& field) {
  const double v = ParseDouble(tok, file, field);
  if (v != std::floor(v) || std::abs(v) > 2147483647.0) ThrowError(file, field, "expected an integer, got '" + tok + "'");
  return static_cast<int>(v);
}

std::vector<double> ParseList(const std::string& tok, size_t n, const std::string& file, const std::string& field) {
  std::istringstream ss(tok);
  std::vector<double> v;
  for (std::string s; ss >> s;) v.push_back(ParseDouble(s, file, field));
  if (v.size() != n) {
    ThrowError(file, field, "expected " + std::to_string(n) + " space-separated numbers, got " + std::to_string(v.size()));
  }
  return v;
}

// Same time (within 1 ms) for all entries of one (scene, image): inout.check_consistent_timings.
void CheckTiming(std::map<std::pair<int, int>, double>* times, int scene_id, int im_id, double t,
                 const std::string& file, const std::string& field) {
  auto [it, inserted] = times->emplace(std::make_pair(scene_id, im_id), t);
  if (!inserted && std::abs(it->second - t) > 0.001) {
    ThrowError(file, field, "time " + ju::FormatDouble(t) + " differs from " + ju::FormatDouble(it->second) +
                                " given earlier for scene " + std::to_string(scene_id) + " image " +
                                std::to_string(im_id) + " (all estimates of an image must share its time)");
  }
}

// The column of each BOP19 field (kColumns order) from a header line: every field exactly once, in
// any order; a missing, unknown or repeated name is an error.
std::array<size_t, 7> ColumnsFromHeader(const std::string& header, const std::string& file) {
  static const std::array<const char*, 7> kColumns = {"scene_id", "im_id", "obj_id", "score", "R", "t", "time"};
  const std::vector<std::string> names = Split(header, ',');
  std::array<size_t, 7> column;
  column.fill(names.size());
  for (size_t c = 0; c < names.size(); ++c) {
    const size_t b = names[c].find_first_not_of(" \t"), e = names[c].find_last_not_of(" \t");
    const std::string n = b == std::string::npos ? "" : names[c].substr(b, e - b + 1);
    size_t k = 0;
    while (k < kColumns.size() && n != kColumns[k]) ++k;
    if (k == kColumns.size()) {
      ThrowError(file, "line 1 (header)", "unknown column '" + n.substr(0, 32) +
                                              "', expected the columns scene_id,im_id,obj_id,score,R,t,time");
    }
    if (column[k] != names.size()) ThrowError(file, "line 1 (header)", "column '" + n + "' given twice");
    column[k] = c;
  }
  for (size_t k = 0; k < kColumns.size(); ++k) {
    if (column[k] == names.size()) {
      ThrowError(file, "line 1 (header)", std::string("missing column '") + kColumns[k] +
                                              "', expected the columns scene_id,im_id,obj_id,score,R,t,time");
    }
  }
  return column;
}

}  // namespace

std::vector<PoseEstimate> ParseBopResults(const std::string& text, const std::string& name) {
  std::vector<PoseEstimate> out;
  std::map<std::pair<int, int>, double> times;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  // BOP's column order unless the header says otherwise. bop_toolkit (inout.load_bop_results) skips only
  // the exact BOP19 header and reads by position; a header with the same names in another order is read
  // here by name rather than by position (which would score scene ids as image ids).
  std::array<size_t, 7> col = {0, 1, 2, 3, 4, 5, 6};
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1 && line.find("scene_id") != std::string::npos) {
      col = ColumnsFromHeader(line, name);
      continue;
    }
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string where = "line " + std::to_string(line_no);
    const std::vector<std::string> f = Split(line, ',');
    if (f.size() != 7) {
      ThrowError(name, where, "expected 7 comma-separated fields (scene_id,im_id,obj_id,score,R,t,time), got " +
                                  std::to_string(f.size()));
    }
    PoseEstimate e;
    e.scene_id = ParseInt(f[col[0]], name, where + " scene_id");
    e.im_id = ParseInt(f[col[1]], name, where + " im_id");
    e.obj_id = ParseInt(f[col[2]], name, where + " obj_id");
    e.score = ParseDouble(f[col[3]], name, where + " score");
    const std::vector<double> R = ParseList(f[col[4]], 9, name, where + " R");
    e.R << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
    if (!IsRotation(e.R, 1e-3)) ThrowError(name, where + " R", "not a rotation matrix (R^T R != I within 1e-3 or det <= 0)");
    const std::vector<double> t = ParseList(f[col[5]], 3, name, where + " t");
    e.t = Eigen::Vector3d(t[0], t[1], t[2]);
    e.time = ParseDouble(f[col[6]], name, where + " time");
    CheckTiming(&times, e.scene_id, e.im_id, e.time, name, where + " time");
    out.push_back(e);
  }
  return out;
}

std::vector<PoseEstimate> ReadBopResults(const std::string& path) {
  return ParseBopResults(ReadFileToString(path), path);
}

bool ParseBopResultName(const std::string& path, BopResultName* name, std::string* why) {
  // inout.parse_result_filename: the base name up to its first '.', split at '_' (method, then
  // dataset-split[-type]; any further parts are an optional id) and the second part at '-'.
  const size_t slash = path.find_last_of('/');
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  const size_t dot = base.find('.');
  const std::string result_name = base.substr(0, dot);
  BopResultName n;
  n.ext = dot == std::string::npos ? "" : base.substr(dot + 1);
  const std::vector<std::string> info = Split(result_name, '_');
  const std::string expected = "expected METHOD_DATASET-SPLIT[-SPLITTYPE].csv (bop_toolkit's result file names)";
  if (info.size() < 2 || info[0].empty()) {
    if (why) *why = "'" + base + "' has no '_' between method and dataset: " + expected;
    return false;
  }
  const std::vector<std::string> d = Split(info[1], '-');
  if (d.size() < 2 || d[0].empty() || d[1].empty()) {
    if (why) *why = "'" + base + "' has no DATASET-SPLIT after the method: " + expected;
    return false;
  }
  n.method = info[0];
  n.dataset = d[0];
  n.split = d[1];
  n.split_type = d.size() > 2 ? d[2] : "";
  if (name) *name = n;
  return true;
}

ResultsCheck CheckBopResults(const std::string& path, const ResultsCheckOptions& opt) {
  ResultsCheck c;
  const std::vector<PoseEstimate> results = ReadBopResults(path);
  if (results.empty()) ThrowError(path, "", "no estimates (bop_toolkit: \"Empty results\")");
  std::map<std::pair<int, int>, bool> image_timed;
  std::map<int, int> objects;
  for (const PoseEstimate& e : results) {
    image_timed[{e.scene_id, e.im_id}] = e.time >= 0;
    ++objects[e.obj_id];
  }
  c.estimates = results.size();
  c.images = image_timed.size();
  c.objects = objects.size();
  for (const auto& kv : image_timed) c.images_without_time += !kv.second;
  c.name_parses = ParseBopResultName(path, &c.name, &c.name_problem);
  if (opt.dataset_dir.empty()) return c;
  const BopPaths paths(opt.dataset_dir);
  c.split = !opt.split.empty() ? opt.split : c.name_parses ? c.name.SplitFolder() : "";
  if (c.split.empty()) ThrowError(path, "--split", "the file name gives no split (" + c.name_problem + "); pass --split");
  paths.RequireSplit(c.split);
  const std::string targets_path = !opt.targets_file.empty() ? opt.targets_file : paths.FindTestTargets(c.split);
  if (targets_path.empty()) ThrowError(opt.dataset_dir, "targets", "no test_targets_bop19 file for split '" + c.split + "'; pass --targets");
  std::map<std::tuple<int, int, int>, int> estimated;
  for (const PoseEstimate& e : results) ++estimated[{e.scene_id, e.im_id, e.obj_id}];
  std::map<std::tuple<int, int, int>, int> targets;
  for (const TestTarget& t : ReadTestTargets(targets_path)) {
    targets[{t.scene_id, t.im_id, t.obj_id}] += t.inst_count;
    c.target_instances += t.inst_count;
  }
  for (const auto& [key, instances] : targets) {
    const auto it = estimated.find(key);
    if (it != estimated.end()) c.targets_estimated += std::min(instances, it->second);
  }
  for (const auto& [key, n] : estimated) {
    if (!targets.count(key)) c.estimates_of_no_target += n;
  }
  return c;
}

std::string SerializeBopResults(const std::vector<PoseEstimate>& results) {
  std::string s = "scene_id,im_id,obj_id,score,R,t,time";
  for (const PoseEstimate& e : results) {
    if (!e.R.allFinite() || !e.t.allFinite() || !std::isfinite(e.score) || !std::isfinite(e.time)) {
      ThrowError("", "estimate scene " + std::to_string(e.scene_id) + " image " + std::to_string(e.im_id),
                 "non-finite value");
    }
    s += "\n" + std::to_string(e.scene_id) + "," + std::to_string(e.im_id) + "," + std::to_string(e.obj_id) + "," +
         ju::FormatDouble(e.score) + ",";
    for (int k = 0; k < 9; ++k) s += (k ? " " : "") + ju::FormatDouble(e.R(k / 3, k % 3));
    s += ",";
    for (int k = 0; k < 3; ++k) s += (k ? " " : "") + ju::FormatDouble(e.t[k]);
    s += "," + ju::FormatDouble(e.time);
  }
  return s;  // bop_toolkit joins lines with "\n" and writes no trailing newline
}

void WriteBopResults(const std::string& path, const std::vector<PoseEstimate>& results) {
  WriteSerializedAtomic(path, [&]() { return SerializeBopResults(results); });
}

// ---------------------------------------------------------------------------------------------------
// RLE

Rle MaskToRle(const MaskImage& mask) {
  Rle rle;
  rle.height = mask.height;
  rle.width = mask.width;
  bool value = false;
  uint32_t run = 0;
  for (int x = 0; x < mask.width; ++x) {
    for (int y = 0; y < mask.height; ++y) {  // column-major (Fortran) order
      const bool v = mask.at(x, y) != 0;
      if (v != value) {
        rle.counts.push_back(run);
        run = 0;
        value = v;
      }
      ++run;
    }
  }
  rle.counts.push_back(run);
  return rle;
}

MaskImage RleToMask(const Rle& rle) {
  if (rle.height < 0 || rle.width < 0) ThrowError("", "segmentation.size", "negative size");
  uint64_t total = 0;
  for (uint32_t c : rle.counts) total += c;
  const uint64_t n = static_cast<uint64_t>(rle.height) * rle.width;
  if (total != n) {
    ThrowError("", "segmentation.counts", "runs sum to " + std::to_string(total) + ", expected height*width = " + std::to_string(n));
  }
  MaskImage mask(rle.width, rle.height);
  uint64_t pos = 0;
  bool value = false;
  for (uint32_t c : rle.counts) {
    for (uint32_t k = 0; k < c; ++k, ++pos) {
      if (value) mask.at(static_cast<int>(pos / rle.height), static_cast<int>(pos % rle.height)) = 255;
    }
    value = !value;
  }
  return mask;
}

int64_t RleArea(const Rle& rle) {
  int64_t area = 0;
  for (size_t i = 1; i < rle.counts.size(); i += 2) area += rle.counts[i];
  return area;
}

// ---------------------------------------------------------------------------------------------------
// detections JSON

std::vector<Detection2D> ParseDetections(const std::string& text, const std::string& name) {
  const Json j = ju::ParseString(text, name);
  if (!j.is_array()) ThrowError(name, "", "expected a list of detections");
  std::vector<Detection2D> out;
  std::map<std::pair<int, int>, double> times;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string f = "[" + std::to_string(i) + "]";
    const Json& e = j[i];
    if (!e.is_object()) ThrowError(name, f, "expected an object");
    Detection2D d;
    auto int_field = [&](const char* key) {
      const Json& v = ju::Member(e, key, name, f);
      if (!v.is_number_integer()) ThrowError(name, f + "." + key, std::string("expected an integer, got ") + v.type_name());
      return ju::Int(v, name, f + "." + key);
    };
    d.scene_id = int_field("scene_id");
    d.image_id = int_field("image_id");
    d.category_id = int_field("category_id");
    d.score = ju::Number(ju::Member(e, "score", name, f), name, f + ".score");
    const std::vector<double> bb = ju::Numbers(ju::Member(e, "bbox", name, f), 4, name, f + ".bbox");
    Require(bb[2] >= 0 && bb[3] >= 0, name, f + ".bbox", "width and height must be non-negative");
    d.bbox = {bb[0], bb[1], bb[2], bb[3]};
    if (e.contains("time")) {
      d.time = ju::Number(e["time"], name, f + ".time");
      CheckTiming(&times, d.scene_id, d.image_id, d.time, name, f + ".time");
    }
    if (e.contains("segmentation") && !e["segmentation"].is_null()) {
      const Json& s = e["segmentation"];
      const std::string fs = f + ".segmentation";
      if (!s.is_object()) ThrowError(name, fs, "expected {counts, size}");
      const std::vector<double> size = ju::Numbers(ju::Member(s, "size", name, fs), 2, name, fs + ".size");
      // Checked before the cast (a double beyond int's range is undefined to cast; found by fuzzing).
      // 100 megapixels bound the mask a file this small can make the reader allocate.
      Require(size[0] >= 1 && size[1] >= 1 && size[0] * size[1] <= 1e8 && size[0] == std::floor(size[0]) &&
                  size[1] == std::floor(size[1]),
              name, fs + ".size", "expected [height, width] positive integers, at most 100 megapixels");
      Rle rle;
      rle.height = static_cast<int>(size[0]);
      rle.width = static_cast<int>(size[1]);
      const Json& counts = ju::Member(s, "counts", name, fs);
      if (counts.is_string()) {
        ThrowError(name, fs + ".counts", "compressed (string) RLE is not supported, expected a list of run lengths");
      }
      if (!counts.is_array()) ThrowError(name, fs + ".counts", "expected a list of run lengths");
      uint64_t total = 0;
      for (size_t k = 0; k < counts.size(); ++k) {
        const int c = ju::Int(counts[k], name, fs + ".counts[" + std::to_string(k) + "]");
        Require(c >= 0, name, fs + ".counts[" + std::to_string(k) + "]", "run lengths must be non-negative");
        rle.counts.push_back(static_cast<uint32_t>(c));
        total += static_cast<uint32_t>(c);
      }
      if (total != static_cast<uint64_t>(rle.height) * rle.width) {
        ThrowError(name, fs + ".counts", "runs sum to " + std::to_string(total) + ", expected height*width = " +
                                            std::to_string(static_cast<uint64_t>(rle.height) * rle.width));
      }
      d.segmentation = rle;
    }
    out.push_back(d);
  }
  return out;
}

std::vector<Detection2D> ReadDetections(const std::string& path) {
  return ParseDetections(ReadFileToString(path), path);
}

std::string SerializeDetections(const std::vector<Detection2D>& dets) {
  Json j = Json::array();
  for (const Detection2D& d : dets) {
    Json e = Json::object();
    e["scene_id"] = d.scene_id;
    e["image_id"] = d.image_id;
    e["category_id"] = d.category_id;
    e["score"] = ju::Finite(d.score, "", "score");
    e["bbox"] = Json::array();
    for (double v : d.bbox) e["bbox"].push_back(ju::Finite(v, "", "bbox"));
    // A negative time is BOP's "unknown": left out, as it was read (a detection without "time"), so a
    // file mixing timed and untimed detections of one image reads back (found by fuzzing).
    if (d.time >= 0) e["time"] = ju::Finite(d.time, "", "time");
    if (d.segmentation) {
      e["segmentation"] = {{"counts", d.segmentation->counts},
                           {"size", {d.segmentation->height, d.segmentation->width}}};
    }
    j.push_back(e);
  }
  return ju::DumpBop(j);
}

void WriteDetections(const std::string& path, const std::vector<Detection2D>& detections) {
  WriteSerializedAtomic(path, [&]() { return SerializeDetections(detections); });
}

}  // namespace dlppf
