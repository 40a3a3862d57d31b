// The distance sweep: config validation (errors name the key), a smoke sweep that writes every report
// with sane values, and resume after a kill giving byte-identical results.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "datasets/bop.h"
#include "datasets/objects/object_set.h"
#include "eval/sweep.h"
#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

std::string ErrorOf(const std::string& text) {
  try {
    ParseSweepConfig(text, "bad.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A small config: the duck (obj 3), two turntable steps, one repeat; the target located by its GT box
// (the oracle) so that no trained detector is needed.
std::string SmokeConfig(bool with_far = true) {
  // The far view with the crop (the baseline's PPF over the whole scene takes ~8 s: tests/python runs it).
  std::string far = with_far
                        ? R"({"name": "crop_850", "group": "ablation", "view": "far", "distance_mm": 850, "locate": "oracle", "crop": "size"},)"
                        : "";
  return R"({
  "format": "dlppf-sweep-1",
  "protocol": {"objects": [3], "steps": 2, "step_deg": 30, "seed": 3},
  "calibration": "nominal",
  "defaults": {"repeats": 1, "quick_repeats": 1},
  "configurations": [)" +
         far + R"(
    {"name": "proposed_200", "view": "move", "distance_mm": 200, "locate": "oracle", "crop": "size"},
    {"name": "move_200_nocrop", "group": "ablation", "view": "move", "distance_mm": 200, "locate": "oracle"},
    {"name": "proposed_auto", "view": "move", "distance_mm": "auto", "locate": "oracle", "crop": "size"},
    {"name": "maskrcnn_200", "view": "move", "distance_mm": 200, "locate": "detections",
     "detections_file": "/nonexistent/detections.json", "crop": "size"}
  ],
  "curve": {"from_mm": 200, "to_mm": 300, "step_mm": 100, "locate": "oracle"}
})";
}

std::string TempDir(const std::string& name) {
  const std::string d = testing::TempDir() + "/dlppf_sweep_" + name + "_" + std::to_string(getpid());
  fs::remove_all(d);
  return d;
}

// A sweep into `dir` on `threads` threads.
SweepOptions SweepInto(const std::string& dir, int threads = 2) {
  SweepOptions o;
  o.out_dir = dir;
  o.threads = threads;
  return o;
}

std::vector<std::string> CsvLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

