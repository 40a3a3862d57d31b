// The server's rigs: the simulated rig working through the turntable protocol's scenes, and a rig that
// only plays back (a lab's recording) or drives hardware, whose scenes the server does not set.
#ifndef DLPPF_SRC_SERVER_RIGS_H_
#define DLPPF_SRC_SERVER_RIGS_H_

#include <memory>
#include <string>
#include <vector>

#include "src/rig/sim_session.h"
#include "src/server/service.h"

namespace dlppf {

struct SimScenario {
  std::vector<int> objects = {1, 2, 3, 4, 5, 6, 7, 8, 9};  // capture k shows objects[k % n] ...
  double step_deg = 30.0;                                   // ... with the turntable at (k / n) * step_deg
  int occluders = 0;
  std::string Check() const;
};

// Capture k on `rig` (not owned) shows the protocol's scene of scenario.objects[k % n].
std::unique_ptr<ServerRig> MakeSimServerRig(SimulatedRig* rig, SimScenario scenario);
// A rig whose scenes are what they are: nothing to prepare, no truth.
std::unique_ptr<ServerRig> MakePassiveServerRig(std::string name);

}  // namespace dlppf

#endif  // DLPPF_SRC_SERVER_RIGS_H_
