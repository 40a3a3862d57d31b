// The sweep's runner: the configurations a run takes, their models, the samples pending in the journal
// run on one rig per worker thread (sweep_rig.cc), then the GT (sweep_gt.cc), the failure views and the
// hand-off to the reports (sweep_report.cc). The journal is sweep_journal.cc, the top-view export
// sweep_export.cc, the shards' merge sweep_merge.cc.

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "datasets/objects/catalogue.h"
#include "datasets/objects/object_set.h"
#include "eval/sweep_internal.h"
#include "eval/sweep_rig.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/seed.h"

namespace dlppf {

namespace fs = std::filesystem;
using Json = nlohmann::json;

ActiveDistanceOptions AutoDistanceOptions(const SweepConfig& config) {
  const StereoDepthModel hand = D435Depth(config.hand_mode);
  ActiveDistanceOptions o;
  o.view = DepthViewOf(hand);
  return o;
}

uint64_t ViewKey(const SweepConfiguration& c) {
  uint64_t h = 0;
  const std::string distance = c.auto_distance ? std::string("auto") : std::to_string(std::lround(c.distance_mm * 10));
  const std::string s = ModeName(c.view) + ("|" + distance + "|") +
                        (c.view == SweepView::kFar ? std::string("-") : ModeName(c.locate) + ("|" + c.detections_file));
  for (unsigned char ch : s) h = MixSeed(h, ch);
  return h;
}

namespace {

// The configurations a run takes (a detections configuration without its file is skipped, with a note)
// and what they need: detections files, the detector, the estimators.
struct ActiveConfigurations {
  std::vector<const SweepConfiguration*> active;
  std::map<std::string, std::vector<Detection2D>> detection_files;
  bool need_detector = false;
  std::set<std::string> methods;
};

ActiveConfigurations SelectConfigurations(const SweepConfig& config, const SweepOptions& options,
                                          std::vector<std::string>* skipped) {
  ActiveConfigurations a;
  for (const SweepConfiguration& c : config.configurations) {
    if (options.quick && !c.in_quick) {
      skipped->push_back(c.name + ": full protocol only (\"quick\": false)");
      continue;
    }
    if (c.locate == SweepLocate::kDetections) {
      if (!FileExists(c.detections_file)) {
        skipped->push_back(c.name + ": no detections file " + c.detections_file);
        continue;
      }
      if (!a.detection_files.count(c.detections_file)) a.detection_files[c.detections_file] = ReadDetections(c.detections_file);
    }
    a.need_detector |= c.locate == SweepLocate::kDetector;
    a.methods.insert(c.estimator);
    a.active.push_back(&c);
  }
  Require(!a.active.empty(), config.path, "configurations", "nothing to run (every configuration was skipped)");
  if (a.need_detector) {
    Require(!config.detector_model.empty(), config.path, "detector.model",
            "configurations locate with the detector: give the compact model folder (--detector)");
    Require(FileExists((fs::path(config.detector_model) / "compact.onnx").string()), config.detector_model,
            "detector.model", "no compact.onnx (train it with `bash tools/detector.sh`)");
  }
  return a;
}

// The objects' models (the catalogue, as BOP models/) and an estimator of each method over them.
struct SweepModels {
  std::string dir;
  std::map<std::string, std::unique_ptr<PoseEstimator>> store;
  std::map<std::string, const PoseEstimator*> estimators;
  std::map<int, double> diameters;
};

SweepModels PrepareModels(const SweepConfig& config, const SweepOptions& options, const std::set<std::string>& methods) {
  SweepModels m;
  m.dir = (fs::path(options.out_dir) / "models").string();
  if (!FileExists((fs::path(m.dir) / "models_info.json").string()))
    ObjectSet::Get(config.object_set).Export(options.out_dir, CatalogueOptions(), config.objects);
  for (const std::string& method : methods) {
    m.store[method] = MakePoseEstimator(method, m.dir);
    m.estimators[method] = m.store[method].get();
  }
  m.diameters = DiametersFromModelsInfo((fs::path(m.dir) / "models_info.json").string());
  return m;
}

// The samples (object, step, repeat) that at least one active configuration takes, in a fixed order.
std::vector<SampleKey> SweepSampleKeys(const SweepConfig& config, const std::vector<const SweepConfiguration*>& active,
                                       bool quick) {
  const int P = config.MaxRepeats(quick);
  std::vector<SampleKey> keys;
  for (int obj : config.objects)
    for (int step = 0; step < config.steps; ++step)
      for (int rep = 0; rep < P; ++rep) {
        const SampleKey k{obj, step, rep};
        bool any = false;
        for (const SweepConfiguration* c : active) any |= Applies(*c, k, quick);
        if (any) keys.push_back(k);
      }
  return keys;
}

// Runs the samples of `pending` on `threads` rigs, each journalled as it completes (progress per
// configuration, stop_after); returns the number journalled in this run.
struct SweepRunState {
  const SweepConfig* config;
  const SweepOptions* options;
  const RigCalibration* cal;
  const ActiveConfigurations* configs;
  const SweepModels* models;
  const std::vector<SampleKey>* keys;
  std::chrono::steady_clock::time_point t_start;
};

void RunPendingSamples(const SweepRunState& st, const std::vector<size_t>& pending, SweepJournal* journal,
                       std::map<size_t, SweepSample>* done, const std::function<void(const SweepProgress&)>& progress) {
  const SweepConfig& config = *st.config;
  const SweepOptions& options = *st.options;
  const std::vector<SampleKey>& keys = *st.keys;
  const std::vector<const SweepConfiguration*>& active = st.configs->active;
  const int P_full = config.MaxRepeats(false);
  // Progress per configuration.
  std::map<std::string, size_t> total_of, done_of;
  for (size_t i = 0; i < keys.size(); ++i)
    for (const SweepConfiguration* c : active)
      if (Applies(*c, keys[i], options.quick)) {
        ++total_of[c->name];
        if (done->count(i)) ++done_of[c->name];
      }
  std::map<std::string, double> seconds_of;  // measured this run, per configuration
  std::map<std::string, size_t> run_of;
  std::mutex mu;
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  size_t journalled = 0;
  std::exception_ptr failure;
  auto report = [&]() {
    if (!progress) return;
    SweepProgress p;
    p.samples_total = keys.size();
    p.samples_done = done->size();
    p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - st.t_start).count();
    // A configuration's ETA: its own mean time per sample (this run) x its samples left, over the
    // threads; the sweep's is the sum (the configurations share the threads).
    for (const SweepConfiguration* c : active) {
      SweepProgress::Row row{c->name, done_of[c->name], total_of[c->name], 0.0};
      if (run_of[c->name] > 0) row.eta_s = seconds_of[c->name] / run_of[c->name] * (row.total - row.done) / options.threads;
      p.eta_s += row.eta_s;
      p.rows.push_back(row);
    }
    progress(p);
  };
  report();
  auto worker = [&]() {
    try {
      SweepRig rig(config, *st.cal, st.models->estimators, st.models->diameters);
      if (st.configs->need_detector) rig.LoadDetector(config.detector_model);
      while (!stop) {
        const size_t n = next++;
        if (n >= pending.size()) break;
        const size_t i = pending[n];
        std::vector<const SweepConfiguration*> cs;
        for (const SweepConfiguration* c : active)
          if (Applies(*c, keys[i], options.quick)) cs.push_back(c);
        std::map<std::string, double> sec;
        SweepSample s = rig.Process(i, keys[i], cs, st.configs->detection_files, keys[i].step * P_full + keys[i].rep, &sec);
        const std::string line = SampleToJson(s).dump();
        std::lock_guard<std::mutex> lock(mu);
        if (stop) break;
        journal->Append(line);
        for (const SweepConfiguration* c : cs) {
          ++done_of[c->name];
          ++run_of[c->name];
          seconds_of[c->name] += sec[c->name];
        }
        (*done)[i] = std::move(s);
        ++journalled;
        if (options.stop_after > 0 && journalled >= options.stop_after) stop = true;
        report();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!failure) failure = std::current_exception();
      stop = true;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < options.threads; ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

// The failure overlays' views, re-rendered on a rig of their own from the samples' seeds: the report
// writer gets images, not the simulator.
void RenderFailureViews(const SweepConfig& config, const RigCalibration& cal, const SweepModels& models, SweepReportInput* in) {
  std::map<size_t, const SweepSample*> by_index;
  for (const SweepSample& s : in->samples) by_index[s.index] = &s;
  std::map<std::string, const SweepConfiguration*> by_name;
  for (const SweepConfiguration* c : in->active) by_name[c->name] = c;
  SweepRig rig(config, cal, models.estimators, models.diameters);
  for (const SweepViewKey& key : SweepFailureViews(*in)) {
    SweepFailureView& v = in->failure_views[key];
    v.rgb = rig.RenderView(*by_index.at(key.first), *by_name.at(key.second), &v.K, &v.T_base_cam);
  }
}
}  // namespace

SweepSummary RunSweep(const SweepConfig& config, const SweepOptions& options,
                      const std::function<void(const SweepProgress&)>& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  if (const std::string e = config.Check(); !e.empty()) ThrowError(config.path, "", e);
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "sweep options", e);
  SweepSummary summary;
  MakeDirectories(options.out_dir);
  const RigLayout layout;
  const RigCalibration cal = LoadSweepCalibration(config, layout);
  const ActiveConfigurations configs = SelectConfigurations(config, options, &summary.skipped);
  const SweepModels models = PrepareModels(config, options, configs.methods);
  const std::vector<SampleKey> keys = SweepSampleKeys(config, configs.active, options.quick);
  summary.samples = keys.size();

  // The journal (this shard's, when sharded): what it holds is done; the rest of this run's samples pend.
  std::map<size_t, SweepSample> done;
  const bool sharded = options.shard_count > 0;
  const std::string header = sharded ? ShardHeader(config, options) : JournalHeader(config, options.quick);
  const std::string journal_path = sharded ? ShardJournalPath(options.out_dir, options.shard_index, options.shard_count)
                                           : (fs::path(options.out_dir) / "journal.jsonl").string();
  if (sharded) MakeDirectories(fs::path(journal_path).parent_path().string());
  SweepJournal journal(journal_path, header, options.resume || sharded, &done);
  summary.resumed_samples = done.size();
  auto mine = [&](size_t i) {
    return !sharded || SweepShardOf(keys[i].obj, keys[i].step, keys[i].rep, options.shard_count) == options.shard_index;
  };
  for (const auto& [i, s] : done)
    Require(i < keys.size() && mine(i) && s.obj == keys[i].obj && s.step == keys[i].step && s.rep == keys[i].rep,
            journal_path, "sample " + std::to_string(i), "does not match the config's sample list");
  std::vector<size_t> pending;
  size_t owned = 0;
  for (size_t i = 0; i < keys.size(); ++i) {
    if (!mine(i)) continue;
    ++owned;
    if (!done.count(i)) pending.push_back(i);
  }
  Require(!options.require_complete || pending.empty(), journal_path, "samples",
          std::to_string(pending.size()) + " of " + std::to_string(owned) + " samples are missing (sample " +
              (pending.empty() ? std::string() : std::to_string(pending.front())) + " first): a shard is incomplete");
  RunPendingSamples({&config, &options, &cal, &configs, &models, &keys, t_start}, pending, &journal, &done, progress);
  if (done.size() < owned || sharded) {
    // A shard writes no reports: `dlppf sweep merge` does, once every shard is complete.
    summary.complete = done.size() == owned;
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return summary;
  }

  // Every sample is journalled: the reports come from the journal as read back, so an interrupted and
  // resumed sweep writes exactly what an uninterrupted one does.
  std::map<size_t, SweepSample> all;
  { SweepJournal reread(journal_path, header, true, &all); }
  SweepReportInput in;
  in.config = &config;
  in.options = &options;
  in.active = configs.active;
  in.skipped = summary.skipped;
  for (auto& [i, s] : all) in.samples.push_back(std::move(s));
  in.gt = CalibrateSweepGt(config, options, cal);
  in.calibration = cal;
  in.models_dir = models.dir;
  RenderFailureViews(config, cal, models, &in);
  summary.files = WriteSweepReports(in);
  for (const SweepSample& s : in.samples) summary.results += s.results.size();
  summary.complete = true;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return summary;
}

}  // namespace dlppf
