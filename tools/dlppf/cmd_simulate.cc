// dlppf simulate turntable
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "datasets/objects/object_set.h"
#include "eval/grasp_trials.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/rig/calibration_sim.h"
#include "src/rig/detector_data.h"
#include "src/rig/protocol.h"
#include "src/sim/sensors.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"
#include "tools/dlppf/progress.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf simulate turntable --out DIR [--object-set paper|lmo | --models DIR] [--objects 1-9]\n"
    "                                [--steps 12] [--repeats 25]\n"
    "       dlppf simulate calibration --out DIR [--seed S]\n"
    "       dlppf simulate noise [--frames 2] [--seed S]   (depth noise per sensor mode vs the RMS law)\n"
    "       dlppf simulate detector-train --out DIR [--object-set paper|lmo | --models DIR] [--images 1000]\n"
    "                                [--piles N] [--seed S]\n"
    "                                [--heldout-occluders 3]\n"
    "                                [--protocol-fraction 0.3] [--quiet]\n"
    "                                [--distances 1.0,0.85,0.2] [--occluders N] [--seed S] [--quiet]\n"
    "       dlppf simulate piles --out DIR [--objects duck,banana] [--piles 30] [--pile 5] [--seed S]\n"
    "                                [--random --max-pile 8] [--split test_top] [--quiet]\n\n"
    "The paper's turntable protocol (Section 4.2) on the simulated rig: for each object, each rotation step\n"
    "and each repeat, one top-view rc_visard capture and one eye-in-hand D435 capture per working distance\n"
    "(metres, to the target's highest point). Writes a BOP dataset: splits test_top and test_hand<mm>,\n"
    "models/, camera_<split>.json, test_targets_bop19_<split>.json (and BOP's default test_targets_bop19.json\n"
    "when every split has the same targets) and rig.json (every true transform).\n\n"
    "  --object-set SET   paper: Table 1's nine procedural objects (default); lmo: the eight real LineMOD\n"
    "                     scans of LM-O (ids 1,5,6,8-12), read from ../shared/data/lmo or $DLPPF_LMO_DIR\n"
    "  --models DIR       your own objects instead: a models folder (dlppf objects import), names from its\n"
    "                     objects.json\n"
    "  --objects LIST     ids or ranges of the set, e.g. 1-9 or 2,5,8 (default: the whole set)\n"
    "  --steps N          turntable steps of --step-deg (default 12 x 30 deg)\n"
    "  --step-deg DEG     rotation per step (default 30)\n"
    "  --repeats P        captures per pose, differing by sensor and robot noise (default 25)\n"
    "  --distances LIST   eye-in-hand working distances in metres (default 1.0,0.85,0.2)\n"
    "  --occluders N      other objects of the set placed next to the target (default 0)\n"
    "  --seed S           seed of every random process (default 1)\n"
    "  --stereo MODEL     depth model: analytic (default; disparity-domain noise, shadows, dropouts) or\n"
    "                     sgbm (render the IR pair with a random-dot projector, match with OpenCV SGBM)\n"
    "  --no-masks         skip mask/ and mask_visib/ images (scene_gt_info is still computed)\n"
    "  --calibration DIR  GT from the calibrated rig: DIR holds `dlppf calibrate all` results; scene_gt.json\n"
    "                     gets the calibrated GT chain, scene_gt_true.json the true one, scene_gt_error.json\n"
    "                     their difference (each target's placement is calibrated from its eye-in-hand views)\n"
    "  --placement-noise MM,DEG  how far the target stands from the disc's centre and upright turn\n"
    "                     (normal noise; default 0,0)\n"
    "  --quiet            no progress bar\n\n"
    "simulate calibration writes the measurements a lab records to calibrate the rig (dlppf calibrate):\n"
    "pivot.json (tool-tip pivot), turntable.json (tip touches of the disc's marks), hand_eye.json and\n"
    "top_camera.json (ChArUco board images with robot poses), placement.json (eye-in-hand clouds of an\n"
    "object on the turntable), with robot repeatability, touch (0.1 mm) and image noise; and truth.json,\n"
    "the simulator's true geometry.\n\n"
    "simulate detector-train writes the 2D detector's training data: BOP split train_pbr of top-view\n"
    "rc_visard colour images (640x480) of random subsets of the set's objects on the turntable and the\n"
    "table, randomised lighting, table texture, clutter and turntable angle, with amodal and visible\n"
    "masks and GT info (--protocol-fraction of them laid out as the turntable protocol's scenes: a target\n"
    "at the disc's centre with 0-3 occluders, seeds of their own); and heldout/, the turntable protocol's\n"
    "top view (1280x960) with occluders. The paper set's images also show the banana (obj 10, the grasp\n"
    "experiment's: random subsets only, never the protocol's scenes or heldout/), and --piles N more are\n"
    "piles of the grasp experiment (see below, random; default images / 6 for the paper set, 0 otherwise),\n"
    "so that one detector serves the sweep and Table 6.\n\n"
    "simulate piles writes top views of the grasp experiment's piles as a BOP split (default test_top):\n"
    "rgb, scene_camera, scene_gt, scene_gt_info, mask, mask_visib. Without --random: pile t of each object\n"
    "exactly as `dlppf grasp --seed S --pile N` drops and views it (Table 6's own scenes, held out from any\n"
    "training pile; --piles per object). --random: --piles piles of 1..--max-pile objects of the set and the\n"
    "banana, --objects drawn 60 % of the time, with seeds of their own.\n";

