// dlppf grasp
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "datasets/objects/catalogue.h"
#include "datasets/objects/object_set.h"
#include "src/core/file_io.h"
#include "eval/grasp_trials.h"
#include "src/core/error.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"
#include "tools/dlppf/progress.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf grasp --out DIR [--objects duck,banana] [--trials 30] [--pile 5] [--seed S]\n"
    "                   [--no-bin] [--locate oracle|detector] [--detector MODEL_DIR] [--distance MM]\n"
    "                   [--images K] [--models DIR] [--force-limit N] [--gripper 2f85|suction|2f85,suction]\n"
    "                   [--pile-curve 1,3,5,8] [--quiet]\n\n"
    "Pick-and-place trials in simulation (Le et al., Section 4.3, Table 6). Each trial drops a pile of\n"
    "--pile objects (the target's class first, then the other objects in turn) into a bin on the turntable\n"
    "with Bullet, runs the pipeline on the rig's simulated cameras (top view, boxes, OoIDH, eq. 2 + min-Z,\n"
    "one-stage move to --distance mm, D435 capture, size crop, PPF with the class) on the highest instance of\n"
    "the target's class, plans a Robotiq 2F-85 grasp on the estimated pose that misses the clutter seen from\n"
    "above (else looks at the next instance, up to 3; else tries the best anyway) and carries it out on the\n"
    "true pile (approach, close with the grip force, lift 150 mm). Boxes come from the compact detector\n"
    "(--locate detector, the default: the model folder of --detector; the default model,\n"
    "which `bash tools/detector.sh` trains and prints, has the nine objects and the banana) or, the\n"
    "ablation, from each object's visible mask (--locate oracle: a perfect detector).\n"
    "Writes DIR/table6.md (with the paper's rows), failures.md (causes, drawn trials), trials.csv,\n"
    "summary.json and images/. Deterministic per --seed (default 1).\n"
    "--force-limit N: the arm stops (a protective stop; the trial fails as force_stop) when the gripper\n"
    "pushes on anything harder than N newtons (150: a UR5e-class arm's default tool force limit; default 0:\n"
    "no limit). failures.md reports how far each trial pushed the neighbours and the largest force.\n"
    "--gripper: the end effector, or both on the same piles (default 2f85). suction: a 15 mm bellows cup at\n"
    "-60 kPa on the flange (the paper's future work): planned on the estimate where its rim seals (Dex-Net 3.0's\n"
    "seal model) and the load holds with a safety factor of 2, held in Bullet until the load breaks the seal;\n"
    "failures no_seal, collision, pose_error, dropped.\n"
    "--pile-curve N1,N2,...: the trials on piles of each size (increasing; --pile is then not taken), each\n"
    "into DIR/pile_<N>/, and DIR/pile_curve.md / .csv: the success rate per size, gripper and object and\n"
    "where the paper's 90 % falls on the curve.\n"
    "--models DIR: your own objects (a models folder, dlppf objects import; --objects by their names), each\n"
    "grasped across its shorter principal axes (the duck's and banana's grasps are designed), boxes oracle\n"
    "unless --locate detector names a model trained on them (bash tools/detector.sh --models DIR).\n";

int Integer(const Args& a, const char* name, double fallback, double lo, double hi) {
  const double v = a.Double(name, fallback);
  if (v < lo || v > hi || v != std::floor(v))
    ThrowError("", std::string("--") + name,
               "expected an integer in [" + std::to_string(int64_t(lo)) + ", " + std::to_string(int64_t(hi)) + "]");
  return static_cast<int>(v);
}

}  // namespace

int RunGrasp(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const Args a(argv, {"out", "objects", "trials", "pile", "seed", "locate", "detector", "distance", "images", "models",
                               "force-limit", "gripper", "pile-curve"},
               {"no-bin", "quiet"});
  GraspTrialsOptions o;
  o.out_dir = a.RequiredString("out");
  if (a.Has("models")) {
    const std::string dir = a.RequiredString("models");
    if (!DirectoryExists(dir)) ThrowError(dir, "--models", "not a directory");
    o.object_set = std::filesystem::absolute(dir).lexically_normal().string();
    o.objects = ObjectSet::Get(o.object_set).Ids();
  }
  const ObjectSet& set = ObjectSet::Get(o.object_set);
  if (a.Has("objects")) o.objects = ObjectIdsFromList(a.String("objects", ""), set);
  o.trials = Integer(a, "trials", 30, 1, 10000);
  o.pile_size = Integer(a, "pile", 5, 1, 12);
  o.seed = a.Seed();
  o.images = Integer(a, "images", 4, 0, 10000);
  // The pipeline's detector by default; a lab's own objects have no default model.
  const std::string locate = a.String("locate", a.Has("models") ? "oracle" : "detector");
  if (!ParseGraspLocate(locate, &o.locate)) ThrowError("", "--locate", "expected oracle or detector, got '" + locate + "'");
  o.detector_model = a.String("detector", "");
  o.working_distance_mm = a.Double("distance", 200.0);
  o.force_limit_n = a.Double("force-limit", 0.0);
  o.bin = !a.Flag("no-bin");
  if (a.Has("gripper")) {
    o.grippers.clear();
    std::stringstream ss(a.String("gripper", ""));
    std::string item;
    while (std::getline(ss, item, ',')) {
      GripperKind g;
      if (!ParseGripperKind(item, &g)) ThrowError("", "--gripper", "expected 2f85, suction or 2f85,suction, got '" + item + "'");
      o.grippers.push_back(g);
    }
  }
  o.command = "dlppf grasp";
  for (const std::string& s : argv) o.command += " " + s;
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "dlppf grasp", e);
  ProgressBar bar("grasp", a.Flag("quiet"));
  if (a.Has("pile-curve")) {
    if (a.Has("pile")) ThrowError("", "--pile", "not with --pile-curve (it sets the pile sizes)");
    PileCurveOptions c;
    c.base = o;
    c.pile_sizes = a.IntList("pile-curve");
    if (const std::string e = c.Check(); !e.empty()) ThrowError("", "--pile-curve", e);
    const PileCurveResult r = RunPileCurve(c, [&](int done, int total, const GraspTrialRecord&) { bar.Update(done, total); });
    bar.Finish();
    for (const PileCurvePoint& p : r.points)
      std::printf("pile %2d %-8s %d/%d picked (%.1f %%)\n", p.pile_size, GripperKindName(p.gripper), p.success, p.total,
                  100.0 * p.success / p.total);
    std::printf("wrote %s/pile_curve.md\n", o.out_dir.c_str());
    return 0;
  }
  const GraspTrialsSummary s = RunGraspTrials(o, [&](int done, int total, const GraspTrialRecord&) { bar.Update(done, total); });
  bar.Finish();
  for (GripperKind g : o.grippers) {
    int n = 0, ok = 0;
    for (int obj : o.objects) {
      const int total = s.total.at({g, obj}), success = s.success.at({g, obj});
      n += total;
      ok += success;
      std::printf("%-8s %-8s %d/%d picked (%.1f %%)\n", GripperKindName(g), set.Lookup(obj).name.c_str(), success, total,
                  100.0 * success / total);
    }
    std::printf("%-8s overall  %d/%d (%.1f %%)\n", GripperKindName(g), ok, n, 100.0 * ok / n);
  }
  std::printf("%.0f s; wrote %s/table6.md\n", s.seconds, o.out_dir.c_str());
  return 0;
}

}  // namespace dlppf
