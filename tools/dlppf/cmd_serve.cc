// dlppf serve
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "datasets/bop_dataset.h"
#include "datasets/objects/catalogue.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/pipeline/pipeline.h"
#include "src/rig/recorded.h"
#include "src/rig/sim_session.h"
#include "src/server/remote_rig.h"
#include "src/server/rigs.h"
#include "src/server/service.h"
#include "src/sim/sensors.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"
#include "tools/dlppf/server_args.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kHelp =
    "usage: dlppf serve --out DIR [--port 8765] [--bind 127.0.0.1] [--rig sim|recorded|remote]\n"
    "                   [--calibration DIR] [--models DIR] [--method ppf|ppf-scene|opencv-ppf|pcl-ppf]\n"
    "                   [--distance MM|auto] [--objects 1,2,...] [--occluders N] [--step-deg D] [--seed S]\n"
    "                   [--recording DIR] [--rig-url URL] [--rig-token-file FILE] [--port-file FILE]\n"
    "                   [--max-request-bytes N] [--threads N]\n"
    "                   [--max-conn-per-address N] [--header-timeout S] [--token-file FILE]\n"
    "                   [--lease-timeout S] [--lease-wait S] [--keep-images N] [--no-remote-shutdown]\n\n"
    "The vision server of the paper's client-server interface (Section 3.3, Steps 1-7) over XML-RPC:\n"
    "capture (Msg 1 -> 2), locate (Msg 3 -> 4), move_robot, estimate (Msg 5 -> 6), status, shutdown,\n"
    "system.listMethods. Loopback only unless --bind says otherwise; --port 0 picks a free port (printed,\n"
    "and written to --port-file). Stops on the shutdown method, SIGTERM or SIGINT.\n\n"
    "--rig sim (default): the simulated rig; capture k shows the turntable protocol's scene of object\n"
    "  objects[k mod n] with the turntable at (k div n) x step-deg; DIR/ground_truth.jsonl gets the true\n"
    "  object poses of every capture. --rig recorded --recording DIR plays a lab's recording back\n"
    "  (captures.json with camera \"top\" frames that carry disparity-derived depth, and \"hand\" frames).\n"
    "  --rig remote --rig-url http://host:port/RPC2 drives a rig served over the rig protocol (`dlppf rig\n"
    "  serve --sim`, or a lab's adapter: python3 -m dlppf.rig serve; --rig-token-file if it wants one);\n"
    "  its cameras \"top\" and \"hand\"; it needs --calibration.\n"
    "--calibration: the output of `dlppf calibrate all` (top camera, hand-eye, turntable); without it the\n"
    "  simulated rig's nominal geometry. --models: a BOP models folder (default: the catalogue exported to\n"
    "  DIR/models). --distance: the working distance of the one-stage move (default 200 mm); auto: chosen\n"
    "  per target from its class's diameter (80 % of the D435's vertical field of view, within [min-Z +\n"
    "  25 mm, 1 m]; the paper's future work), which locate then needs as class_id.\n"
    "--threads: connections served at once (default 32), one request per connection; beyond it, and beyond\n"
    "  --max-conn-per-address (default 16) from one client address, a connection gets 503 at once.\n"
    "--header-timeout: seconds for the request line and headers (default 5); the body must then arrive at\n"
    "  64 KiB/s at least and the answer be read at that rate, else the connection is cut. A Content-Length\n"
    "  above --max-request-bytes (default 1 MiB) gets 413 before the body is read.\n"
    "--token-file: a file holding a token (16-256 printable characters, one line) that every request must\n"
    "  carry (HTTP Basic password with any user name: http://user:TOKEN@host:port/RPC2, or 'Authorization:\n"
    "  Bearer TOKEN'); else 401, logged with the peer address. Required with a --bind other than 127.x.\n"
    "  The transport is plain HTTP: from another host, use an SSH tunnel (ssh -L 8765:127.0.0.1:8765 HOST).\n"
    "--lease-timeout: a capture takes the rig for its session until Msg 6 (unless keep_lease), `release`,\n"
    "  or this many seconds without a call (default 20); other sessions' captures wait in order, up to\n"
    "  --lease-wait seconds (default 60), then get a fault naming the holder.\n"
    "--no-remote-shutdown: the shutdown method is refused (only SIGTERM / SIGINT stop the server).\n"
    "--keep-images: top-view images kept (default 1000; 0: all); capture k's goes when k + N is written.\n"
    "  DIR/ground_truth.jsonl gets one line per capture (appended: linear disk over the server's life).\n";

}  // namespace

