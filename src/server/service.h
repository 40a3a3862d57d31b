// The server side of the paper's client-server interface (Le et al., Section 3.3, Steps 1-7) as XML-RPC
// methods over the hybrid pipeline. Client messages are odd, server replies even:
//
//   capture  {msg_id: 1, session?, inline_image?}      -> {msg_id: 2, session, capture, image_path, ...}
//   locate   {msg_id: 3, session, u, v, diameter_px, class_id?}
//                                                      -> {msg_id: 4, A_cam_top, A_base, T_base_flange,
//                                                          working_distance_mm, ...}
//            (class_id is required by a server with --distance auto: the move's distance is the class's)
//   move_robot {session, T_base_flange (16, row-major)} -> {arrived, T_base_flange (reported)}
//   estimate {msg_id: 5, session, class_id, keep_lease?} -> {msg_id: 6, found, t_mm, R, euler_zyx_deg, ...}
//   release {session}                                  -> {released}  (ends the session's rig lease)
//   status {} -> {sessions, captures, lease_holder, ...};  shutdown {} -> true;  system.listMethods
//
// (The paper's Step 5 calls the arrival message "Msg id = 4", but Step 6 reads it as Msg 5.) Every
// client keeps a session, whose state machine rejects out-of-order messages with a fault naming the
// message expected; wrong types, unknown class ids, centres outside the image are faults too. The robot
// is the server's (the simulated rig's); a lab whose client drives the robot itself skips move_robot
// and tells the server the arrival pose in `estimate` (T_base_flange).
//
// One cycle, one rig: a capture takes the rig's lease for its session, and only that session may
// locate, move and estimate until the lease ends (Msg 6, `release {session}`, or the holder's silence
// for lease_timeout_s); other sessions' captures wait in order. A client with several pose queries
// on one capture sends keep_lease: true with every Msg 5 but the last. Every request is pre-scanned
// (xml_guard.h) before xmlrpc-c parses it.
#ifndef DLPPF_SRC_SERVER_SERVICE_H_
#define DLPPF_SRC_SERVER_SERVICE_H_

#include <atomic>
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

// What the HTTP transport (ServeXmlRpc) serves: one XML-RPC call's XML in, the response's XML out.
// The vision server (PipelineService) and the rig protocol (rig_service.h) are two.
class XmlRpcService {
 public:
  virtual ~XmlRpcService() = default;
  // A result or a fault, never an exception; thread-safe.
  virtual std::string HandleXml(const std::string& request_xml) = 0;
  // Ends whatever the service's calls wait for (SIGTERM: the transport is stopping).
  virtual void Stop() = 0;
  // What the service's `shutdown` method calls to stop the transport (empty: nothing).
  virtual void set_shutdown_callback(std::function<void()> callback) = 0;
};

struct ServiceOptions {
  std::string out_dir;          // top-view images (top/NNNNNN.png) and ground_truth.jsonl are written here
  size_t max_sessions = 64;     // the oldest idle session is dropped beyond this
  // Top-view images kept: capture k's image is removed when capture k + keep_top_images is written
  // (0: keep every one). A server's disk use stays bounded however long it runs.
  int keep_top_images = 1000;
  // The rig lease of a cycle: Msg 1 (capture) takes it, Msg 6 (estimate, unless keep_lease) or
  // `release` gives it back; a holder silent for lease_timeout_s loses it. A capture from another
  // session waits for it, in arrival order, up to lease_wait_s, then gets a fault naming the holder.
  double lease_timeout_s = 20.0;
  double lease_wait_s = 60.0;
  // Whether the `shutdown` method stops the server (else it is a fault: only a signal stops it).
  bool allow_remote_shutdown = true;
  std::string Check() const;
};

class PipelineService : public XmlRpcService {
 public:
  // Nothing owned; pipeline and rig must outlive the service.
  PipelineService(HybridPipeline* pipeline, ServerRig* rig, ServiceOptions options);
  ~PipelineService();
  PipelineService(const PipelineService&) = delete;
  PipelineService& operator=(const PipelineService&) = delete;

  // One XML-RPC call (the request's XML) -> the response's XML: a result or a fault, never an exception.
  // Thread-safe: the rig is used by one call at a time, sessions are independent.
  std::string HandleXml(const std::string& request_xml) override;
  // The method registry for the HTTP transport (an xmlrpc_c::registry; opaque here).
  const void* registry() const;
  // Set by the `shutdown` method; the transport polls it.
  bool shutdown_requested() const;
  // Ends waits for the rig lease with a fault (SIGTERM: the transport is stopping).
  void Stop() override;
  // What the `shutdown` method does, for the process that owns the service: stops the transport.
  void RequestShutdown();
  void set_shutdown_callback(std::function<void()> callback) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ServerOptions {
  std::string bind = "127.0.0.1";  // loopback unless told otherwise
  int port = 8765;                 // 0: any free port
  // A request whose Content-Length is above this is refused (413) before its body is read.
  size_t max_request_bytes = 1 << 20;
  // Connections served at once, one thread each (one request per connection); beyond it a
  // connection waits unread up to 1 s for a slot, then gets 503.
  int threads = 32;
  // Connections at once from one client address (IPv4); beyond it, as above. Bounds what one client
  // can hold of the `threads` slots, however it stalls.
  int max_conn_per_address = 16;
  // Deadlines of a connection: the request line and headers within header_timeout_s of the accept;
  // the body within header_timeout_s + Content-Length / min_body_rate of the headers; the response
  // read by the client within header_timeout_s + size / min_body_rate. Past one, the socket is cut.
  double header_timeout_s = 5.0;
  double min_body_rate = 65536.0;  // bytes/s
  // Required (HTTP Basic password, any user name, or "Authorization: Bearer TOKEN") when not empty;
  // must be set for a non-loopback bind. Wrong or missing: 401, logged with the peer address.
  std::string token;
  std::string log_name = "dlppf serve";  // the prefix of the transport's lines on stderr
  // xmlrpc-c's parser cap (process-wide) when above max_request_bytes: a server that is also a client of
  // another XML-RPC server (`dlppf serve --rig remote`) parses its large answers with the same parser.
  // Requests stay capped by max_request_bytes at the transport.
  size_t parser_limit_bytes = 0;
  std::string Check() const;
};

// True for 127.0.0.0/8.
bool IsLoopbackAddress(const std::string& ipv4);
// Whether an Authorization header value carries `token` (Bearer, or Basic with it as the password);
// compared in constant time. An empty token accepts anything.
bool TokenAccepted(const std::string& authorization, const std::string& token);

// What the transport is doing now, for a caller that watches it (tests, the fuzz harness).
struct ServerCounters {
  std::atomic<int> connections{0};  // connections being served (accepted, not yet closed)
};

// Serves `service` over HTTP until a `shutdown` call, SIGTERM or SIGINT. `on_listening` gets the bound
// port (useful with port 0) once the socket accepts connections; `counters`, if given, is kept up to
// date while it serves.
void ServeXmlRpc(XmlRpcService* service, const ServerOptions& options,
                 const std::function<void(int port)>& on_listening = {}, ServerCounters* counters = nullptr);

}  // namespace dlppf

#endif  // DLPPF_SRC_SERVER_SERVICE_H_