TEST(SweepConfigTest, ErrorsNameTheKey) {
  EXPECT_NE(ErrorOf("{").find("bad.json: not valid JSON"), std::string::npos) << ErrorOf("{");
  EXPECT_NE(ErrorOf(R"({"format": "x"})").find("bad.json: format: expected \"dlppf-sweep-1\""), std::string::npos);
  const std::string typo = ErrorOf(R"({"format": "dlppf-sweep-1", "configurations": [{"name": "a", "distanse_mm": 1}]})");
  EXPECT_NE(typo.find("configurations[0].distanse_mm: unknown key"), std::string::npos) << typo;
  const std::string range = ErrorOf(R"({"format": "dlppf-sweep-1", "configurations": [{"name": "a", "distance_mm": 5}]})");
  EXPECT_NE(range.find("configurations[0].distance_mm: expected a number in [150, 1500]"), std::string::npos) << range;
  const std::string view = ErrorOf(R"({"format": "dlppf-sweep-1", "configurations": [{"name": "a", "view": "move"}]})");
  EXPECT_NE(view.find("configurations[0]: a move view needs a located target"), std::string::npos) << view;
  const std::string proto = ErrorOf(R"({"format": "dlppf-sweep-1", "protocol": {"objects": [0]}, "configurations": [{"name": "a"}]})");
  EXPECT_NE(proto.find("protocol.objects: expected ids of the paper set (1, 2, 3, 4, 5, 6, 7, 8, 9), got 0"),
            std::string::npos) << proto;
  const std::string dup = ErrorOf(R"({"format": "dlppf-sweep-1", "configurations": [{"name": "a"}, {"name": "a"}]})");
  EXPECT_NE(dup.find("the name a twice"), std::string::npos) << dup;
  const std::string est = ErrorOf(R"({"format": "dlppf-sweep-1", "configurations": [{"name": "a"}],
    "estimators": {"methods": ["ppf"], "on": ["b"]}})");
  EXPECT_NE(est.find("estimators.on: expected names of configurations"), std::string::npos) << est;
  EXPECT_NE(ErrorOf(R"({"format": "dlppf-sweep-1", "configurations": [{"name": "a", "estimator": "icp"}]})")
                .find("configurations[0].estimator: expected one of"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"format": "dlppf-sweep-1", "configurations": [{"name": "a", "crop": "plane"}]})")
                .find("configurations[0].crop: expected one of"),
            std::string::npos);
  EXPECT_THROW(ReadSweepConfig("/nonexistent/paper.json"), Error);
  // Check() catches what a program (not the parser) sets wrong.
  SweepConfiguration k;
  k.name = "a";
  EXPECT_EQ(k.Check(), "");
  k.estimator = "icp";
  EXPECT_NE(k.Check().find("estimator: unknown method 'icp'"), std::string::npos) << k.Check();
  k.estimator = "ppf";
  k.view = SweepView::kMove;
  EXPECT_NE(k.Check().find("located target"), std::string::npos);
  // The modes' names round trip; an unknown name is refused and leaves the mode as it was.
  for (SweepLocate m : {SweepLocate::kNone, SweepLocate::kDetector, SweepLocate::kDetections, SweepLocate::kOracle}) {
    SweepLocate back = SweepLocate::kNone;
    EXPECT_TRUE(ParseMode(ModeName(m), &back));
    EXPECT_EQ(back, m);
  }
  for (SweepCrop m : {SweepCrop::kNone, SweepCrop::kSize, SweepCrop::kPlanes}) {
    SweepCrop back = SweepCrop::kNone;
    EXPECT_TRUE(ParseMode(ModeName(m), &back));
    EXPECT_EQ(back, m);
  }
  SweepView v = SweepView::kFar;
  EXPECT_FALSE(ParseMode("near", &v));
  EXPECT_EQ(v, SweepView::kFar);
  HandStereo st = HandStereo::kAnalytic;
  EXPECT_TRUE(ParseMode("sgbm", &st));
  EXPECT_EQ(st, HandStereo::kSgbm);
}

TEST(SweepConfigTest, AutoDistanceIsForMoveViewsOnly) {
  const std::string head = R"({"format": "dlppf-sweep-1", "configurations": [)";
  const SweepConfig c = ParseSweepConfig(
      head + R"({"name": "a", "view": "move", "distance_mm": "auto", "locate": "oracle", "crop": "size"},
                 {"name": "b", "view": "move", "distance_mm": 200, "locate": "oracle", "crop": "size"}]})",
      "auto.json");
  ASSERT_EQ(c.configurations.size(), 2u);
  EXPECT_TRUE(c.configurations[0].auto_distance);
  EXPECT_FALSE(c.configurations[1].auto_distance);
  EXPECT_NE(c.configurations[0].Signature(), c.configurations[1].Signature());
  EXPECT_NE(c.configurations[0].Signature().find("|auto|"), std::string::npos);
  EXPECT_NE(ErrorOf(head + R"({"name": "a", "view": "far", "distance_mm": "auto"}]})").find("for move views"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"({"name": "a", "view": "move", "distance_mm": "near", "locate": "oracle"}]})")
                .find("configurations[0].distance_mm: expected a number in [150, 1500] or \"auto\""),
            std::string::npos)
      << ErrorOf(head + R"({"name": "a", "view": "move", "distance_mm": "near", "locate": "oracle"}]})");
}

