// dlppf sweep
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "eval/sweep.h"
#include "src/core/error.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf sweep --config FILE --out DIR [--quick] [--resume] [--threads N]\n"
    "                   [--calibration DIR|nominal] [--detector MODEL_DIR] [--quiet]\n"
    "       dlppf sweep --config FILE --export-top DIR [--quick]\n\n"
    "The distance sweep (Le et al., Tables 3-5, Fig. 20) on the simulated rig: every sample of the turntable\n"
    "protocol (objects x steps x repeats) through each configuration of FILE (eval/configs/paper.json:\n"
    "Vidal et al. at 1.0 and 0.85 m, the proposed pipeline at 0.2 m, ablations, the working-distance curve,\n"
    "peer estimators), scored against the calibrated GT and the true GT. Writes DIR/journal.jsonl (one line\n"
    "per sample), then DIR/table3.md, table4.md, table5.md, ablations.md, estimators.md, detectors.md,\n"
    "failures.md (+ failures/*.png), distance_curve.csv, results/*.csv, timings/*.csv and summary.json.\n"
    "Draw figure20.png and distance_curve.png with `python3 -m dlppf.plots sweep DIR`.\n\n"
    "--quick: each configuration's quick repeats and step stride. --resume: continue DIR's journal after a\n"
    "crash or Ctrl-C (same config and mode); the final files equal an uninterrupted run's. --threads: samples\n"
    "in parallel (default 1). --calibration / --detector override the config's calibration folder and\n"
    "compact detector model. --export-top writes the sweep's top views (the same images) as a BOP dataset\n"
    "(split test_top, scene = object, image = step x repeats + repeat) for an external detector such as the\n"
    "paper's Mask R-CNN (`python3 -m dlppf.detect infer`), whose detections file a configuration with\n"
    "\"locate\": \"detections\" reads.\n";

std::string FormatSeconds(double s) {
  char b[32];
  if (s >= 3600)
    std::snprintf(b, sizeof(b), "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(std::fmod(s, 3600) / 60));
  else
    std::snprintf(b, sizeof(b), "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(std::fmod(s, 60)));
  return b;
}

}  // namespace

int RunSweep(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const Args a(argv, {"config", "out", "threads", "calibration", "detector", "stop-after", "export-top"},
               {"quick", "resume", "quiet"});
  SweepConfig config = ReadSweepConfig(a.RequiredString("config"));
  if (a.Has("calibration")) config.calibration = a.String("calibration", "");
  if (a.Has("detector")) config.detector_model = a.String("detector", "");
  config.hash = SweepConfigHash(config);
  if (a.Has("export-top")) {
    const std::string dir = a.String("export-top", "");
    const size_t n = ExportSweepTopViews(config, a.Flag("quick"), dir);
    std::printf("dlppf sweep: wrote %zu top views to %s (split test_top)\n", n, dir.c_str());
    return 0;
  }
  SweepOptions o;
  o.out_dir = a.RequiredString("out");
  o.quick = a.Flag("quick");
  o.resume = a.Flag("resume");
  const double threads = a.Double("threads", 1);
  if (threads < 1 || threads > 256 || threads != std::floor(threads)) ThrowError("", "--threads", "expected an integer in [1, 256]");
  o.threads = static_cast<int>(threads);
  const double stop_after = a.Double("stop-after", 0);
  if (stop_after < 0 || stop_after != std::floor(stop_after)) ThrowError("", "--stop-after", "expected a non-negative integer");
  o.stop_after = static_cast<size_t>(stop_after);
  o.command = "dlppf sweep";
  for (const std::string& s : argv) o.command += " " + s;
  const bool quiet = a.Flag("quiet");
  const bool tty = ::isatty(2);
  double last = -1e9;
  const SweepSummary s = RunSweep(config, o, [&](const SweepProgress& p) {
    if (quiet) return;
    const bool end = p.samples_done == p.samples_total;
    if (!end && p.elapsed_s - last < (tty ? 0.5 : 30.0)) return;
    last = p.elapsed_s;
    std::string line = "sweep: " + std::to_string(p.samples_done) + "/" + std::to_string(p.samples_total) + " samples, " +
                       FormatSeconds(p.elapsed_s) + (p.eta_s > 0 ? ", ETA " + FormatSeconds(p.eta_s) : std::string());
    int shown = 0;
    for (const SweepProgress::Row& r : p.rows) {
      if (r.done == r.total || shown >= 4) continue;
      ++shown;
      line += " | " + r.configuration + " " + std::to_string(r.done) + "/" + std::to_string(r.total);
      if (r.eta_s > 0) line += " ETA " + FormatSeconds(r.eta_s);
    }
    std::fprintf(stderr, tty ? "\r%-150s" : "%s\n", line.c_str());
    if (tty && end) std::fprintf(stderr, "\n");
  });
  for (const std::string& k : s.skipped) std::printf("skipped %s\n", k.c_str());
  if (!s.complete) {
    std::printf("dlppf sweep: stopped after %zu of %zu samples (resume with --resume)\n", s.resumed_samples, s.samples);
    return 3;
  }
  std::printf("dlppf sweep: %zu samples (%zu from the journal), %zu results in %.1f s; wrote %zu files under %s\n", s.samples,
              s.resumed_samples, s.results, s.seconds, s.files.size(), o.out_dir.c_str());
  return 0;
}

}  // namespace dlppf
