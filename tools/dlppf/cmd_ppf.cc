// dlppf ppf train
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "src/core/error.h"
#include "src/core/ply.h"
#include "src/ppf/ppf.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf ppf train --model PLY --out FILE [--sampling REL] [--seed S]\n\n"
    "Builds the point-pair-feature model of a mesh (normal-aware sampling at REL x diameter, default 0.05;\n"
    "features quantised at that step and 12 degrees) and writes it as a versioned binary file.\n";

}  // namespace

int RunPpf(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] != "train") ThrowError("", argv[0], "unknown ppf action, expected train");
  const Args a(rest, {"model", "out", "sampling", "seed"}, {});
  PpfModelOptions o;
  o.sampling_rel = a.Double("sampling", o.sampling_rel);
  o.seed = a.Seed();
  const std::string problem = o.Check();
  if (!problem.empty()) ThrowError("", "--sampling", problem);
  const std::string model_path = a.RequiredString("model");
  const std::string out = a.RequiredString("out");
  const TriangleMesh mesh = ReadPly(model_path);
  if (mesh.faces.empty()) ThrowError(model_path, "element face", "the model has no faces");
  const auto t0 = std::chrono::steady_clock::now();
  const PpfModel m = BuildPpfModel(mesh, o);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  SavePpfModel(out, m);
  std::printf("wrote %s: diameter %.1f mm, %zu points, %zu pairs, built in %.0f ms\n", out.c_str(), m.diameter,
              m.points.size(), m.entries.size(), ms);
  return 0;
}

}  // namespace dlppf