TEST(SweepConfigTest, PaperConfigExpandsCurveAndEstimators) {
  const SweepConfig c = ReadSweepConfig(std::string(DLPPF_SOURCE_DIR) + "/eval/configs/paper.json");
  std::map<std::string, const SweepConfiguration*> by_name;
  for (const SweepConfiguration& k : c.configurations) by_name[k.name] = &k;
  for (const char* n : {"vidal_1000", "vidal_850", "proposed_200", "proposed_auto", "proposed_200_maskrcnn", "crop_1000", "move_200_nocrop",
                        "oracle_200", "curve_200", "curve_1000", "est_pcl-ppf@proposed_200", "est_opencv-ppf@crop_1000"})
    EXPECT_TRUE(by_name.count(n)) << n;
  // The baseline: the whole-scene PPF settings, with the support planes kept; the ablation removes them.
  EXPECT_EQ(by_name["vidal_1000"]->estimator, "ppf-scene");
  EXPECT_EQ(by_name["vidal_1000"]->crop, SweepCrop::kNone);
  ASSERT_TRUE(by_name.count("vidal_1000_planes"));
  EXPECT_EQ(by_name["vidal_1000_planes"]->crop, SweepCrop::kPlanes);
  EXPECT_EQ(by_name["vidal_1000_cropopts"]->estimator, "ppf");
  EXPECT_EQ(by_name["proposed_200"]->repeats, 25);  // the paper's 9 x 12 x 25 = 2700 samples
  EXPECT_EQ(c.objects.size() * c.steps * by_name["proposed_200"]->repeats, 2700u);
  EXPECT_EQ(by_name["curve_500"]->view, SweepView::kMove);
  EXPECT_TRUE(by_name["proposed_auto"]->auto_distance);
  EXPECT_EQ(by_name["proposed_auto"]->locate, SweepLocate::kDetector);
  EXPECT_EQ(by_name["curve_200"]->Signature(), by_name["proposed_200"]->Signature());  // computed once
  EXPECT_FALSE(by_name["est_pcl-ppf@proposed_200"]->in_quick);
  EXPECT_EQ(c.hash.size(), 16u);
}

TEST(SweepConfigTest, SgbmConfigIsThePaperConfigWithAnotherSensor) {
  const SweepConfig paper = ReadSweepConfig(std::string(DLPPF_SOURCE_DIR) + "/eval/configs/paper.json");
  const SweepConfig sgbm = ReadSweepConfig(std::string(DLPPF_SOURCE_DIR) + "/eval/configs/paper_sgbm.json");
  EXPECT_EQ(paper.hand_stereo, HandStereo::kAnalytic);
  EXPECT_EQ(sgbm.hand_stereo, HandStereo::kSgbm);
  EXPECT_NE(sgbm.hash, paper.hash);
  EXPECT_EQ(sgbm.objects, paper.objects);
  EXPECT_EQ(sgbm.seed, paper.seed);
  std::map<std::string, std::string> signatures;
  for (const SweepConfiguration& k : paper.configurations) signatures[k.name] = k.Signature();
  for (const SweepConfiguration& k : sgbm.configurations) EXPECT_EQ(k.Signature(), signatures[k.name]) << k.name;
  EXPECT_NE(ErrorOf(R"({"format": "dlppf-sweep-1", "sensors": {"hand_stereo": "sgm"}, "configurations": [{"name": "a"}]})")
                .find("sensors.hand_stereo: expected one of"),
            std::string::npos);
}

