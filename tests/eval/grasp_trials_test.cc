// The pick-and-place trials end to end: a small run writes Table 6 with the paper's rows, the failure
// breakdown and the per-trial CSV, the same seed gives the same files, bad options are refused; the
// piles' top views as a BOP split for the detector.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "datasets/bop.h"
#include "datasets/objects/catalogue.h"
#include "eval/grasp_trials.h"
#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

GraspTrialsOptions Small(const std::string& out) {
  GraspTrialsOptions o;
  o.trials = 1;
  o.pile_size = 2;  // the target and one of the other object
  o.images = 1;
  o.seed = 3;
  o.out_dir = out;
  o.locate = GraspLocate::kOracle;  // no trained detector in the unit tests
  return o;
}

TEST(GraspTrials, SmallRunWritesTable6AndIsDeterministic) {
  const std::string a = (fs::path(::testing::TempDir()) / "grasp_a").string();
  const std::string b = (fs::path(::testing::TempDir()) / "grasp_b").string();
  fs::remove_all(a);
  fs::remove_all(b);
  const GraspTrialsSummary s = RunGraspTrials(Small(a));
  ASSERT_EQ(s.trials.size(), 2u);
  for (const GraspTrialRecord& r : s.trials) {
    EXPECT_EQ(r.pile.size(), 2u);
    EXPECT_EQ(r.pile[0], r.obj_id);  // the target's class first
    EXPECT_NE(r.pile[1], r.obj_id);
    EXPECT_TRUE(r.located) << r.error;
    EXPECT_TRUE(r.estimated) << r.error;
    // PPF on the 200 mm view finds the object to a few mm (the sweep's proposed_200 accuracy); the
    // banana lying flat is nearly symmetric under a half turn (only the stem tells its ends apart), so
    // only its position is asserted.
    EXPECT_LT(r.t_err_mm, 15.0) << r.obj_id;
    if (r.obj_id == 3) {
      EXPECT_LT(r.r_err_deg, 10.0);
    }
    EXPECT_EQ(r.success, r.failure == "none");
    if (r.success) {
      EXPECT_GT(r.lifted_mm, 100.0);
    }
  }
  for (const char* f : {"table6.md", "failures.md", "trials.csv", "summary.json", "images/trial_duck_0.png",
                        "images/trial_banana_0.png"})
    EXPECT_TRUE(FileExists((fs::path(a) / f).string())) << f;
  EXPECT_FALSE(fs::exists(fs::path(a) / ".work"));  // the models' work folder is removed
  const std::string table = ReadFileToString((fs::path(a) / "table6.md").string());
  EXPECT_NE(table.find("| Yellow rubber duck, paper | 30 | 26 | 4 | 86.67 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| Yellow banana, paper | 30 | 28 | 2 | 93.33 |"), std::string::npos);
  EXPECT_NE(table.find("| Average, paper | 60 | 54 | 6 | 90.00 |"), std::string::npos);
  EXPECT_NE(table.find("| Duck, ours | 1 |"), std::string::npos);
  // The same seed gives the same trials.
  RunGraspTrials(Small(b));
  EXPECT_EQ(ReadFileToString((fs::path(a) / "trials.csv").string()), ReadFileToString((fs::path(b) / "trials.csv").string()));
  EXPECT_EQ(table, ReadFileToString((fs::path(b) / "table6.md").string()));
}

TEST(GraspTrials, SuctionCupRunsOnTheSamePiles) {
  // Both grippers on one trial per object: the same pile, view and estimate for each, the suction rows in
  // Table 6 beside the 2F-85's, the seal in the CSV, every failure a suction cause.
  const std::string a = (fs::path(::testing::TempDir()) / "grasp_suction").string();
  fs::remove_all(a);
  GraspTrialsOptions o = Small(a);
  o.grippers = {GripperKind::k2F85, GripperKind::kSuction};
  const GraspTrialsSummary s = RunGraspTrials(o);
  ASSERT_EQ(s.trials.size(), 4u);
  for (size_t i = 0; i < s.trials.size(); i += 2) {
    const GraspTrialRecord &fingers = s.trials[i], &cup = s.trials[i + 1];
    EXPECT_EQ(fingers.gripper, GripperKind::k2F85);
    EXPECT_EQ(cup.gripper, GripperKind::kSuction);
    EXPECT_EQ(cup.seed, fingers.seed);
    EXPECT_EQ(cup.pile, fingers.pile);
    EXPECT_EQ(cup.t_err_mm, fingers.t_err_mm);  // the same estimate
    EXPECT_EQ(cup.r_err_deg, fingers.r_err_deg);
    EXPECT_TRUE(cup.failure == "none" || cup.failure == "not_found" || cup.failure == "force_stop" ||
                cup.failure == "collision" || cup.failure == "pose_error" || cup.failure == "unreachable" ||
                cup.failure == "no_seal" || cup.failure == "dropped")
        << cup.failure;
    if (cup.success) {
      EXPECT_TRUE(cup.sealed);
      EXPECT_EQ(cup.seal_leak, "none");
    }
  }
  const std::string table = ReadFileToString((fs::path(a) / "table6.md").string());
  EXPECT_NE(table.find("| Duck, ours | 1 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| Duck, ours, suction | 1 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| Average, ours, suction | 2 |"), std::string::npos) << table;
  const std::string failures = ReadFileToString((fs::path(a) / "failures.md").string());
  EXPECT_NE(failures.find("## suction cup"), std::string::npos);
  EXPECT_NE(failures.find("no_seal | dropped |"), std::string::npos);
  const std::string csv = ReadFileToString((fs::path(a) / "trials.csv").string());
  EXPECT_EQ(csv.rfind("object,gripper,trial,", 0), 0u);
  EXPECT_NE(csv.find(",suction,"), std::string::npos);
  EXPECT_TRUE(FileExists((fs::path(a) / "images/trial_duck_suction_0.png").string()));
}