std::vector<int> ParseObjects(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  for (std::string tok; std::getline(ss, tok, ',');) {
    const size_t dash = tok.find('-');
    char* end = nullptr;
    if (dash == std::string::npos) {
      const long v = std::strtol(tok.c_str(), &end, 10);
      if (tok.empty() || *end) ThrowError("", "--objects", "expected ids or ranges like 1-9, got '" + s + "'");
      out.push_back(static_cast<int>(v));
    } else {
      const std::string a = tok.substr(0, dash), b = tok.substr(dash + 1);
      const long lo = std::strtol(a.c_str(), &end, 10);
      if (a.empty() || *end) ThrowError("", "--objects", "expected ids or ranges like 1-9, got '" + s + "'");
      const long hi = std::strtol(b.c_str(), &end, 10);
      if (b.empty() || *end || hi < lo || hi - lo > 100) ThrowError("", "--objects", "bad range '" + tok + "'");
      for (long v = lo; v <= hi; ++v) out.push_back(static_cast<int>(v));
    }
  }
  return out;
}

// --object-set paper|lmo, or --models DIR (a models folder, as `dlppf objects import` writes it: its path,
// absolute, is the set's name, so that the dataset's rig.json finds the objects' names again).
std::string ObjectSetFromArgs(const Args& a, const std::string& fallback) {
  if (a.Has("models") && a.Has("object-set")) ThrowError("", "--models", "give --object-set or --models, not both");
  if (!a.Has("models")) return a.String("object-set", fallback);
  const std::string dir = a.RequiredString("models");
  if (!DirectoryExists(dir)) ThrowError(dir, "--models", "not a directory");
  return std::filesystem::absolute(dir).lexically_normal().string();
}

}  // namespace

