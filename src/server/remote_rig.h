// The `remote` backend: a rig served over the rig protocol (rig_service.h, "dlppf-rig-1") seen
// through the Robot / Turntable / Camera interfaces, so `dlppf collect` and the pipeline drive a lab's
// rig (through its adapter, tools/python/dlppf/rig) or a served simulated rig (`dlppf rig serve
// --sim`) exactly as they drive the in-process simulator.
//
// Every answer is checked before it is used: a frame whose sizes, intrinsics or byte counts do not
// agree, a pose that is not rigid, an angle that is not finite is a dlppf::Error naming the method
// and the member; a fault from the rig is one naming the method and the rig's message; a rig that
// does not answer within timeout_s is one too. The interfaces' methods throw these errors.
#ifndef DLPPF_SRC_SERVER_REMOTE_RIG_H_
#define DLPPF_SRC_SERVER_REMOTE_RIG_H_

#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "src/rig/interfaces.h"

namespace dlppf {

struct RemoteRigOptions {
  std::string url;    // http://host:port/RPC2
  std::string token;  // sent as HTTP Basic password where not empty (the server's --token-file)
  // Per call (a robot move or a capture blocks until it ends); curl counts it in whole seconds, so a
  // call may take up to a second more before it fails.
  double timeout_s = 120.0;
  // Largest answer parsed (a 1280x960 top frame with disparity is ~10 MB of XML). xmlrpc-c's cap is
  // process-wide: it is only ever raised to this, never lowered.
  size_t max_response_bytes = size_t{256} << 20;
  std::string Check() const;
};

struct RemoteRigInfo {
  std::string format;
  std::string name;
  std::vector<std::string> cameras;
  std::string placement;  // "sim", "operator" or "client"
};

class RemoteRig {
 public:
  // Connects and reads rig.info; a rig that does not speak "dlppf-rig-1" is an error.
  explicit RemoteRig(RemoteRigOptions options);
  ~RemoteRig();
  RemoteRig(const RemoteRig&) = delete;
  RemoteRig& operator=(const RemoteRig&) = delete;

  const RemoteRigInfo& info() const;
  Robot& robot();
  Turntable& turntable();
  // One of info().cameras; another name is an error listing them.
  Camera& camera(const std::string& name);
  bool HasCamera(const std::string& name) const;
  // scene.place: the rig places object obj_id (info().placement is "sim" or "operator").
  void Place(int obj_id);
  // Asks the server to stop (a fault if it refuses remote shutdown).
  void Shutdown();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_SERVER_REMOTE_RIG_H_