TEST(GraspTrials, PileCurveRunsEachSizeAndFindsTheCrossing) {
  // The duck alone and in a pile of two, one trial each: a folder per size, a row per size in the curve,
  // the rates the trials' own tables give.
  const std::string a = (fs::path(::testing::TempDir()) / "grasp_curve").string();
  fs::remove_all(a);
  PileCurveOptions c;
  c.base = Small(a);
  c.base.objects = {3};
  c.base.images = 0;
  c.pile_sizes = {1, 2};
  const PileCurveResult r = RunPileCurve(c);
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_EQ(r.points[0].pile_size, 1);
  EXPECT_EQ(r.points[1].pile_size, 2);
  for (const PileCurvePoint& p : r.points) {
    EXPECT_EQ(p.total, 1);
    const std::string dir = (fs::path(a) / ("pile_" + std::to_string(p.pile_size))).string();
    const std::string csv = ReadFileToString((fs::path(dir) / "trials.csv").string());
    EXPECT_NE(csv.find(p.success ? ",1,none\n" : ",0,"), std::string::npos) << csv;
  }
  const std::string md = ReadFileToString((fs::path(a) / "pile_curve.md").string());
  EXPECT_NE(md.find("| 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 2 |"), std::string::npos) << md;
  EXPECT_NE(md.find("paper's 90 %"), std::string::npos);
  const std::string csv = ReadFileToString((fs::path(a) / "pile_curve.csv").string());
  EXPECT_EQ(csv.rfind("pile_size,gripper,object,trials,success,rate\n1,2f85,duck,1,", 0), 0u) << csv;
  // The crossing: 1.0 then 0.0 falls through 0.9 a tenth of the way; above or below everywhere.
  const double crossing = r.crossing.at(GripperKind::k2F85);
  if (r.points[0].success == 1 && r.points[1].success == 0) {
    EXPECT_NEAR(crossing, 1.1, 1e-9);
  } else if (r.points[0].success == 0) {
    EXPECT_EQ(crossing, 0.0);
  } else if (r.points[1].success == 1) {
    EXPECT_EQ(crossing, -1.0);
  }
  PileCurveOptions bad = c;
  bad.pile_sizes = {3, 2};
  EXPECT_NE(bad.Check().find("increase"), std::string::npos);
  bad.pile_sizes = {};
  EXPECT_FALSE(bad.Check().empty());
  bad.pile_sizes = {1, 20};
  EXPECT_FALSE(bad.Check().empty());
}

TEST(GraspTrials, OptionsAreChecked) {
  GraspTrialsOptions o = Small("/tmp/unused");
  EXPECT_TRUE(o.Check().empty());
  o.objects = {1};
  EXPECT_NE(o.Check().find("no grasps are defined for object 1"), std::string::npos);
  o = Small("/tmp/unused");
  o.locate = GraspLocate::kDetector;
  EXPECT_NE(o.Check().find("--detector"), std::string::npos);
  o.detector_model = "/some/model";
  EXPECT_EQ(o.Check(), "");
  EXPECT_EQ(GraspTrialsOptions().locate, GraspLocate::kDetector);  // the whole pipeline by default
  {
    // A model without the banana (trained before it was a class) is refused before anything is written.
    const std::string model = (fs::path(::testing::TempDir()) / "nine_class_model").string();
    fs::create_directories(model);
    WriteFileAtomic(model + "/compact.json", R"({"format": "dlppf-detector-1", "classes": [1, 2, 3, 4, 5, 6, 7, 8, 9]})");
    o.detector_model = model;
    o.out_dir = (fs::path(::testing::TempDir()) / "grasp_nine").string();
    fs::remove_all(o.out_dir);
    try {
      RunGraspTrials(o);
      ADD_FAILURE() << "a model without class 10 ran";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("no class 10"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("compact.json"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(o.out_dir));
  }
  o = Small("");
  EXPECT_NE(o.Check().find("out_dir"), std::string::npos);
  o = Small("/tmp/unused");
  o.grippers = {};
  EXPECT_NE(o.Check().find("grippers"), std::string::npos);
  o.grippers = {GripperKind::kSuction, GripperKind::kSuction};
  EXPECT_NE(o.Check().find("twice"), std::string::npos);
  GripperKind g;
  EXPECT_TRUE(ParseGripperKind("suction", &g));
  EXPECT_EQ(g, GripperKind::kSuction);
  EXPECT_FALSE(ParseGripperKind("vacuum", &g));
  o = Small("/tmp/unused");
  o.trials = 0;
  EXPECT_FALSE(o.Check().empty());
  EXPECT_THROW(RunGraspTrials(o), Error);
}

}  // namespace
}  // namespace dlppf

