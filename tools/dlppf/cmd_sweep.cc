// dlppf sweep
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/sweep.h"
#include "datasets/objects/object_set.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf sweep --config FILE --out DIR [--quick] [--resume] [--threads N]\n"
    "                   [--calibration DIR|nominal] [--detector MODEL_DIR] [--models DIR] [--quiet]\n"
    "                   [--shard K/N | --slurm [--array-size N] [--partition P] [--time T]]\n"
    "       dlppf sweep merge DIR [--config FILE] [--quick] [--calibration ...] [--detector ...] [--threads N]\n"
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
    "compact detector model; --models DIR runs the protocol on a models folder's objects (dlppf objects\n"
    "import; its configurations must locate them: oracle, or a detector trained on them). --export-top\n"
    "writes the sweep's top views (the same images) as a BOP dataset\n"
    "(split test_top, scene = object, image = step x repeats + repeat) for an external detector such as the\n"
    "paper's Mask R-CNN (`python3 -m dlppf.detect infer`), whose detections file a configuration with\n"
    "\"locate\": \"detections\" reads.\n\n"
    "On a cluster: --shard K/N runs only the samples a hash of their id gives to shard K of N (journalled in\n"
    "DIR/shards/shard_K_of_N.jsonl, resumed when re-run) and writes no reports; `dlppf sweep merge DIR`\n"
    "checks that every shard of one N is there, complete, from this config, mode and revision, and writes\n"
    "the same files as a single run. --slurm writes DIR/slurm/shards.sbatch (a job array of --array-size\n"
    "shards, default 8, each with --threads CPUs) and DIR/slurm/merge.sbatch, submits both with sbatch\n"
    "(the merge with --dependency=afterok on the array) and prints the job ids. DIR, FILE and the models\n"
    "must be on a filesystem every node sees.\n";

std::string FormatSeconds(double s) {
  char b[32];
  if (s >= 3600)
    std::snprintf(b, sizeof(b), "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(std::fmod(s, 3600) / 60));
  else
    std::snprintf(b, sizeof(b), "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(std::fmod(s, 60)));
  return b;
}

}  // namespace

namespace {

// The command the reports are stamped with: what decides the results (not --out, --threads, sharding),
// so a merged sweep's reports equal a single run's.
std::string CanonicalCommand(const SweepConfig& config, const Args& a) {
  std::string c = "dlppf sweep --config " + config.path;
  if (a.Flag("quick")) c += " --quick";
  if (a.Has("calibration")) c += " --calibration " + a.String("calibration", "");
  if (a.Has("detector")) c += " --detector " + a.String("detector", "");
  if (a.Has("models")) c += " --models " + a.String("models", "");
  return c;
}

SweepConfig LoadConfig(const Args& a, const std::string& path) {
  SweepConfig config = ReadSweepConfig(path);
  if (a.Has("calibration")) config.calibration = a.String("calibration", "");
  if (a.Has("detector")) config.detector_model = a.String("detector", "");
  if (a.Has("models")) {
    // A lab's own objects: the protocol on every object of the models folder.
    const std::string dir = a.String("models", "");
    if (!DirectoryExists(dir)) ThrowError(dir, "--models", "not a directory");
    config.object_set = std::filesystem::absolute(dir).lexically_normal().string();
    config.objects = ObjectSet::Get(config.object_set).Ids();
    if (const std::string e = config.Check(); !e.empty()) ThrowError(path, "--models", e);
  }
  config.hash = SweepConfigHash(config);
  return config;
}

int Threads(const Args& a) {
  const double threads = a.Double("threads", 1);
  if (threads < 1 || threads > 256 || threads != std::floor(threads)) ThrowError("", "--threads", "expected an integer in [1, 256]");
  return static_cast<int>(threads);
}

// dlppf sweep merge DIR [--config FILE] ...
int RunSweepMerge(const std::vector<std::string>& argv) {
  const Args a(std::vector<std::string>(argv.begin() + 2, argv.end()), {"config", "threads", "calibration", "detector", "models"},
               {"quick", "quiet"});
  const std::string dir = argv[1];
  std::string config_path = a.String("config", "");
  if (config_path.empty()) {
    // The config the shards were run with (their first header names it).
    std::string found;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(dir) / "shards", ec))
      if (e.path().extension() == ".jsonl" && (found.empty() || e.path().string() < found)) found = e.path().string();
    if (found.empty()) ThrowError(dir, "shards", "no shard journals here (run `dlppf sweep ... --shard K/N` first)");
    std::ifstream in(found);
    std::string line;
    std::getline(in, line);
    try {
      config_path = nlohmann::json::parse(line).at("config_path").get<std::string>();
    } catch (const std::exception&) {
      ThrowError(found, "header.config_path", "unreadable: give --config");
    }
  }
  const SweepConfig config = LoadConfig(a, config_path);
  SweepOptions o;
  o.out_dir = dir;
  o.quick = a.Flag("quick");
  o.threads = Threads(a);
  const SweepSummary s = MergeSweepShards(config, o);
  std::printf("dlppf sweep merge: %zu samples from the shards, %zu results; wrote %zu files under %s\n", s.samples, s.results,
              s.files.size(), dir.c_str());
  return 0;
}

}  // namespace