TEST(SweepConfigTest, LmoConfigRunsTheProtocolOnTheScans) {
  const SweepConfig c = ReadSweepConfig(std::string(DLPPF_SOURCE_DIR) + "/eval/configs/paper_lmo.json");
  EXPECT_EQ(c.object_set, "lmo");
  EXPECT_EQ(c.objects, (std::vector<int>{1, 5, 6, 8, 9, 10, 11, 12}));
  EXPECT_EQ(c.Check(), "");
  // The proposed pipeline is located by the detector trained on the scans (tools/detector.sh
  // --object-set lmo), not by the paper set's model; the oracle stays as the ablation beside it.
  EXPECT_EQ(c.detector_model, "out/detector_lmo/compact");
  std::map<std::string, SweepLocate> locate;
  for (const SweepConfiguration& k : c.configurations) locate[k.name] = k.locate;
  EXPECT_EQ(locate["proposed_200"], SweepLocate::kDetector);
  EXPECT_EQ(locate["oracle_200"], SweepLocate::kOracle);
  // The object set is part of what the results depend on: the same protocol on the other set hashes
  // differently, and a paper id that LM-O lacks is refused with the key named.
  const std::string lmo = R"({"format": "dlppf-sweep-1", "protocol": {"object_set": "lmo", "objects": [9]},
                             "configurations": [{"name": "a"}]})";
  const std::string paper = R"({"format": "dlppf-sweep-1", "protocol": {"objects": [9]}, "configurations": [{"name": "a"}]})";
  EXPECT_NE(ParseSweepConfig(lmo, "a.json").hash, ParseSweepConfig(paper, "b.json").hash);
  const std::string bad = ErrorOf(R"({"format": "dlppf-sweep-1", "protocol": {"object_set": "lmo", "objects": [2]},
                                     "configurations": [{"name": "a"}]})");
  EXPECT_NE(bad.find("protocol.objects: expected ids of the lmo set (1, 5, 6, 8, 9, 10, 11, 12), got 2"), std::string::npos)
      << bad;
  const std::string unknown =
      ErrorOf(R"({"format": "dlppf-sweep-1", "protocol": {"object_set": "ycbv"}, "configurations": [{"name": "a"}]})");
  EXPECT_NE(unknown.find("protocol.object_set: "), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("expected paper, lmo or a models folder"), std::string::npos) << unknown;
  // A lab's own objects: any models folder (here LM-O's, read as a folder: every object of its
  // models_info.json, named obj_NNNNNN), by absolute path or relative to the config file.
  const SweepConfig own = ParseSweepConfig(R"({"format": "dlppf-sweep-1", "protocol": {"object_set": ")" +
                                               ObjectSet::LmoDir() + R"(", "objects": [9]}, "configurations": [{"name": "a"}]})",
                                           "own.json");
  EXPECT_EQ(own.objects, std::vector<int>{9});
  EXPECT_EQ(ObjectSet::Get(own.object_set).Lookup(9).name, "obj_000009");
}

TEST(SweepTest, LmoSweepPutsThePapersDuckBesideTheScannedDuck) {
  // The real duck (LM-O 9) through the proposed pipeline at 0.2 m: found, and Table 3 quotes the
  // paper's Duck beside it (the ape, not one of Table 1's objects, gets "-").
  const std::string dir = TempDir("lmo");
  const SweepConfig config = ParseSweepConfig(R"({
  "format": "dlppf-sweep-1",
  "protocol": {"object_set": "lmo", "objects": [9, 1], "steps": 1, "seed": 3},
  "calibration": "nominal",
  "defaults": {"repeats": 1, "quick_repeats": 1},
  "configurations": [{"name": "proposed_200", "view": "move", "distance_mm": 200, "locate": "oracle", "crop": "size"}]
})", "lmo.json");
  SweepOptions o = SweepInto(dir);
  const SweepSummary s = RunSweep(config, o);
  ASSERT_TRUE(s.complete);
  EXPECT_EQ(s.samples, 2u);
  const std::string t3 = ReadFileToString(dir + "/table3.md");
  EXPECT_NE(t3.find("| Duck | Ape |"), std::string::npos) << t3;
  EXPECT_NE(t3.find("paper: Proposed method (0.2m) | 99.30 | - |"), std::string::npos) << t3;
  EXPECT_EQ(ReadModelsInfo(dir + "/models/models_info.json").at(9).diameter,
            ReadModelsInfo(std::string(DLPPF_SHARED_DIR) + "/data/lmo/models/models_info.json").at(9).diameter);
  const nlohmann::json j = nlohmann::json::parse(ReadFileToString(dir + "/summary.json"));
  EXPECT_DOUBLE_EQ(j.at("configurations").at("proposed_200").at("pass_5cm5deg_pct").at(0).get<double>(), 100.0) << j.dump();
}

