// The rig protocol: the hardware ends of the rig (src/rig/interfaces.h: Robot, Turntable, Camera) served
// over XML-RPC, as the paper's own client-server interface is (Le et al., Section 3.3), so that
// dlppf's tools drive a lab's rig through a small adapter next to it, and the simulated rig through
// the same wire (`dlppf rig serve --sim`). The client is remote_rig.h.
//
// Format "dlppf-rig-1". Every method takes one struct (or nothing) and returns a struct:
//   rig.info {}                        -> {format, name, cameras: [names], placement: "sim" | "operator"
//                                         | "client" (who places objects: the simulator, the adapter's
//                                         operator, or nobody at the rig: the client's operator)}
//   robot.move_to {T_base_flange: 16}  -> {T_base_flange}: blocks until the motion ends; the pose the
//                                         controller reports (row-major, mm), not the commanded one
//   robot.pose {}                      -> {T_base_flange}
//   turntable.rotate_to {angle_rad}    -> {angle_rad}: blocks until the turn ends; the encoder reading
//   turntable.angle {}                 -> {angle_rad}
//   camera.capture {camera}            -> a frame (below)
//   scene.place {obj_id}               -> {placed: true}: object obj_id now stands on the disc (the
//                                         simulator places it; a lab's adapter asks the operator and
//                                         answers when they confirm)
//   shutdown {}                        -> true (unless refused by the options)
// A frame: {camera, timestamp_s, width, height, K: 9 (row-major), rgb: base64 of width x height x 3
// bytes (R, G, B, row-major), depth_width, depth_height, depth_K: 9, depth_scale (mm per unit),
// depth: base64 of depth_width x depth_height uint16, little-endian (0: no measurement; a D435's z16
// stream as it comes, with its depth units), and, where the camera has one (the rc_visard's, eq. 2):
// disparity_width, disparity_height, disparity_K: 9, baseline_mm, disparity: base64 of float32,
// little-endian, px (0: none)}. Depth may be on its own grid (the D435's decimated 320x240 beside
// 640x480 colour, same optical centre), as RgbdFrame holds it.
//
// One rig is one physical thing: calls use it one at a time, in arrival order. Requests are small
// (a pose at most) and go through the same guarded transport as the vision server (service.h:
// size cap, deadlines, per-address cap, token).
#ifndef DLPPF_SRC_SERVER_RIG_SERVICE_H_
#define DLPPF_SRC_SERVER_RIG_SERVICE_H_

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "src/core/image.h"
#include "src/rig/interfaces.h"
#include "src/server/service.h"

namespace dlppf {

constexpr const char* kRigProtocolFormat = "dlppf-rig-1";

// What a rig server serves. Nothing owned; all must outlive the service.
struct RigEndpoints {
  std::string name = "rig";
  Robot* robot = nullptr;
  Turntable* turntable = nullptr;
  std::map<std::string, Camera*> cameras;  // by the name clients ask for ("top", "hand")
  // scene.place: puts object obj_id on the disc; `table_angle_rad` is the last commanded turn (a
  // simulator sets its scene at it). Empty: the rig has no one to place objects; scene.place is a
  // fault and the client asks its own operator.
  std::function<void(int obj_id, double table_angle_rad)> place;
  std::string placement = "sim";  // what rig.info reports when `place` is set: "sim" or "operator"
  std::string Check() const;
};

struct RigServiceOptions {
  double depth_scale = 0.1;  // mm per depth unit on the wire (0.1 mm: up to 6.5 m, BOP's PNG unit)
  bool allow_remote_shutdown = true;
  std::string Check() const;
};

class RigService : public XmlRpcService {
 public:
  RigService(RigEndpoints endpoints, RigServiceOptions options);
  ~RigService() override;
  RigService(const RigService&) = delete;
  RigService& operator=(const RigService&) = delete;

  std::string HandleXml(const std::string& request_xml) override;
  void Stop() override;
  void set_shutdown_callback(std::function<void()> callback) override;
  int calls() const;  // calls answered with a result

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The wire's depth of one frame: round(depth / depth_scale), clamped to uint16 (65535 = the largest
// range), 0 where there is no measurement; and back (value x depth_scale mm). Exposed for tests.
std::vector<uint16_t> DepthToWire(const DepthImage& depth, double depth_scale);
DepthImage DepthFromWire(const std::vector<uint16_t>& units, int width, int height, double depth_scale);

}  // namespace dlppf

#endif  // DLPPF_SRC_SERVER_RIG_SERVICE_H_