int RunServe(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  std::set<std::string> names = {"out", "rig", "calibration", "models", "method", "distance", "objects", "occluders",
                                 "step-deg", "seed", "recording", "rig-url", "rig-token-file", "port-file", "lease-timeout",
                                 "lease-wait", "keep-images"};
  names.insert(ServerArgNames().begin(), ServerArgNames().end());
  const Args a(argv, names, {"no-remote-shutdown"});
  const std::string out = a.RequiredString("out");
  const std::string rig_kind = a.String("rig", "sim");
  if (rig_kind != "sim" && rig_kind != "recorded" && rig_kind != "remote")
    ThrowError("", "--rig", "expected sim, recorded or remote, got '" + rig_kind + "'");
  const std::string method = a.String("method", "ppf");
  CheckMethod(method);
  ServerOptions so = ServerOptionsFromArgs(a, "dlppf serve", 8765);
  ServiceOptions svc;
  svc.out_dir = out;
  svc.lease_timeout_s = a.Double("lease-timeout", 20.0);
  svc.lease_wait_s = a.Double("lease-wait", 60.0);
  const double keep = a.Double("keep-images", 1000);
  if (keep < 0 || keep > 1e9 || keep != std::floor(keep)) ThrowError("", "--keep-images", "expected a non-negative integer");
  svc.keep_top_images = static_cast<int>(keep);
  svc.allow_remote_shutdown = !a.Flag("no-remote-shutdown");
  if (const std::string e = svc.Check(); !e.empty()) ThrowError("", "--lease-timeout/--lease-wait", e);
  PipelineOptions po;
  // "auto": the paper's future work #1, the move to the located class's ActiveWorkingDistance; the
  // default depth view is the D435 at the paper's 320x240.
  if (a.String("distance", "") == "auto")
    po.active_distance = ActiveDistanceOptions();
  else
    po.move.working_distance_mm = a.Double("distance", 200.0);
  if (const std::string e = po.Check(); !e.empty()) ThrowError("", "--distance", e);
  const uint64_t seed = a.Seed();
  if (a.Has("calibration") && !DirectoryExists(a.String("calibration", ""))) ThrowError(a.String("calibration", ""), "--calibration", "not a directory");

  // Every option is checked before anything is written.
  SimScenario sc;
  if (a.Has("objects")) sc.objects = a.IntList("objects");
  const double occ = a.Double("occluders", 0);
  if (occ != std::floor(occ)) ThrowError("", "--occluders", "expected an integer in [0, 4]");
  sc.occluders = static_cast<int>(occ);
  sc.step_deg = a.Double("step-deg", 30.0);
  if (const std::string e = sc.Check(); !e.empty()) ThrowError("", "--objects/--occluders/--step-deg", e);
  if (rig_kind == "recorded" && !a.Has("recording")) ThrowError("", "--recording", "--rig recorded needs the recording folder");
  if (rig_kind == "recorded" && !a.Has("calibration")) ThrowError("", "--calibration", "a recorded rig needs its calibration folder");
  if (rig_kind == "remote" && !a.Has("rig-url")) ThrowError("", "--rig-url", "--rig remote needs the rig's URL (http://host:port/RPC2)");
  if (rig_kind == "remote" && !a.Has("calibration")) ThrowError("", "--calibration", "a remote rig needs its calibration folder");
  RemoteRigOptions remote_options;
  if (rig_kind == "remote") {
    remote_options.url = a.String("rig-url", "");
    if (a.Has("rig-token-file")) remote_options.token = ReadTokenFile(a.String("rig-token-file", ""), "--rig-token-file");
    if (const std::string e = remote_options.Check(); !e.empty()) ThrowError("", "--rig-url", e);
    so.parser_limit_bytes = remote_options.max_response_bytes;  // the rig's frames are parsed here too
  }
  if (a.Has("models") && !DirectoryExists(a.String("models", ""))) ThrowError(a.String("models", ""), "--models", "not a directory");

  MakeDirectories(out);
  std::string models = a.String("models", "");
  if (models.empty()) {
    models = (fs::path(out) / "models").string();
    if (!fs::exists(fs::path(models) / "models_info.json")) ExportCatalogue(out, CatalogueOptions());
  }
  const std::unique_ptr<PoseEstimator> estimator = MakePoseEstimator(method, models);
  const std::map<int, double> diameters = DiametersFromModelsInfo((fs::path(models) / "models_info.json").string());

  std::unique_ptr<SimulatedRig> sim;
  std::shared_ptr<RecordedSession> recording;
  std::unique_ptr<RecordedRobot> rec_robot;
  std::unique_ptr<RecordedCamera> rec_top, rec_hand;
  std::unique_ptr<RemoteRig> remote;
  Robot* robot;
  Camera *top, *hand;
  std::unique_ptr<ServerRig> server_rig;
  RigCalibration cal;
  if (rig_kind == "sim") {
    SimRigOptions ro;
    ro.seed = seed;
    sim = std::make_unique<SimulatedRig>(ro);
    robot = &sim->robot();
    top = &sim->top_camera();
    hand = &sim->hand_camera();
    server_rig = MakeSimServerRig(sim.get(), sc);
    cal = NominalCalibration(ro.layout);
    if (po.active_distance) {  // the simulated hand camera's own mode
      const StereoDepthModel hand_model = D435Depth(ro.hand_mode);
      po.active_distance->view = DepthViewOf(hand_model);
    }
  } else if (rig_kind == "remote") {
    remote = std::make_unique<RemoteRig>(remote_options);
    robot = &remote->robot();
    top = &remote->camera("top");
    hand = &remote->camera("hand");
    server_rig = MakePassiveServerRig("remote: " + remote->info().name);
  } else {
    const std::string rec = a.RequiredString("recording");
    recording = RecordedSession::Open(rec);
    rec_robot = std::make_unique<RecordedRobot>(recording);
    rec_top = std::make_unique<RecordedCamera>(recording, "top");
    rec_hand = std::make_unique<RecordedCamera>(recording, "hand");
    robot = rec_robot.get();
    top = rec_top.get();
    hand = rec_hand.get();
    server_rig = MakePassiveServerRig("recorded");
  }
  if (a.Has("calibration")) cal = RigCalibration::Load(a.String("calibration", ""));
  HybridPipeline pipeline(robot, top, hand, estimator.get(), diameters, cal, po);
  PipelineService service(&pipeline, server_rig.get(), svc);
  const std::string port_file = a.String("port-file", "");
#if defined(__GLIBC__)
  // A long-lived server allocates a 9 MB top frame and 1-5 MB depth images per cycle on whichever connection
  // thread runs it. glibc raises its mmap threshold to the size of the first large block freed, after which
  // such blocks come from the per-thread arenas and their holes stay resident: RSS climbed in ~5 MB steps
  // over a thousand cycles. A fixed 1 MiB threshold (which also turns off the dynamic raise) keeps every
  // large image in its own mapping, given back to the system when freed.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
#endif
  ServeXmlRpc(&service, so, [&](int p) {
    const std::string distance =
        po.active_distance ? std::string("auto") : std::to_string(std::lround(po.move.working_distance_mm)) + " mm";
    std::printf("dlppf serve: listening on http://%s:%d/RPC2 (rig %s, %s, working distance %s%s)\n", so.bind.c_str(), p,
                rig_kind.c_str(), method.c_str(), distance.c_str(), so.token.empty() ? "" : ", token required");
    std::fflush(stdout);
    if (!port_file.empty()) WriteFileAtomic(port_file, std::to_string(p) + "\n");
  });
  std::printf("dlppf serve: stopped\n");
  return 0;
}

}  // namespace dlppf
