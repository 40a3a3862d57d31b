// dlppf collect
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "calibration/rig_calibration.h"
#include "datasets/bop.h"
#include "datasets/objects/catalogue.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/rig/collect.h"
#include "src/rig/sim_rig.h"
#include "src/rig/sim_session.h"
#include "src/server/remote_rig.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"
#include "tools/dlppf/progress.h"
#include "tools/dlppf/server_args.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kHelp =
    "usage: dlppf collect --out DIR [--rig sim|remote] [--url URL] [--token-file FILE] [--timeout S]\n"
    "                     [--calibration DIR|nominal] [--models DIR] [--objects 1,2,...] [--steps 12]\n"
    "                     [--step-deg 30] [--repeats 1] [--distances 0.2[,0.85,1.0]] [--no-top]\n"
    "                     [--far-view-tilt-deg 35] [--seed S] [--hand-mode 320x240] [--occluders N]\n"
    "                     [--placement-noise MM,DEG] [--resume] [--quiet]\n\n"
    "Runs the paper's turntable protocol (Section 4.2) on a rig and writes a recording (DIR/captures.json,\n"
    "dlppf-recording-1, and the images): per object, the object is placed; per step the disc turns by\n"
    "--step-deg; per repeat the top view (unless --no-top) and one eye-in-hand view per --distances\n"
    "(metres to the object's top, as simulate turntable's; far views above 0.4 m look at the disc's axis\n"
    "from --far-view-tilt-deg off the vertical, close ones straight down at the object's top). Every frame\n"
    "keeps the flange pose the controller reported, the encoder reading, its timestamp and the object on\n"
    "the disc. `dlppf dataset from-recording` makes the calibrated BOP dataset of it.\n\n"
    "--rig sim (default): the simulated rig in this process (--seed, --hand-mode, --occluders, the\n"
    "  placement noise). --rig remote --url http://host:port/RPC2: a rig served over the rig protocol\n"
    "  (`dlppf rig serve --sim`, or a lab's adapter: python3 -m dlppf.rig serve); objects are placed by\n"
    "  the rig (the simulator, the adapter's operator) or, where it has no one, by you: collect asks on\n"
    "  the terminal and waits for Enter.\n"
    "--calibration: where the views aim (the turntable's centre) and the hand-eye they are planned with,\n"
    "  from `dlppf calibrate all`; nominal (default): the simulated rig's layout.\n"
    "--models: a BOP models folder (models_info.json: each object's height); default: the catalogue.\n"
    "--resume: continue an interrupted recording of the same protocol in DIR (finished objects are kept;\n"
    "  the object it stopped at is collected again: placed again, it is a new placement).\n";

int Integer(const Args& a, const std::string& name, double fallback, double lo, double hi) {
  const double v = a.Double(name, fallback);
  if (v < lo || v > hi || v != std::floor(v))
    ThrowError("", "--" + name, "expected an integer in [" + std::to_string(static_cast<int>(lo)) + ", " +
                                    std::to_string(static_cast<int>(hi)) + "]");
  return static_cast<int>(v);
}

}  // namespace

