// dlppf vis: estimated poses over the images (eval/vis.h).
#include <cstdio>
#include <string>
#include <vector>

#include "datasets/results.h"
#include "eval/vis.h"
#include "src/core/error.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf vis --dataset DIR --split S --results FILE.csv --out DIR [--max-images 50] [--top-n 1]\n"
    "                 [--no-gt]\n\n"
    "Draws a results file's estimates over the split's images, as bop_toolkit's vis_est_poses.py shows\n"
    "them: each estimate's model rendered at its pose with the image's K (bop_toolkit's pixel centres),\n"
    "tinted and outlined in its own colour over the dimmed image, the GT's outline in white, and a legend\n"
    "of object, score and colour. One PNG per image with estimates, in (scene, image) order:\n"
    "DIR/<split>_<scene>_<im>.png.\n\n"
    "  --max-images N  images drawn (default 50)\n"
    "  --top-n N       per object and image, the N best-scored estimates (default 1; 0: all)\n"
    "  --no-gt         no GT outline\n";

}  // namespace

int RunVis(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const Args a(argv, {"dataset", "split", "results", "out", "max-images", "top-n"}, {"no-gt"});
  VisOptions o;
  o.max_images = a.Int("max-images", o.max_images);
  o.top_n = a.Int("top-n", o.top_n);
  o.draw_gt = !a.Flag("no-gt");
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "--max-images/--top-n", e);
  const std::string dataset = a.RequiredString("dataset"), split = a.RequiredString("split");
  const std::vector<PoseEstimate> results = ReadBopResults(a.RequiredString("results"));
  if (results.empty()) ThrowError(a.RequiredString("results"), "", "no estimates to draw");
  const VisSummary s = WriteEstimateVisualisations(dataset, split, results, a.RequiredString("out"), o);
  std::printf("dlppf vis: %d estimates on %d images -> %s\n", s.estimates, s.images, a.RequiredString("out").c_str());
  return 0;
}

}  // namespace dlppf