int RunSimulate(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] == "calibration") {
    const Args a(rest, {"out", "seed"}, {});
    CalibrationSimOptions o;
    o.seed = a.Seed();
    const std::string out = a.RequiredString("out");
    SimulateCalibration(out, o);
    std::printf("wrote calibration measurements to %s (pivot, turntable, hand_eye, top_camera, placement, truth)\n", out.c_str());
    return 0;
  }
  if (argv[0] == "noise") {
    // A markdown table: each depth mode's std on a fronto-parallel plane against the datasheet's RMS law,
    // before and after the SDK's decimation (the D435's 320x240 is 640x480 decimated by 2).
    const Args a(rest, {"frames", "seed"}, {});
    const int frames = a.Int("frames", 2);
    if (frames < 1 || frames > 100) ThrowError("", "--frames", "expected an integer in [1, 100]");
    const uint64_t seed = a.Seed();
    const StereoDepthModel models[] = {D435Depth(D435Mode::k848x480), D435Depth(D435Mode::k640x480),
                                       D435Depth(D435Mode::k424x240), D435Depth(D435Mode::k320x240),
                                       RcVisardDepth(RcVisardMode::k640x480)};
    std::printf("| depth mode | delivered | z (m) | RMS law (mm) | measured std (mm) | delivered std (mm) | delivered / law | delivered bias (mm) |\n");
    std::printf("|---|---|---:|---:|---:|---:|---:|---:|\n");
    for (const StereoDepthModel& m : models) {
      const PinholeIntrinsics out = m.OutputIntrinsics();
      for (const double z : {200.0, 500.0, 850.0, 1000.0}) {
        if (z < 1.1 * m.MinZ()) continue;  // at min-Z the disparity search truncates the noise
        const PlaneNoise p = MeasurePlaneNoise(m, z, frames, seed);
        std::printf("| %s | %dx%d | %.2f | %.2f | %.2f | %.2f | %.2f | %+.2f |\n", m.name.c_str(), out.width, out.height,
                    z / 1000.0, p.law_mm, p.measured_mm, p.output_mm, p.output_mm / p.law_mm, p.output_bias_mm);
      }
    }
    return 0;
  }
  if (argv[0] == "detector-train") {
    const Args a(rest, {"out", "object-set", "models", "images", "seed", "heldout-occluders", "protocol-fraction", "piles"},
                 {"quiet"});
    DetectorDataOptions o;
    o.object_set = ObjectSetFromArgs(a, o.object_set);
    const bool paper = o.object_set == kPaperObjectSet;
    if (paper) o.extra_objects = {kBananaId};
    // A set of fewer objects than a scene's default maximum (a lab's own few): scenes of at most all of them.
    o.max_objects = std::min(o.max_objects, static_cast<int>(ObjectSet::Get(o.object_set).Ids().size()));
    o.images = a.Int("images", o.images);
    o.protocol_fraction = a.Double("protocol-fraction", o.protocol_fraction);
    if (!(o.protocol_fraction >= 0 && o.protocol_fraction <= 1)) ThrowError("", "--protocol-fraction", "expected a number in [0, 1]");
    o.heldout_occluders = a.Int("heldout-occluders", o.heldout_occluders);
    o.seed = a.Seed();
    const std::string problem = o.Check();
    if (!problem.empty()) ThrowError("", "options", problem);
    // The grasp experiment's piles (paper set): images / 6 of them beside the images, unless --piles says.
    PileViewsOptions piles;
    piles.trial_piles = false;
    piles.split = "train_pbr";
    piles.seed = o.seed;
    piles.piles = a.Int("piles", paper ? o.images / 6 : 0);
    if (piles.piles < 0) ThrowError("", "--piles", "expected a count >= 0");
    if (piles.piles > 0 && !paper) ThrowError("", "--piles", "the grasp piles are the paper set's (ducks and bananas); give 0");
    const std::string out = a.RequiredString("out");
    // Built beside the target and renamed when the piles are in: a dataset is whole or absent.
    const std::string stage = out + ".staging";
    std::error_code ec;
    std::filesystem::remove_all(stage, ec);
    ProgressBar bar("detector-train", a.Flag("quiet"));
    try {
      WriteDetectorTrainingSet(stage, o, [&](const ProtocolProgress& p) { bar.Update(p.done, p.total + piles.piles); });
      if (piles.piles > 0) {
        piles.first_scene = (o.images + 999) / 1000;
        const size_t base = static_cast<size_t>(o.images) + (o.heldout_occluders >= 0 ? 1 : 0);
        WritePileViews(stage, piles, [&](int done, int) { bar.Update(base + done, base + piles.piles); });
      }
      std::filesystem::remove_all(out, ec);
      std::filesystem::rename(stage, out);
    } catch (...) {
      std::filesystem::remove_all(stage, ec);
      throw;
    }
    bar.Finish();
    std::printf("wrote %s: train_pbr with %d images%s%s\n", out.c_str(), o.images + piles.piles,
                piles.piles ? (" (" + std::to_string(piles.piles) + " of them grasp piles)").c_str() : "",
                o.heldout_occluders >= 0 ? " and heldout/" : "");
    return 0;
  }
  if (argv[0] == "piles") {
    const Args a(rest, {"out", "objects", "piles", "pile", "max-pile", "seed", "split"}, {"random", "quiet"});
    PileViewsOptions o;
    const std::string out = a.RequiredString("out");
    if (a.Has("objects")) o.objects = ObjectIdsFromList(a.String("objects", ""), ObjectSet::Get(o.object_set));
    o.trial_piles = !a.Flag("random");
    o.piles = a.Int("piles", o.piles);
    o.pile_size = a.Int("pile", o.pile_size);
    o.max_pile = a.Int("max-pile", o.max_pile);
    o.seed = a.Seed();
    o.split = a.String("split", o.split);
    const std::string problem = o.Check();
    if (!problem.empty()) ThrowError("", "options", problem);
    ProgressBar bar("piles", a.Flag("quiet"));
    const PileViewsResult r = WritePileViews(out, o, [&](int done, int total) { bar.Update(done, total); });
    bar.Finish();
    std::printf("wrote %s/%s: %d pile views, %d instances (mean visible fraction %.2f)\n", out.c_str(), o.split.c_str(),
                r.images, r.instances, r.mean_visib_fract);
    return 0;
  }
  if (argv[0] != "turntable") ThrowError("", argv[0], "unknown simulate action, expected turntable, calibration, noise, detector-train or piles");
  const Args a(rest, {"out", "object-set", "models", "objects", "steps", "step-deg", "repeats", "distances", "occluders",
                      "seed", "stereo", "calibration", "placement-noise"},
               {"quiet", "no-masks"});
  TurntableProtocolOptions o;
  const std::string out = a.RequiredString("out");
  o.object_set = ObjectSetFromArgs(a, o.object_set);
  o.objects = ObjectSet::Get(o.object_set).Ids();
  if (a.Has("objects")) o.objects = ParseObjects(a.String("objects", ""));
  o.steps = a.Int("steps", o.steps);
  o.step_deg = a.Double("step-deg", o.step_deg);
  o.repeats = a.Int("repeats", o.repeats);
  if (a.Has("distances")) {
    o.distances_mm.clear();
    for (double d : a.DoubleList("distances")) o.distances_mm.push_back(d * 1000.0);  // metres on the command line
  }
  o.occluders = a.Int("occluders", o.occluders);
  o.seed = a.Seed();
  o.write_masks = !a.Flag("no-masks");
  const std::string stereo = a.String("stereo", "analytic");
  if (stereo != "analytic" && stereo != "sgbm") ThrowError("", "--stereo", "expected analytic or sgbm, got '" + stereo + "'");
  o.sgbm_stereo = stereo == "sgbm";
  o.calibration_dir = a.String("calibration", "");
  if (!o.calibration_dir.empty() && !DirectoryExists(o.calibration_dir)) ThrowError(o.calibration_dir, "--calibration", "not a directory");
  if (a.Has("placement-noise")) {
    const std::vector<double> v = a.DoubleList("placement-noise");
    if (v.size() != 2 || !(v[0] >= 0) || !(v[1] >= 0)) ThrowError("", "--placement-noise", "expected MM,DEG (two numbers >= 0)");
    o.placement_sigma_mm = v[0];
    o.placement_sigma_deg = v[1];
  }
  const std::string problem = o.Check();
  if (!problem.empty()) ThrowError("", "options", problem);
  ProgressBar bar("simulate", a.Flag("quiet"));
  const TurntableDatasetSummary s =
      CollectTurntableDataset(out, o, [&](const ProtocolProgress& p) { bar.Update(p.done, p.total); });
  bar.Finish();
  const size_t captures = s.samples_per_split * s.splits.size();
  std::printf("wrote %s: %zu splits x %zu samples in %.1f s (%.1f captures/s)\n", out.c_str(), s.splits.size(),
              s.samples_per_split, s.seconds, captures / std::max(1e-9, s.seconds));
  std::printf("mean measured points on the visible target:\n| split |");
  for (int obj : o.objects) std::printf(" %d |", obj);
  std::printf("\n");
  for (const std::string& split : s.splits) {
    std::printf("| %s |", split.c_str());
    for (int obj : o.objects) std::printf(" %.0f |", s.target_points.at(split).at(obj));
    std::printf("\n");
  }
  if (!s.gt_error.empty()) {
    std::printf("calibrated GT of the target vs the true GT:\n| split | mean te mm | max te mm | mean re deg | max re deg |\n");
    for (const auto& [split, e] : s.gt_error)
      std::printf("| %s | %.3f | %.3f | %.4f | %.4f |\n", split.c_str(), e.mean_te_mm, e.max_te_mm, e.mean_re_deg, e.max_re_deg);
  }
  return 0;
}

}  // namespace dlppf