// The per-object GT calibration is cached beside the journal by config hash; a cache whose true placement
// is not where the rig now places the object (another seed scheme, another layout), or that was computed
// through another rig calibration (a recalibrated folder at the same path), is redone, never used.
TEST(SweepTest, AStaleGtCalibrationIsRedone) {
  const std::string dir = TempDir("stale_gt");
  const SweepConfig config = ParseSweepConfig(SmokeConfig(), "smoke.json");
  const SweepOptions o = SweepInto(dir);
  ASSERT_TRUE(RunSweep(config, o).complete);
  const std::string path = dir + "/gt/obj_3.json";
  const std::string fresh = ReadFileToString(path);
  const nlohmann::json j = nlohmann::json::parse(fresh);
  nlohmann::json moved = j, recalibrated = j;
  for (const char* key : {"T_table_obj_true", "T_table_obj_calibrated"}) moved[key][3] = moved[key][3].get<double>() + 5.0;
  recalibrated["calibration"]["encoder_offset_rad"] = recalibrated["calibration"]["encoder_offset_rad"].get<double>() + 0.01;
  recalibrated["T_table_obj_calibrated"][3] = recalibrated["T_table_obj_calibrated"][3].get<double>() + 5.0;
  for (const nlohmann::json& stale : {moved, recalibrated}) {
    {
      std::ofstream(path) << stale.dump(1) << "\n";
    }
    ASSERT_TRUE(RunSweep(config, o).complete);
    EXPECT_EQ(ReadFileToString(path), fresh);
  }
  // A cache that matches is used, not recomputed: a value outside the keys (its fit's RMS) survives.
  nlohmann::json kept = j;
  kept["rms_mm"] = 123.0;
  {
    std::ofstream(path) << kept.dump(1) << "\n";
  }
  ASSERT_TRUE(RunSweep(config, o).complete);
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(ReadFileToString(path)).at("rms_mm").get<double>(), 123.0);
}

