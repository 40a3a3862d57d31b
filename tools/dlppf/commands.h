// dlppf's subcommands. Each takes the arguments after its name and returns the process exit code
// (0 ok, 2 bad input); errors are thrown as dlppf::Error and printed by main.
#ifndef DLPPF_TOOLS_DLPPF_COMMANDS_H_
#define DLPPF_TOOLS_DLPPF_COMMANDS_H_

#include <string>
#include <vector>

namespace dlppf {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const std::vector<std::string>& args);
};

int RunObjects(const std::vector<std::string>& args);
int RunDataset(const std::vector<std::string>& args);
int RunSimulate(const std::vector<std::string>& args);
int RunRender(const std::vector<std::string>& args);
int RunEval(const std::vector<std::string>& args);
int RunResults(const std::vector<std::string>& args);
int RunVis(const std::vector<std::string>& args);
int RunPpf(const std::vector<std::string>& args);
int RunEstimate(const std::vector<std::string>& args);
int RunBench(const std::vector<std::string>& args);
int RunCalibrate(const std::vector<std::string>& args);
int RunDetect(const std::vector<std::string>& args);
int RunServe(const std::vector<std::string>& args);
int RunRig(const std::vector<std::string>& args);
int RunCollect(const std::vector<std::string>& args);
int RunSweep(const std::vector<std::string>& args);
int RunGrasp(const std::vector<std::string>& args);

}  // namespace dlppf

#endif  // DLPPF_TOOLS_DLPPF_COMMANDS_H_
