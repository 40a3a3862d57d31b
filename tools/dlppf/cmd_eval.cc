// dlppf eval
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "datasets/objects/object_set.h"
#include "datasets/results.h"
#include "eval/scoring.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf eval --dataset DIR --split S --results FILE.csv --out REPORT.json\n"
    "                  [--metrics 5cm5deg,3cm3deg,add,adds,add-s,vsd,mssd,mspd] [--per-object]\n"
    "                  [--targets FILE] [--threads N] [--names FILE] [--bop-errors DIR]\n\n"
    "Scores BOP19 pose results (scene_id,im_id,obj_id,score,R,t,time) against a BOP split: the paper's\n"
    "n-cm-n-degree and ADD(-S) rates and BOP's VSD, MSSD, MSPD recalls and AR, with bop_toolkit's\n"
    "matching. Writes REPORT.json (scores, per-object recalls, every estimate's errors) and REPORT.md\n"
    "(the paper's Table 3 layout), and prints the table. The results file is validated first.\n\n"
    "  --metrics LIST   metrics to compute (default: all)\n"
    "  --per-object     one column per object (default: only the Average column)\n"
    "  --targets FILE   targets (default: test_targets_bop19_<split>.json, test_targets_bop19.json, or\n"
    "                   every GT instance with visib_fract >= 0.1)\n"
    "  --threads N      worker threads (default: all cores)\n"
    "  --names FILE     object names for the report, JSON {\"1\": \"ape\", ...} (default: dlppf's own\n"
    "                   datasets' names from their rig.json; any other dataset's objects are obj_XXXXXX)\n"
    "  --bop-errors DIR every estimate's errors against every GT instance of its object, in the layout of\n"
    "                   bop_toolkit's eval_calc_errors.py (DIR/error=<type>_ntop=-1.../errors_<scene>.json)\n";

}  // namespace

int RunEval(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const Args a(argv, {"dataset", "split", "results", "out", "metrics", "targets", "threads", "names", "bop-errors"}, {"per-object"});
  EvalOptions o;
  const std::string dataset = a.RequiredString("dataset");
  const std::string split = a.RequiredString("split");
  const std::string results_path = a.RequiredString("results");
  const std::string out = a.RequiredString("out");
  if (!DirectoryExists(dataset)) ThrowError(dataset, "--dataset", "not a directory");
  if (a.Has("metrics")) {
    o.metrics.clear();
    std::stringstream ss(a.String("metrics", ""));
    for (std::string m; std::getline(ss, m, ',');) o.metrics.push_back(m);
  }
  o.targets_file = a.String("targets", "");
  const double threads = a.Double("threads", 0);
  if (threads < 0 || threads > 256 || threads != static_cast<int>(threads)) ThrowError("", "--threads", "expected an integer in [0, 256]");
  o.threads = static_cast<int>(threads);
  const std::string problem = o.Check();
  if (!problem.empty()) ThrowError("", "--metrics", problem);
  const std::vector<PoseEstimate> results = ReadBopResults(results_path);
  const EvalReport report = EvaluatePoses(dataset, split, results, o);
  const std::map<int, std::string> names = DatasetObjectNames(dataset, a.String("names", ""));
  const std::string md = ReportMarkdown(report, a.Flag("per-object"), names);
  std::filesystem::path md_path(out);
  md_path.replace_extension(".md");
  if (a.Has("bop-errors")) WriteBopErrors(report, a.String("bop-errors", ""));  // first: it may refuse DIR
  WriteFileAtomic(out, ReportJson(report));
  WriteFileAtomic(md_path.string(), md);
  std::printf("%s\n%zu targets, %zu estimates, %.2f s; wrote %s and %s\n", md.c_str(), report.num_targets,
              report.num_estimates, report.seconds, out.c_str(), md_path.string().c_str());
  return 0;
}

}  // namespace dlppf
