// dlppf results from-gt
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <tuple>
#include <cstdio>
#include <string>
#include <vector>

#include "datasets/results.h"
#include "eval/gt_results.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf results from-gt --dataset DIR --split S --out FILE.csv [--translation MM] [--rotation DEG]\n"
    "                             [--targets FILE] [--seed S]\n\n"
    "Writes a BOP19 results file made of the split's GT poses (one estimate per visible target instance),\n"
    "optionally each moved by exactly --translation mm along a random direction and turned by exactly\n"
    "--rotation degrees about a random axis: an end-to-end check of `dlppf eval`.\n\n"
    "usage: dlppf results merge --out FILE.csv SHARD.csv...\n\n"
    "Joins the results of `dlppf estimate --shard K/N` (each with its SHARD.csv.shard.json): every shard of\n"
    "one N exactly once, all of the same dataset, split, method and crop; the rows in (scene, image, object)\n"
    "order, the order of a single run over BOP's sorted targets.\n";

// dlppf results merge --out FILE SHARD...
int Merge(const std::vector<std::string>& argv) {
  std::string out;
  std::vector<std::string> files;
  for (size_t i = 1; i < argv.size(); ++i) {
    if (argv[i] == "--out") {
      if (i + 1 >= argv.size()) ThrowError("", "--out", "expected a file");
      out = argv[++i];
    } else if (argv[i].rfind("--", 0) == 0) {
      ThrowError("", argv[i], "unknown option (expected --out FILE and the shards' files)");
    } else {
      files.push_back(argv[i]);
    }
  }
  if (out.empty()) ThrowError("", "--out", "required");
  if (files.empty()) ThrowError("", "shards", "give the shards' results files");
  int n = -1;
  nlohmann::json first;
  std::map<int, std::string> seen;
  std::vector<PoseEstimate> all;
  for (const std::string& f : files) {
    const std::string side_path = f + ".shard.json";
    if (!FileExists(side_path)) ThrowError(side_path, "", "missing: not written by dlppf estimate --shard");
    nlohmann::json side;
    try {
      side = nlohmann::json::parse(ReadFileToString(side_path));
    } catch (const std::exception& e) {
      ThrowError(side_path, "", std::string("not JSON: ") + e.what());
    }
    if (side.value("format", "") != "dlppf-results-shard-1" || !side.contains("shard") || !side["shard"].is_array() ||
        side["shard"].size() != 2)
      ThrowError(side_path, "format", "expected dlppf-results-shard-1 with shard [k, n]");
    const int k = side["shard"][0].get<int>(), nn = side["shard"][1].get<int>();
    if (n < 0) {
      n = nn;
      first = side;
    }
    if (nn != n) ThrowError(side_path, "shard", "a shard of " + std::to_string(nn) + ", the first of " + std::to_string(n));
    for (const char* key : {"dataset", "split", "method", "crop", "targets", "detections"})
      if (side.value(key, "") != first.value(key, ""))
        ThrowError(side_path, key, "'" + side.value(key, "") + "', the first shard's is '" + first.value(key, "") + "'");
    const auto dup = seen.find(k);
    if (dup != seen.end()) ThrowError(side_path, "shard", std::to_string(k) + "/" + std::to_string(n) + " given twice (also " + dup->second + ")");
    seen[k] = f;
    for (const PoseEstimate& e : ReadBopResults(f)) all.push_back(e);
  }
  for (int k = 0; k < n; ++k)
    if (!seen.count(k)) ThrowError("", "shards", "shard " + std::to_string(k) + "/" + std::to_string(n) + " is missing");
  std::stable_sort(all.begin(), all.end(), [](const PoseEstimate& a, const PoseEstimate& b) {
    return std::tie(a.scene_id, a.im_id, a.obj_id) < std::tie(b.scene_id, b.im_id, b.obj_id);
  });
  WriteBopResults(out, all);
  std::printf("merged %zu shards, %zu estimates into %s\n", seen.size(), all.size(), out.c_str());
  return 0;
}

}  // namespace

int RunResults(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] == "merge") return Merge(argv);
  if (argv[0] != "from-gt") ThrowError("", argv[0], "unknown results action, expected from-gt or merge");
  const Args a(rest, {"dataset", "split", "out", "translation", "rotation", "targets", "seed"}, {});
  GtResultsOptions o;
  o.translation_mm = a.Double("translation", 0.0);
  o.rotation_deg = a.Double("rotation", 0.0);
  o.targets_file = a.String("targets", "");
  const double seed = a.Double("seed", 1);
  if (seed < 0 || seed != std::floor(seed)) ThrowError("", "--seed", "expected a non-negative integer");
  o.seed = static_cast<uint64_t>(seed);
  const std::string problem = o.Check();
  if (!problem.empty()) ThrowError("", o.rotation_deg > 180 || o.rotation_deg < 0 ? "--rotation" : "--translation", problem);
  const std::string out = a.RequiredString("out");
  const std::vector<PoseEstimate> r = GtAsResults(a.RequiredString("dataset"), a.RequiredString("split"), o);
  WriteBopResults(out, r);
  std::printf("wrote %zu estimates to %s\n", r.size(), out.c_str());
  return 0;
}

}  // namespace dlppf
