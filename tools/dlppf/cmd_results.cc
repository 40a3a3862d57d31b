// dlppf results from-gt
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "datasets/results.h"
#include "eval/gt_results.h"
#include "src/core/error.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf results from-gt --dataset DIR --split S --out FILE.csv [--translation MM] [--rotation DEG]\n"
    "                             [--targets FILE] [--seed S]\n\n"
    "Writes a BOP19 results file made of the split's GT poses (one estimate per visible target instance),\n"
    "optionally each moved by exactly --translation mm along a random direction and turned by exactly\n"
    "--rotation degrees about a random axis: an end-to-end check of `dlppf eval`.\n";

}  // namespace

int RunResults(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] != "from-gt") ThrowError("", argv[0], "unknown results action, expected from-gt");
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