TEST(SweepTest, SmokeSweepWritesEveryReport) {
  const std::string dir = TempDir("smoke");
  const SweepConfig config = ParseSweepConfig(SmokeConfig(), "smoke.json");
  SweepOptions o = SweepInto(dir);
  const SweepSummary s = RunSweep(config, o);
  ASSERT_TRUE(s.complete);
  EXPECT_EQ(s.samples, 2u);
  ASSERT_EQ(s.skipped.size(), 1u);  // the detections file does not exist
  EXPECT_NE(s.skipped[0].find("maskrcnn_200"), std::string::npos);
  for (const char* f : {"table3.md", "table4.md", "table5.md", "ablations.md", "detectors.md", "failures.md",
                        "summary.json", "distance_curve.csv", "results/proposed_200.csv", "results/crop_850.csv",
                        "results/curve_300.csv", "timings/proposed_200.csv", "failures/proposed_200_obj3.png"})
    EXPECT_TRUE(FileExists(dir + "/" + f)) << f;
  // The paper's rows stand beside ours; the stamp names the config hash.
  const std::string t3 = ReadFileToString(dir + "/table3.md");
  EXPECT_NE(t3.find("paper: Proposed method (0.2m) | 99.30"), std::string::npos);
  EXPECT_NE(t3.find("ours: `proposed_200` (n=2)"), std::string::npos);
  EXPECT_NE(t3.find(config.hash), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(ReadFileToString(dir + "/summary.json"));
  const nlohmann::json& p = j.at("configurations").at("proposed_200");
  EXPECT_EQ(p.at("samples").get<int>(), 2);
  // With the GT box, the move to 0.2 m and the crop, PPF finds the duck; the calibrated GT agrees with
  // the true one to a few mm.
  EXPECT_DOUBLE_EQ(p.at("pass_add_pct").at(1).get<double>(), 100.0);
  EXPECT_GE(p.at("pass_5cm5deg_pct").at(1).get<double>(), 50.0);
  EXPECT_LT(j.at("gt_error").at("3").at("te_max_mm").get<double>(), 5.0);
  EXPECT_GT(p.at("ppf_ms_median").get<double>(), 0.0);
  for (const auto& [name, c] : j.at("configurations").items()) {
    for (const auto& v : c.at("pass_5cm5deg_pct"))
      if (!v.is_null()) {
        EXPECT_TRUE(v.get<double>() >= 0 && v.get<double>() <= 100) << name;
      }
  }
  // The active distance: the duck (104.8 mm) fills 80 % of the D435's vertical field closer than its
  // min-Z, so the move stops at min-Z + 25 mm; the tables give the distance per object beside the scores.
  const nlohmann::json& a = j.at("configurations").at("proposed_auto");
  EXPECT_EQ(a.at("samples").get<int>(), 2);
  EXPECT_NEAR(a.at("distance_mm").at(0).get<double>(), 446.8 * 50 / 126 + 25, 0.05);  // f = 424 / tan(43.5 deg)
  EXPECT_DOUBLE_EQ(a.at("pass_add_pct").at(1).get<double>(), 100.0);
  EXPECT_NE(t3.find("ours: `proposed_auto` working distance mm (n=2) | 202 |"), std::string::npos) << t3;
  EXPECT_NE(ReadFileToString(dir + "/table5.md").find("ours: `proposed_auto` PPF"), std::string::npos);
  EXPECT_NE(ReadFileToString(dir + "/ablations.md").find("| `proposed_auto`: per class, 202-202 (mean 202) | 2 |"),
            std::string::npos);
  // The crop keeps far fewer points than the whole capture.
  EXPECT_LT(p.at("points_median").get<double>(), j.at("configurations").at("move_200_nocrop").at("points_median").get<double>() / 4);
  // One CSV row per sample, after the stamp and the header.
  EXPECT_EQ(CsvLines(dir + "/results/crop_850.csv").size(), 4u);
  EXPECT_EQ(CsvLines(dir + "/distance_curve.csv").size(), 4u);
  fs::remove_all(dir);
}

TEST(SweepTest, ResumeAfterKillGivesIdenticalResults) {
  const SweepConfig config = ParseSweepConfig(SmokeConfig(false), "smoke.json");
  const std::string a = TempDir("a"), b = TempDir("b");
  SweepOptions o = SweepInto(a);
  ASSERT_TRUE(RunSweep(config, o).complete);

  // Killed after the first sample, with half a line of the next one written.
  SweepOptions k = o;
  k.out_dir = b;
  k.threads = 1;
  k.stop_after = 1;
  const SweepSummary first = RunSweep(config, k);
  EXPECT_FALSE(first.complete);
  EXPECT_FALSE(FileExists(b + "/table3.md"));
  {
    std::ofstream j(b + "/journal.jsonl", std::ios::app);
    j << "{\"sample\": 1, \"obj\": 3, \"st";
  }
  k.stop_after = 0;
  k.resume = true;
  const SweepSummary second = RunSweep(config, k);
  ASSERT_TRUE(second.complete);
  EXPECT_EQ(second.resumed_samples, 1u);
  for (const char* f : {"results/proposed_200.csv", "results/move_200_nocrop.csv", "results/curve_300.csv"})
    EXPECT_EQ(ReadFileToString(a + "/" + f), ReadFileToString(b + "/" + f)) << f;
  EXPECT_EQ(CsvLines(b + "/journal.jsonl").size(), 3u);  // header + 2 samples, the cut line dropped

  // Resuming with another config is refused, naming the journal.
  SweepConfig other = config;
  other.seed = 4;
  other.hash = SweepConfigHash(other);
  try {
    RunSweep(other, k);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("journal.jsonl: header"), std::string::npos) << e.what();
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

// Shards of N = 1, 2, 3, 7 merged give the unsharded run's files: byte-identical scores and tables
// (every file but the measured timings, whose rows match).
TEST(SweepTest, ShardsMergeIntoTheSingleRunsFiles) {
  const SweepConfig config = ParseSweepConfig(R"({
  "format": "dlppf-sweep-1",
  "protocol": {"objects": [3], "steps": 4, "step_deg": 30, "seed": 5},
  "calibration": "nominal",
  "defaults": {"repeats": 2, "quick_repeats": 2},
  "configurations": [{"name": "proposed_200", "view": "move", "distance_mm": 200, "locate": "oracle", "crop": "size"}]
})", "shards.json");
  const std::string single = TempDir("single");
  SweepOptions o = SweepInto(single);
  o.command = "dlppf sweep --config shards.json";
  const SweepSummary ref = RunSweep(config, o);
  ASSERT_TRUE(ref.complete);
  ASSERT_EQ(ref.samples, 8u);
  // (ablations.md and table5.md hold medians of measured times.)
  const std::vector<std::string> same = {"results/proposed_200.csv", "table3.md", "table4.md", "failures.md"};
  for (int n : {1, 2, 3, 7}) {
    const std::string dir = TempDir("n" + std::to_string(n));
    for (int k = n - 1; k >= 0; --k) {  // any order; each shard on its own
      SweepOptions so = o;
      so.out_dir = dir;
      so.threads = 1;
      so.shard_index = k;
      so.shard_count = n;
      const SweepSummary s = RunSweep(config, so);
      EXPECT_TRUE(s.complete);
      EXPECT_TRUE(s.files.empty());  // no reports from a shard
      EXPECT_TRUE(FileExists(ShardJournalPath(dir, k, n)));
    }
    // The GT placement is cached per config: reuse the single run's rather than fit it again.
    fs::copy(single + "/gt", dir + "/gt", fs::copy_options::recursive);
    SweepOptions mo;
    mo.out_dir = dir;
    mo.threads = 2;
    const SweepSummary m = MergeSweepShards(config, mo);
    EXPECT_TRUE(m.complete);
    EXPECT_EQ(m.resumed_samples, 8u) << "N=" << n;
    for (const std::string& f : same)
      EXPECT_EQ(ReadFileToString(single + "/" + f), ReadFileToString(dir + "/" + f)) << f << " N=" << n;
    EXPECT_EQ(CsvLines(single + "/timings/proposed_200.csv").size(), CsvLines(dir + "/timings/proposed_200.csv").size());
    if (n == 3) {
      // Refusals: a missing shard, a duplicated one, one from another config; nothing half-merged stays.
      const std::string bad = TempDir("bad");
      fs::create_directories(bad + "/shards");
      fs::copy(dir + "/shards", bad + "/shards", fs::copy_options::recursive);
      fs::remove(ShardJournalPath(bad, 1, 3));
      auto error = [&](const SweepConfig& c) {
        try {
          SweepOptions bo = mo;
          bo.out_dir = bad;
          MergeSweepShards(c, bo);
        } catch (const Error& e) {
          return std::string(e.what());
        }
        return std::string();
      };
      EXPECT_NE(error(config).find("shard 1/3 is missing"), std::string::npos) << error(config);
      fs::copy_file(ShardJournalPath(bad, 0, 3), bad + "/shards/copy_of_0.jsonl");
      fs::copy_file(ShardJournalPath(dir, 1, 3), ShardJournalPath(bad, 1, 3));
      EXPECT_NE(error(config).find("duplicated"), std::string::npos) << error(config);
      fs::remove(bad + "/shards/copy_of_0.jsonl");
      SweepConfig other = config;
      other.seed = 6;
      other.hash = SweepConfigHash(other);
      EXPECT_NE(error(other).find("written for another config"), std::string::npos) << error(other);
      // An incomplete shard: the last sample of the fullest shard cut off.
      int fullest = 0;
      for (int k = 1; k < 3; ++k)
        if (CsvLines(ShardJournalPath(bad, k, 3)).size() > CsvLines(ShardJournalPath(bad, fullest, 3)).size()) fullest = k;
      std::vector<std::string> lines = CsvLines(ShardJournalPath(bad, fullest, 3));
      ASSERT_GE(lines.size(), 2u);
      lines.pop_back();
      std::string cut;
      for (const std::string& l : lines) cut += l + "\n";
      WriteFileAtomic(ShardJournalPath(bad, fullest, 3), cut);
      EXPECT_NE(error(config).find("a shard is incomplete"), std::string::npos) << error(config);
      EXPECT_FALSE(FileExists(bad + "/journal.jsonl"));
      EXPECT_FALSE(FileExists(bad + "/table3.md"));
      fs::remove_all(bad);
    }
    fs::remove_all(dir);
  }
  // Option checks.
  SweepOptions bad_shard = o;
  bad_shard.shard_count = 3;
  bad_shard.shard_index = 3;
  EXPECT_FALSE(bad_shard.Check().empty());
  fs::remove_all(single);
}

}  // namespace
}  // namespace dlppf
