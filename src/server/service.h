// The server side of the paper's client-server interface (Le et al., Section 3.3, Steps 1-7) as XML-RPC
// methods over the hybrid pipeline. Client messages are odd, server replies even:
//
//   capture  {msg_id: 1, session?, inline_image?}      -> {msg_id: 2, session, capture, image_path, ...}
//   locate   {msg_id: 3, session, u, v, diameter_px}   -> {msg_id: 4, A_cam_top, A_base, T_base_flange, ...}
//   move_robot {session, T_base_flange (16, row-major)} -> {arrived, T_base_flange (reported)}
//   estimate {msg_id: 5, session, class_id}            -> {msg_id: 6, found, t_mm, R, euler_zyx_deg, ...}
//   status {} -> {sessions, captures, ...};  shutdown {} -> true;  system.listMethods (introspection)
//
// (The paper's Step 5 calls the arrival message "Msg id = 4", but Step 6 reads it as Msg 5.) Every
// client keeps a session, whose state machine rejects out-of-order messages with a fault naming the
// message expected; wrong types, unknown class ids, centres outside the image are faults too. The robot
// is the server's (the simulated rig's); a lab whose client drives the robot itself skips move_robot
// and tells the server the arrival pose in `estimate` (T_base_flange).
#ifndef DLPPF_SRC_SERVER_SERVICE_H_
#define DLPPF_SRC_SERVER_SERVICE_H_

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "src/pipeline/pipeline.h"

namespace dlppf {

// The truth about one capture's scene, where the rig knows it (the simulator).
struct CaptureTruth {
  int obj_id = 0;
  bool target = false;                 // the turntable's target (gt index 0)
  Pose T_base_obj = Pose::Identity();  // true
};

// What the server's rig does around a capture: the simulated rig sets up the scene of capture k (the
// protocol's target and turntable angle); a recorded or real rig does nothing and knows no truth.
class ServerRig {
 public:
  virtual ~ServerRig() = default;
  virtual std::string Name() const = 0;
  virtual void PrepareCapture(int capture_index) = 0;
  virtual std::vector<CaptureTruth> Truth() const = 0;
};

struct ServiceOptions {
  std::string out_dir;          // top-view images (top/NNNNNN.png) and ground_truth.json are written here
  size_t max_sessions = 64;     // the oldest idle session is dropped beyond this
  std::string Check() const;
};

class PipelineService {
 public:
  // Nothing owned; pipeline and rig must outlive the service.
  PipelineService(HybridPipeline* pipeline, ServerRig* rig, ServiceOptions options);
  ~PipelineService();
  PipelineService(const PipelineService&) = delete;
  PipelineService& operator=(const PipelineService&) = delete;

  // One XML-RPC call (the request's XML) -> the response's XML: a result or a fault, never an exception.
  // Thread-safe: the rig is used by one call at a time, sessions are independent.
  std::string HandleXml(const std::string& request_xml);
  // The method registry for the HTTP transport (an xmlrpc_c::registry; opaque here).
  const void* registry() const;
  // Set by the `shutdown` method; the transport polls it.
  bool shutdown_requested() const;
  void set_shutdown_callback(std::function<void()> callback);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ServerOptions {
  std::string bind = "127.0.0.1";  // loopback unless told otherwise
  int port = 8765;                 // 0: any free port
  size_t max_request_bytes = 1 << 20;
  // Concurrent connections, one Abyss thread each. A client's HTTP/1.1 keep-alive connection holds its
  // slot between calls (until 2 s idle), so this bounds the clients served at once: more wait for a slot.
  int threads = 32;
  std::string Check() const;
};

// Serves `service` over HTTP until a `shutdown` call, SIGTERM or SIGINT. `on_listening` gets the bound
// port (useful with port 0) once the socket accepts connections.
void ServeXmlRpc(PipelineService* service, const ServerOptions& options,
                 const std::function<void(int port)>& on_listening = {});

}  // namespace dlppf

#endif  // DLPPF_SRC_SERVER_SERVICE_H_
