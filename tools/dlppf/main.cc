// dlppf: one binary, many subcommands (COLMAP style). `dlppf --help` lists them; each has --help.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "src/core/error.h"
#include "tools/dlppf/commands.h"

namespace {

const dlppf::Command kCommands[] = {
    {"objects", "the paper's nine objects (Table 1): export as a BOP models folder, show the table",
     dlppf::RunObjects},
    {"dataset", "check a BOP dataset (read and validate it) or draw a contact sheet of it", dlppf::RunDataset},
    {"simulate", "the simulated rig: a turntable dataset (the paper's protocol) as BOP, calibration data",
     dlppf::RunSimulate},
    {"render", "render a mesh to a PNG for a quick look", dlppf::RunRender},
    {"calibrate", "the rig's ground-truth calibration (pivot, turntable, hand-eye, top camera, placement)",
     dlppf::RunCalibrate},
    {"detect", "run the 2D detector on a BOP split, write BOP detections (and OoIDH query lists)", dlppf::RunDetect},
    {"serve", "the XML-RPC vision server of the paper's client-server interface (Steps 1-7)", dlppf::RunServe},
    {"collect", "run the turntable protocol on a rig (simulated or remote) and write a recording", dlppf::RunCollect},
    {"rig", "the rig protocol: serve the simulated rig over XML-RPC, probe a lab's rig adapter", dlppf::RunRig},
    {"sweep", "the distance sweep: the paper's Tables 3-5 and Fig. 20 with ablations, on the simulated rig",
     dlppf::RunSweep},
    {"grasp", "pick-and-place trials on simulated piles with a 2F-85 gripper: the paper's Table 6", dlppf::RunGrasp},
    {"eval", "score pose results (BOP CSV): 5cm5deg, 3cm3deg, ADD(-S), VSD, MSSD, MSPD, AR", dlppf::RunEval},
    {"estimate", "run a pose estimator on a BOP split, write BOP results (CSV)", dlppf::RunEstimate},
    {"vis", "draw a results file's estimates over the images, with the GT and a legend", dlppf::RunVis},
    {"bench", "pose estimators side by side on a BOP split: time per target and recall", dlppf::RunBench},
    {"ppf", "point pair feature models: train one from a mesh", dlppf::RunPpf},
    {"results", "results files: the GT as results, optionally perturbed (checks dlppf eval)", dlppf::RunResults},
};

void Usage(FILE* out) {
  std::fprintf(out,
               "dlppf: benchmark and dataset toolkit for 6D pose estimation (Le et al., combined deep\n"
               "learning and 3D vision for fast and accurate object grasping)\n\n"
               "usage: dlppf <command> [options]   (dlppf <command> --help for its options)\n\ncommands:\n");
  for (const auto& c : kCommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    Usage(stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::vector<std::string> args(argv + 2, argv + argc);
  for (const auto& c : kCommands) {
    if (std::strcmp(argv[1], c.name) != 0) continue;
    try {
      return c.run(args);
    } catch (const dlppf::Error& e) {
      std::fprintf(stderr, "dlppf %s: error: %s\n", c.name, e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "dlppf %s: internal error: %s\n", c.name, e.what());
      return 1;
    }
  }
  std::fprintf(stderr, "dlppf: unknown command '%s' (see dlppf --help)\n", argv[1]);
  return 2;
}
