// `dlppf sweep merge`: the shards' journals checked (one N, one config and mode, one revision, each
// shard once and complete) and merged into the one journal an unsharded run writes, then its reports.
#include <algorithm>
#include <filesystem>
#include <fstream>

#include "eval/sweep_internal.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/provenance.h"

namespace dlppf {

namespace fs = std::filesystem;
using Json = nlohmann::json;

SweepSummary MergeSweepShards(const SweepConfig& config, const SweepOptions& options) {
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "sweep options", e);
  const fs::path dir = fs::path(options.out_dir) / "shards";
  Require(DirectoryExists(dir.string()), dir.string(), "", "no shards here (run `dlppf sweep ... --shard K/N` first)");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file() && entry.path().extension() == ".jsonl") files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());
  Require(!files.empty(), dir.string(), "", "no shard journals (*.jsonl)");
  // Every shard's header: one N, the config's hash and mode, one revision (this binary's), each k once.
  int n = -1;
  std::string revision, command;
  std::map<int, std::string> by_index;
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::string line;
    Require(static_cast<bool>(std::getline(in, line)), f, "header", "empty shard journal");
    Json h;
    try {
      h = Json::parse(line);
    } catch (const std::exception& e) {
      ThrowError(f, "header", std::string("not JSON: ") + e.what());
    }
    Require(h.value("format", "") == "dlppf-sweep-shard-1", f, "header.format", "expected dlppf-sweep-shard-1");
    Require(h.value("config_hash", "") == config.hash, f, "header.config_hash",
            "written for another config (hash " + h.value("config_hash", "") + ", this config's is " + config.hash + ")");
    Require(h.value("quick", !options.quick) == options.quick, f, "header.quick",
            std::string("written in ") + (options.quick ? "full" : "quick") + " mode");
    Require(h.contains("shard") && h["shard"].is_array() && h["shard"].size() == 2, f, "header.shard", "expected [k, n]");
    const int k = h["shard"][0].get<int>(), nn = h["shard"][1].get<int>();
    if (n < 0) {
      n = nn;
      revision = h.value("revision", "");
      command = h.value("command", "");
    }
    Require(nn == n, f, "header.shard", "a shard of " + std::to_string(nn) + ", the others are of " + std::to_string(n));
    Require(h.value("revision", "") == revision, f, "header.revision",
            "from revision " + h.value("revision", "") + ", the others from " + revision);
    const auto dup = by_index.find(k);
    if (dup != by_index.end())
      ThrowError(f, "header.shard", "shard " + std::to_string(k) + "/" + std::to_string(n) + " duplicated (also " + dup->second + ")");
    by_index[k] = f;
  }
  Require(revision == GitRevision(), files.front(), "header.revision",
          "the shards are from revision " + revision + ", this dlppf from " + GitRevision() + ": merge with the binary that ran them");
  for (int k = 0; k < n; ++k)
    Require(by_index.count(k), dir.string(), "shards", "shard " + std::to_string(k) + "/" + std::to_string(n) + " is missing");

  std::map<size_t, std::string> lines;
  for (const auto& [k, f] : by_index) {
    std::map<size_t, SweepSample> samples;
    {
      std::ifstream in(f, std::ios::binary);
      std::string first;
      std::getline(in, first);
      SweepJournal j(f, first, true, &samples);
    }
    for (const auto& [i, s] : samples) {
      const int owner = SweepShardOf(s.obj, s.step, s.rep, n);
      Require(owner == k, f, "sample " + std::to_string(i), "belongs to shard " + std::to_string(owner));
      Require(!lines.count(i), f, "sample " + std::to_string(i), "duplicated across shards");
      lines[i] = SampleToJson(s).dump();
    }
  }
  // The merged journal (samples in order) is what a single run leaves; RunSweep then finds nothing to do
  // and writes the reports from it, exactly as after an uninterrupted run.
  std::string journal = JournalHeader(config, options.quick) + "\n";
  for (const auto& [i, line] : lines) journal += line + "\n";
  const std::string journal_path = (fs::path(options.out_dir) / "journal.jsonl").string();
  WriteFileAtomic(journal_path, journal);
  SweepOptions ro = options;
  ro.resume = true;
  ro.shard_count = 0;
  ro.command = command;
  ro.stop_after = 0;
  ro.require_complete = true;
  try {
    return RunSweep(config, ro);
  } catch (...) {
    std::error_code ec;
    fs::remove(journal_path, ec);  // nothing half-merged stays behind
    throw;
  }
}

}  // namespace dlppf