int RunSweep(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  if (!argv.empty() && argv[0] == "merge") {
    if (argv.size() < 2 || argv[1].rfind("--", 0) == 0) ThrowError("", "merge", "expected the sweep's folder: dlppf sweep merge DIR");
    return RunSweepMerge(argv);
  }
  const Args a(argv, {"config", "out", "threads", "calibration", "detector", "models", "stop-after", "export-top", "shard",
                      "array-size", "partition", "time"},
               {"quick", "resume", "quiet", "slurm"});
  const SweepConfig config = LoadConfig(a, a.RequiredString("config"));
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
  o.threads = Threads(a);
  const double stop_after = a.Double("stop-after", 0);
  if (stop_after < 0 || stop_after != std::floor(stop_after)) ThrowError("", "--stop-after", "expected a non-negative integer");
  o.stop_after = static_cast<size_t>(stop_after);
  o.command = CanonicalCommand(config, a);
  a.Shard("shard", &o.shard_index, &o.shard_count);
  if (a.Flag("slurm")) {
    if (a.Has("shard")) ThrowError("", "--slurm", "--shard is what each array task gets: give --array-size instead");
    SlurmOptions so;
    const double n = a.Double("array-size", 8);
    if (n < 1 || n > 10000 || n != std::floor(n)) ThrowError("", "--array-size", "expected an integer in [1, 10000]");
    so.array_size = static_cast<int>(n);
    so.partition = a.String("partition", "");
    so.time_limit = a.String("time", "");
    so.cpus_per_task = o.threads;
    so.dlppf_binary = std::filesystem::canonical("/proc/self/exe").string();
    so.workdir = std::filesystem::current_path().string();
    for (const char* f : {"quick"})
      if (a.Flag(f)) so.extra_args += std::string(so.extra_args.empty() ? "" : " ") + "--" + f;
    for (const char* k : {"calibration", "detector", "models"})
      if (a.Has(k)) so.extra_args += std::string(so.extra_args.empty() ? "" : " ") + "--" + k + " '" + a.String(k, "") + "'";
    const SlurmScripts scripts = WriteSlurmScripts(config, o.out_dir, so);
    std::printf("dlppf sweep: wrote %s and %s\n", scripts.array_script.c_str(), scripts.merge_script.c_str());
    auto submit = [](const std::string& args) {
      const std::string cmd = "sbatch --parsable " + args + " 2>&1";
      std::string out;
      if (FILE* p = ::popen(cmd.c_str(), "r")) {
        char b[512];
        while (std::fgets(b, sizeof(b), p)) out += b;
        const int rc = ::pclose(p);
        while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
        for (char& c : out)
          if (c == '\n' || c == '\r') c = ' ';  // one line of error
        if (rc != 0) ThrowError("", "sbatch", "failed (" + out + "); the scripts are written and can be submitted by hand");
      }
      const std::string id = out.substr(0, out.find(';'));  // "jobid[;cluster]"
      if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
        ThrowError("", "sbatch", "unexpected answer '" + out + "'");
      return id;
    };
    const std::string array_id = submit("'" + scripts.array_script + "'");
    const std::string merge_id = submit("--dependency=afterok:" + array_id + " '" + scripts.merge_script + "'");
    std::printf("submitted array job %s (%d shards) and merge job %s (afterok:%s)\n", array_id.c_str(), so.array_size,
                merge_id.c_str(), array_id.c_str());
    return 0;
  }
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
  if (o.shard_count > 0) {
    std::printf("dlppf sweep: shard %d/%d %s in %.1f s; merge with `dlppf sweep merge %s`\n", o.shard_index, o.shard_count,
                s.complete ? "complete" : "stopped (resume by running it again)", s.seconds, o.out_dir.c_str());
    return s.complete ? 0 : 3;
  }
  if (!s.complete) {
    std::printf("dlppf sweep: stopped after %zu of %zu samples (resume with --resume)\n", s.resumed_samples, s.samples);
    return 3;
  }
  std::printf("dlppf sweep: %zu samples (%zu from the journal), %zu results in %.1f s; wrote %zu files under %s\n", s.samples,
              s.resumed_samples, s.results, s.seconds, s.files.size(), o.out_dir.c_str());
  return 0;
}

}  // namespace dlppf