int RunCollect(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  std::set<std::string> names = {"out", "rig", "url", "token-file", "timeout", "calibration", "models", "objects",
                                 "steps", "step-deg", "repeats", "distances", "far-view-tilt-deg"};
  names.insert(SimRigArgNames().begin(), SimRigArgNames().end());
  const Args a(argv, names, {"no-top", "resume", "quiet"});
  const std::string out = a.RequiredString("out");
  const std::string kind = a.String("rig", "sim");
  if (kind != "sim" && kind != "remote") ThrowError("", "--rig", "expected sim or remote, got '" + kind + "'");
  if (kind == "remote" && !a.Has("url")) ThrowError("", "--url", "--rig remote needs the rig's URL (http://host:port/RPC2)");
  if (kind == "sim" && a.Has("url")) ThrowError("", "--url", "only --rig remote takes a URL");

  CollectOptions co;
  RecordingProtocol& p = co.protocol;
  p.objects = a.Has("objects") ? a.IntList("objects") : std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9};
  p.steps = Integer(a, "steps", 12, 1, 360);
  p.step_deg = a.Double("step-deg", 30.0);
  p.repeats = Integer(a, "repeats", 1, 1, 1000);
  for (double d : a.Has("distances") ? a.DoubleList("distances") : std::vector<double>{0.2})
    p.distances_mm.push_back(d * 1000.0);
  p.top_view = !a.Flag("no-top");
  p.far_view_tilt_deg = a.Double("far-view-tilt-deg", 35.0);

  // Object heights: the models folder's models_info, else the catalogue's Table 1 sizes.
  if (a.Has("models")) {
    const std::string info = (fs::path(a.String("models", "")) / "models_info.json").string();
    if (!FileExists(info)) ThrowError(info, "--models", "no models_info.json in the models folder");
    const ModelsInfo mi = ReadModelsInfo(info);
    for (int obj : p.objects) {
      const auto it = mi.find(obj);
      if (it == mi.end()) ThrowError(info, "--objects", "object " + std::to_string(obj) + " is not in models_info.json");
      co.object_height_mm[obj] = it->second.size.z();
    }
  } else {
    for (int obj : p.objects) {
      if (obj < 1 || obj > 9) ThrowError("", "--objects", "catalogue ids are 1..9 (give --models DIR for your own objects)");
      co.object_height_mm[obj] = CatalogueLookup(obj).size_mm.z();
    }
  }
  // Where the views aim, and the hand-eye they are planned with.
  const std::string cal = a.String("calibration", "nominal");
  if (cal != "nominal" && !DirectoryExists(cal)) ThrowError(cal, "--calibration", "not a directory (or 'nominal')");
  const RigCalibration rc = cal == "nominal" ? NominalCalibration(RigLayout())
                                             : RigCalibration::Load(cal, RigCalibration::kHandEye | RigCalibration::kTurntable);
  co.T_base_table = rc.T_base_table;
  co.T_flange_cam_hand = rc.T_flange_cam_hand;
  if (const std::string e = co.Check(); !e.empty()) ThrowError("", "--objects/--steps/--repeats/--distances", e);

  CollectRig rig;
  std::unique_ptr<SimulatedRig> sim;
  std::unique_ptr<RemoteRig> remote;
  if (kind == "sim") {
    const SimRigArgs sa = SimRigArgsFromArgs(a);
    for (int obj : p.objects)
      if (obj < 1 || obj > 9) ThrowError("", "--objects", "the simulated rig places catalogue objects 1..9");
    sim = std::make_unique<SimulatedRig>(sa.rig);
    rig.robot = &sim->robot();
    rig.turntable = &sim->turntable();
    rig.top = &sim->top_camera();
    rig.hand = &sim->hand_camera();
    SimulatedRig* s = sim.get();
    rig.place = [s, sa](int obj) {
      s->SetTurntableScene(obj, sa.occluders, 0.0, sa.placement_sigma_mm, sa.placement_sigma_deg);
    };
    rig.name = "dlppf simulated rig (in process, seed " + std::to_string(sa.rig.seed) + ", hand " + D435ModeName(sa.rig.hand_mode) + ")";
  } else {
    for (const std::string& o : SimRigArgNames())
      if (a.Has(o)) ThrowError("", "--" + o, "is an option of the simulated rig; a remote rig is set up where it is served");
    RemoteRigOptions ro;
    ro.url = a.String("url", "");
    if (a.Has("token-file")) ro.token = ReadTokenFile(a.String("token-file", ""));
    ro.timeout_s = a.Double("timeout", 120.0);
    if (const std::string e = ro.Check(); !e.empty()) ThrowError("", "--url/--timeout", e);
    remote = std::make_unique<RemoteRig>(ro);
    rig.robot = &remote->robot();
    rig.turntable = &remote->turntable();
    if (p.top_view && !remote->HasCamera("top")) ThrowError(ro.url, "camera", "the rig has no camera 'top' (use --no-top)");
    if (!p.distances_mm.empty() && !remote->HasCamera("hand")) ThrowError(ro.url, "camera", "the rig has no camera 'hand'");
    if (p.top_view) rig.top = &remote->camera("top");
    if (!p.distances_mm.empty()) rig.hand = &remote->camera("hand");
    RemoteRig* r = remote.get();
    if (remote->info().placement == "client") {
      rig.place = [](int obj) {
        std::fprintf(stderr, "\ndlppf collect: place object %d upright at the disc's centre, then press Enter: ", obj);
        std::string line;
        if (!std::getline(std::cin, line)) ThrowError("", "operator", "no answer on the terminal (stdin closed)");
      };
    } else {
      rig.place = [r](int obj) { r->Place(obj); };
    }
    rig.name = remote->info().name + " (remote, " + ro.url + ")";
  }

  ProgressBar bar("collect", a.Flag("quiet"));
  const CollectSummary s = CollectRecording(out, co, rig, a.Flag("resume"), [&](const CollectProgress& pr) {
    bar.Update(pr.done, pr.total);
  });
  bar.Finish();
  std::printf("dlppf collect: %zu frames (%zu kept from the interrupted run) of %zu objects in %.1f s -> %s/captures.json\n",
              s.frames, s.resumed_frames, p.objects.size(), s.seconds, out.c_str());
  return 0;
}

}  // namespace dlppf