namespace dlppf {
namespace {

// Table 6's piles as a BOP split for the detector: the trial piles are the trials' own (the pile's
// objects in the trials' order; a trial's target class first), the files do not depend on the threads,
// every instance has its masks and gt_info, and a second write into the same scene is refused.
TEST(PileViews, TrialPilesAreTheTrialsAndThreadsDoNotChangeTheFiles) {
  const std::string a = (fs::path(::testing::TempDir()) / "piles_a").string();
  const std::string b = (fs::path(::testing::TempDir()) / "piles_b").string();
  fs::remove_all(a);
  fs::remove_all(b);
  PileViewsOptions o;
  o.piles = 1;
  o.pile_size = 3;
  o.seed = 3;
  o.threads = 2;
  const PileViewsResult r = WritePileViews(a, o);
  EXPECT_EQ(r.images, 2);
  EXPECT_EQ(r.instances, 6);
  EXPECT_EQ(r.instances_per_object.at(3), 3);  // duck, banana, duck / banana, duck, banana
  EXPECT_EQ(r.instances_per_object.at(kBananaId), 3);
  o.threads = 1;
  WritePileViews(b, o);
  for (const char* f : {"test_top/000000/scene_gt.json", "test_top/000000/scene_gt_info.json", "test_top/000000/scene_camera.json",
                        "test_top/000000/rgb/000001.png", "test_top/000000/mask_visib/000001_000002.png"})
    EXPECT_EQ(ReadFileToString(a + "/" + f), ReadFileToString(b + "/" + f)) << f;
  const SceneGt gt = ReadSceneGt(a + "/test_top/000000/scene_gt.json");
  const SceneGtInfo info = ReadSceneGtInfo(a + "/test_top/000000/scene_gt_info.json");
  ASSERT_EQ(gt.size(), 2u);
  const std::vector<std::vector<int>> piles = {{3, 10, 3}, {10, 3, 10}};
  for (int im = 0; im < 2; ++im) {
    ASSERT_EQ(gt.at(im).size(), 3u);
    for (size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(gt.at(im)[k].obj_id, piles[im][k]);
      EXPECT_GT(info.at(im)[k].px_count_all, 0);
      EXPECT_LE(info.at(im)[k].px_count_visib, info.at(im)[k].px_count_all);
      EXPECT_TRUE(FileExists(a + "/test_top/000000/mask/00000" + std::to_string(im) + "_00000" + std::to_string(k) + ".png"));
    }
  }
  EXPECT_TRUE(FileExists(a + "/models/models_info.json"));
  EXPECT_TRUE(FileExists(a + "/camera_test_top.json"));
  EXPECT_THROW(WritePileViews(a, o), Error);  // scene 0 exists
  EXPECT_FALSE(fs::exists(a + "/.piles_test_top.partial"));
  PileViewsOptions bad = o;
  bad.objects = {42};
  EXPECT_NE(bad.Check().find("objects"), std::string::npos);
  bad = o;
  bad.split = "a/b";
  EXPECT_NE(bad.Check().find("split"), std::string::npos);
}

// The random training piles: 1..max_pile objects, the duck and banana more often than the rest, seeds
// of their own (not the trials' piles).
TEST(PileViews, RandomPilesMixTheSet) {
  const std::string a = (fs::path(::testing::TempDir()) / "piles_random").string();
  fs::remove_all(a);
  PileViewsOptions o;
  o.trial_piles = false;
  o.piles = 5;
  o.max_pile = 3;
  o.seed = 3;
  o.split = "train_pbr";
  o.first_scene = 2;
  const PileViewsResult r = WritePileViews(a, o);
  EXPECT_EQ(r.images, 5);
  EXPECT_GE(r.instances, 5);
  EXPECT_LE(r.instances, 15);
  const SceneGt gt = ReadSceneGt(a + "/train_pbr/000002/scene_gt.json");
  ASSERT_EQ(gt.size(), 5u);
  int others = 0;
  for (const auto& [im, instances] : gt)
    for (const GtInstance& g : instances) others += g.obj_id != 3 && g.obj_id != kBananaId;
  EXPECT_GT(others, 0);
  EXPECT_LT(others, r.instances);
}

}  // namespace
}  // namespace dlppf
