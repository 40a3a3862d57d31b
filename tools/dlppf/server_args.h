// The transport options both servers take (`dlppf serve`, `dlppf rig serve`): --port, --bind,
// --max-request-bytes, --threads, --max-conn-per-address, --header-timeout, --token-file.
#ifndef DLPPF_TOOLS_DLPPF_SERVER_ARGS_H_
#define DLPPF_TOOLS_DLPPF_SERVER_ARGS_H_

#include <set>
#include <string>

#include "src/rig/recording_dataset.h"
#include "src/rig/sim_session.h"
#include "src/server/service.h"
#include "tools/dlppf/args.h"

namespace dlppf {

// The option names ServerOptionsFromArgs reads (to merge into a command's own).
const std::set<std::string>& ServerArgNames();
// Parsed and checked (ServerOptions::Check); `command` names the server in its log lines and in the
// warning about a token file other users can read.
ServerOptions ServerOptionsFromArgs(const Args& a, const std::string& command, int default_port);
// The simulated rig's options of `dlppf rig serve --sim` and `dlppf collect --rig sim`: --seed,
// --hand-mode, --occluders, --placement-noise MM,DEG (as simulate turntable's).
struct SimRigArgs {
  SimRigOptions rig;
  int occluders = 0;
  double placement_sigma_mm = 0.0, placement_sigma_deg = 0.0;
};
const std::set<std::string>& SimRigArgNames();
SimRigArgs SimRigArgsFromArgs(const Args& a);

// --recording, --calibration and --models of `dataset from-recording` and `calibrate placement
// --recording`, each checked to be a folder.
RecordingDatasetOptions RecordingOptionsFromArgs(const Args& a);

// The token of a token file: its first line without surrounding white space. The token is never
// printed, not even in an error.
std::string ReadTokenFile(const std::string& path, const std::string& option = "--token-file");

}  // namespace dlppf

#endif  // DLPPF_TOOLS_DLPPF_SERVER_ARGS_H_
