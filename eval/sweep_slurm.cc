// The sharded sweep as a Slurm job array (one task per shard) and a merge job that waits for the array
// (sbatch --dependency=afterok). The scripts are plain, commented bash, usable by hand.
#include <filesystem>
#include <string>

#include "eval/sweep.h"
#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

// Single quotes for bash (a quote inside becomes '\'').
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string SbatchHeader(const std::string& name, const SlurmOptions& o, const std::string& log) {
  std::string h = "#!/bin/bash\n#SBATCH --job-name=" + name + "\n#SBATCH --output=" + log + "\n#SBATCH --cpus-per-task=" +
                  std::to_string(o.cpus_per_task) + "\n";
  if (!o.partition.empty()) h += "#SBATCH --partition=" + o.partition + "\n";
  if (!o.time_limit.empty()) h += "#SBATCH --time=" + o.time_limit + "\n";
  return h;
}

}  // namespace

std::string SlurmOptions::Check() const {
  if (array_size < 1 || array_size > 10000) return "array size must be in [1, 10000]";
  if (cpus_per_task < 1 || cpus_per_task > 256) return "cpus per task must be in [1, 256]";
  for (char c : partition)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == ','))
      return "partition: letters, digits, '_', '-' and ',' only, got '" + partition + "'";
  for (char c : time_limit)
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == ':' || c == '-'))
      return "time: Slurm's [days-]hours:minutes:seconds, got '" + time_limit + "'";
  if (dlppf_binary.empty() || !fs::path(dlppf_binary).is_absolute()) return "the dlppf binary needs an absolute path";
  if (workdir.empty() || !fs::path(workdir).is_absolute()) return "the working directory needs an absolute path";
  return "";
}

SlurmScripts WriteSlurmScripts(const SweepConfig& config, const std::string& out_dir, const SlurmOptions& o) {
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "slurm options", e);
  const fs::path out = fs::absolute(out_dir);
  const fs::path slurm = out / "slurm";
  MakeDirectories(slurm.string());
  const std::string n = std::to_string(o.array_size);
  const std::string name = "dlppf-" + fs::path(config.path).stem().string();
  const std::string common = " --config " + Quote(config.path) + " --out " + Quote(out.string()) +
                             " --threads " + std::to_string(o.cpus_per_task) + (o.extra_args.empty() ? "" : " " + o.extra_args);
  SlurmScripts s;
  s.array_script = (slurm / "shards.sbatch").string();
  s.merge_script = (slurm / "merge.sbatch").string();
  WriteFileAtomic(s.array_script,
                  SbatchHeader(name, o, (slurm / "shard_%a.out").string()) + "#SBATCH --array=0-" + std::to_string(o.array_size - 1) +
                      "\n"
                      "# One shard of the sweep per array task: the samples a hash of their id gives to shard <task id> of " + n + ",\n"
                      "# journalled in " + (out / "shards").string() + "/shard_<id>_of_" + n + ".jsonl. A task that failed\n"
                      "# or was killed resumes its journal when re-submitted alone: sbatch --array=<id> " + s.array_script + "\n"
                      "# Config " + config.path + " (hash " + config.hash + ").\n"
                      "set -euo pipefail\n"
                      "cd " + Quote(o.workdir) + "\n" +
                      Quote(o.dlppf_binary) + " sweep" + common + " --shard \"${SLURM_ARRAY_TASK_ID}/" + n + "\" --quiet\n");
  WriteFileAtomic(s.merge_script,
                  SbatchHeader(name + "-merge", o, (slurm / "merge.out").string()) +
                      "# After every shard succeeded (submitted with --dependency=afterok:<array job>): merges the\n"
                      "# shards into " + (out / "journal.jsonl").string() + " and writes the reports, the same files as\n"
                      "# a single-machine run.\n"
                      "set -euo pipefail\n"
                      "cd " + Quote(o.workdir) + "\n" +
                      Quote(o.dlppf_binary) + " sweep merge " + Quote(out.string()) + " --config " + Quote(config.path) +
                      " --threads " + std::to_string(o.cpus_per_task) + (o.extra_args.empty() ? "" : " " + o.extra_args) + "\n");
  fs::permissions(s.array_script, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  fs::permissions(s.merge_script, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  return s;
}

}  // namespace dlppf
