// dlppf results from-gt | merge | check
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
    "order, the order of a single run over BOP's sorted targets.\n\n"
    "usage: dlppf results check FILE.csv [--dataset DIR [--split S] [--targets FILE]]\n\n"
    "Checks a results file by BOP's rules (bop_toolkit's check_results_bop19.py: it loads, is not empty, and\n"
    "all estimates of an image share one time; dlppf also requires R to be a rotation within 1e-3) and\n"
    "whether its name parses as bop_toolkit's METHOD_DATASET-SPLIT[-SPLITTYPE].csv, which eval_bop19_pose.py\n"
    "takes the dataset and split from. With --dataset: the split (--split, else the name's) exists, and how\n"
    "many of its targets have estimates and how many estimates are of no target (BOP ignores those).\n"
    "Exit 0 when BOP's check passes (a name or target remark is printed, not fatal), 2 with the reason when not.\n";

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

// dlppf results check FILE [--dataset DIR [--split S] [--targets FILE]]
int Check(const std::vector<std::string>& rest) {
  std::vector<std::string> options, files;
  for (size_t i = 0; i < rest.size(); ++i) {
    if (rest[i].rfind("--", 0) == 0) {
      options.push_back(rest[i]);
      if (i + 1 < rest.size()) options.push_back(rest[++i]);
    } else {
      files.push_back(rest[i]);
    }
  }
  if (files.size() != 1) ThrowError("", "results check", "expected one results file, got " + std::to_string(files.size()));
  const Args a(options, {"dataset", "split", "targets"}, {});
  ResultsCheckOptions o;
  o.dataset_dir = a.String("dataset", "");
  o.split = a.String("split", "");
  o.targets_file = a.String("targets", "");
  if (o.dataset_dir.empty() && (!o.split.empty() || !o.targets_file.empty())) {
    ThrowError("", o.split.empty() ? "--targets" : "--split", "needs --dataset");
  }
  if (!o.dataset_dir.empty() && !DirectoryExists(o.dataset_dir)) ThrowError(o.dataset_dir, "--dataset", "not a directory");
  const ResultsCheck c = CheckBopResults(files[0], o);
  std::printf("%s: BOP19 check passed: %zu estimates of %zu objects in %zu images", files[0].c_str(), c.estimates,
              c.objects, c.images);
  if (c.images_without_time) std::printf(", %zu without a time (-1: no run time reported)", c.images_without_time);
  std::printf("\n");
  if (c.name_parses) {
    std::printf("name: method '%s', dataset '%s', split '%s', split type '%s' -> split folder %s\n",
                c.name.method.c_str(), c.name.dataset.c_str(), c.name.split.c_str(),
                c.name.split_type.empty() ? "(none)" : c.name.split_type.c_str(), c.name.SplitFolder().c_str());
  } else {
    std::printf("name: %s\n", c.name_problem.c_str());
  }
  if (!o.dataset_dir.empty()) {
    std::printf("split %s: %zu of %zu target instances estimated, %zu estimates of no target\n", c.split.c_str(),
                c.targets_estimated, c.target_instances, c.estimates_of_no_target);
  }
  return 0;
}

int RunResults(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] == "merge") return Merge(argv);
  if (argv[0] == "check") return Check(rest);
  if (argv[0] != "from-gt") ThrowError("", argv[0], "unknown results action, expected from-gt, merge or check");
  const Args a(rest, {"dataset", "split", "out", "translation", "rotation", "targets", "seed"}, {});
  GtResultsOptions o;
  o.translation_mm = a.Double("translation", 0.0);
  o.rotation_deg = a.Double("rotation", 0.0);
  o.targets_file = a.String("targets", "");
  o.seed = a.Seed();
  const std::string problem = o.Check();
  if (!problem.empty()) ThrowError("", o.rotation_deg > 180 || o.rotation_deg < 0 ? "--rotation" : "--translation", problem);
  const std::string out = a.RequiredString("out");
  const std::vector<PoseEstimate> r = GtAsResults(a.RequiredString("dataset"), a.RequiredString("split"), o);
  WriteBopResults(out, r);
  std::printf("wrote %zu estimates to %s\n", r.size(), out.c_str());
  return 0;
}

}  // namespace dlppf
