// dlppf rig: the rig protocol (src/server/rig_service.h), served for the simulated rig, and probed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/rig/recorded.h"
#include "src/rig/sim_session.h"
#include "src/server/remote_rig.h"
#include "src/server/rig_service.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"
#include "tools/dlppf/server_args.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf rig serve --sim [--seed S] [--hand-mode 320x240|424x240|640x480|848x480] [--occluders N]\n"
    "                       [--placement-noise MM,DEG] [--depth-scale MM]\n"
    "                       [--port 8766] [--bind 127.0.0.1] [--port-file FILE] [--token-file FILE]\n"
    "                       [--threads N] [--max-conn-per-address N] [--header-timeout S]\n"
    "                       [--max-request-bytes N] [--no-remote-shutdown]\n"
    "       dlppf rig probe --url URL [--token-file FILE] [--timeout S] [--out DIR]\n\n"
    "The rig protocol (format dlppf-rig-1): the robot, the turntable and the cameras over XML-RPC, so that\n"
    "dlppf's tools drive a lab's rig through a small adapter beside it (tools/python/dlppf/rig: a template\n"
    "for pyrealsense2 and RTDE / ROS) exactly as they drive the simulator. Methods: rig.info,\n"
    "robot.move_to, robot.pose, turntable.rotate_to, turntable.angle, camera.capture, scene.place,\n"
    "shutdown (the wire format is in src/server/rig_service.h and docs of the adapter).\n\n"
    "serve --sim: the simulated rig (cameras \"top\", the rc_visard, and \"hand\", the D435 on the flange)\n"
    "  behind the protocol; scene.place {obj_id} puts the turntable protocol's scene of that catalogue\n"
    "  object (1..9) on the disc, with --occluders others, off by the placement noise. Loopback unless\n"
    "  --bind says otherwise (then --token-file is required); --port 0 picks a free port (printed, and\n"
    "  written to --port-file). Depth goes on the wire in units of --depth-scale mm (default 0.1).\n"
    "  The transport options are `dlppf serve`'s. Stops on the shutdown method, SIGTERM or SIGINT.\n"
    "probe: connects to URL (http://host:port/RPC2), prints what the rig is, its flange pose and encoder,\n"
    "  and one frame of every camera (sizes, valid depth, median depth); --out writes them as a recording\n"
    "  (captures.json, dlppf-recording-1), which `dlppf serve --rig recorded` plays back.\n";

int Serve(const std::vector<std::string>& argv) {
  std::set<std::string> names = {"depth-scale", "port-file"};
  names.insert(ServerArgNames().begin(), ServerArgNames().end());
  names.insert(SimRigArgNames().begin(), SimRigArgNames().end());
  const Args a(argv, names, {"sim", "no-remote-shutdown"});
  if (!a.Flag("sim"))
    ThrowError("", "--sim",
               "only the simulated rig is served by dlppf; a lab's rig is served by its adapter "
               "(python3 -m dlppf.rig serve, tools/python/dlppf/rig)");
  const ServerOptions so = ServerOptionsFromArgs(a, "dlppf rig serve", 8766);
  const SimRigArgs sa = SimRigArgsFromArgs(a);
  RigServiceOptions svc;
  svc.depth_scale = a.Double("depth-scale", 0.1);
  svc.allow_remote_shutdown = !a.Flag("no-remote-shutdown");
  if (const std::string e = svc.Check(); !e.empty()) ThrowError("", "--depth-scale", e);

  SimulatedRig sim(sa.rig);
  RigEndpoints rig;
  rig.name = "dlppf simulated rig (seed " + std::to_string(sa.rig.seed) + ", hand " + D435ModeName(sa.rig.hand_mode) + ")";
  rig.robot = &sim.robot();
  rig.turntable = &sim.turntable();
  rig.cameras = {{"top", &sim.top_camera()}, {"hand", &sim.hand_camera()}};
  rig.place = [&sim, sa](int obj, double angle_rad) {
    sim.SetTurntableScene(obj, sa.occluders, angle_rad * 180.0 / M_PI, sa.placement_sigma_mm, sa.placement_sigma_deg);
  };
  rig.placement = "sim";
  RigService service(rig, svc);
  const std::string port_file = a.String("port-file", "");
  ServeXmlRpc(&service, so, [&](int p) {
    std::printf("dlppf rig serve: listening on http://%s:%d/RPC2 (%s%s)\n", so.bind.c_str(), p, rig.name.c_str(),
                so.token.empty() ? "" : ", token required");
    std::fflush(stdout);
    if (!port_file.empty()) WriteFileAtomic(port_file, std::to_string(p) + "\n");
  });
  std::printf("dlppf rig serve: stopped after %d calls\n", service.calls());
  return 0;
}

int Probe(const std::vector<std::string>& argv) {
  const Args a(argv, {"url", "token-file", "timeout", "out"}, {});
  RemoteRigOptions o;
  o.url = a.RequiredString("url");
  if (a.Has("token-file")) o.token = ReadTokenFile(a.String("token-file", ""));
  o.timeout_s = a.Double("timeout", 120.0);
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "--url/--timeout", e);
  RemoteRig rig(o);
  const RemoteRigInfo& info = rig.info();
  std::string cams;
  for (const std::string& c : info.cameras) cams += (cams.empty() ? "" : ", ") + c;
  std::printf("rig: %s (%s), cameras %s, objects placed by %s\n", info.name.c_str(), info.format.c_str(), cams.c_str(),
              info.placement.c_str());
  const Pose T = rig.robot().CurrentPose();
  const double angle = rig.turntable().Angle();
  std::printf("flange: t = (%.2f, %.2f, %.2f) mm; turntable encoder %.4f deg\n", T.translation().x(),
              T.translation().y(), T.translation().z(), angle * 180.0 / M_PI);
  std::vector<RecordedFrameInfo> infos;
  std::vector<RgbdFrame> frames;
  for (const std::string& c : info.cameras) {
    RgbdFrame f = rig.camera(c).Capture();
    std::vector<float> z;
    for (float d : f.depth.data)
      if (d > 0) z.push_back(d);
    double median = 0;
    if (!z.empty()) {
      std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
      median = z[z.size() / 2];
    }
    const PinholeIntrinsics& Kd = DepthIntrinsics(f);
    std::printf("camera %s: rgb %dx%d (fx %.1f), depth %dx%d (fx %.1f), %.1f %% valid, median %.1f mm%s\n", c.c_str(),
                f.K.width, f.K.height, f.K.fx, Kd.width, Kd.height, Kd.fx,
                100.0 * z.size() / std::max<size_t>(1, f.depth.data.size()), median,
                f.disparity.empty() ? "" : ", with disparity");
    RecordedFrameInfo fi;
    fi.camera = c;
    fi.depth_scale = 0.1;
    fi.K = f.K;
    if (f.K_depth.width != 0) fi.K_depth = f.K_depth;
    fi.T_base_flange = T;
    fi.turntable_angle_rad = angle;
    fi.timestamp_s = f.timestamp_s;
    infos.push_back(fi);
    frames.push_back(std::move(f));
  }
  if (a.Has("out")) {
    WriteRecording(a.String("out", ""), infos, frames);
    std::printf("wrote %zu frames as a recording to %s\n", frames.size(), a.String("out", "").c_str());
  }
  return 0;
}

}  // namespace

int RunRig(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] == "serve") return Serve(rest);
  if (argv[0] == "probe") return Probe(rest);
  ThrowError("", "rig", "expected serve or probe, got '" + argv[0] + "'");
}

}  // namespace dlppf
