#include "datasets/bop_dataset.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/mesh.h"
#include "src/core/ply.h"
#include "tests/core/test_util.h"

namespace dlppf {
namespace {
namespace fs = std::filesystem;

TEST(BopPathsTest, TemplatesOfDatasetParams) {
  const BopPaths p("/data/lmo");
  EXPECT_EQ(p.root(), "/data/lmo");
  EXPECT_EQ(p.CameraJson(), "/data/lmo/camera.json");
  EXPECT_EQ(p.ModelsDir(), "/data/lmo/models");
  EXPECT_EQ(p.ModelsDir("eval"), "/data/lmo/models_eval");
  EXPECT_EQ(p.ModelPly(1), "/data/lmo/models/obj_000001.ply");
  EXPECT_EQ(p.ModelPly(12, "cad"), "/data/lmo/models_cad/obj_000012.ply");
  EXPECT_EQ(p.ModelsInfo("eval"), "/data/lmo/models_eval/models_info.json");
  EXPECT_EQ(p.TestTargetsBop19(), "/data/lmo/test_targets_bop19.json");
  EXPECT_EQ(p.TestTargetsBop24(), "/data/lmo/test_targets_bop24.json");
  EXPECT_EQ(p.SplitDir("test"), "/data/lmo/test");
  EXPECT_EQ(p.SceneDir("test", 2), "/data/lmo/test/000002");
  EXPECT_EQ(p.SceneCameraJson("test", 2), "/data/lmo/test/000002/scene_camera.json");
  EXPECT_EQ(p.SceneGtJson("train_pbr", 49), "/data/lmo/train_pbr/000049/scene_gt.json");
  EXPECT_EQ(p.SceneGtInfoJson("test", 2), "/data/lmo/test/000002/scene_gt_info.json");
  EXPECT_EQ(p.RgbPath("test", 2, 5), "/data/lmo/test/000002/rgb/000005.png");
  EXPECT_EQ(p.RgbPath("train_pbr", 0, 5, ".jpg"), "/data/lmo/train_pbr/000000/rgb/000005.jpg");
  EXPECT_EQ(p.DepthPath("test", 2, 1214), "/data/lmo/test/000002/depth/001214.png");
  EXPECT_EQ(p.MaskPath("test", 2, 5, 1), "/data/lmo/test/000002/mask/000005_000001.png");
  EXPECT_EQ(p.MaskVisibPath("test", 2, 5, 0), "/data/lmo/test/000002/mask_visib/000005_000000.png");
  EXPECT_EQ(Id6(7), "000007");
  EXPECT_EQ(Id6(123456), "123456");
}

TEST(BopPathsTest, ListScenesFindsSixDigitFolders) {
  const std::string root = testing_util::MakeTempDir();
  const BopPaths p(root);
  EXPECT_THROW(p.ListScenes("test"), Error);
  for (const char* d :
       {"test/000010", "test/000001", "test/00003", "test/abcdef", "test/0000011"}) {
    MakeDirectories(root + "/" + d);
  }
  WriteFileAtomic(root + "/test/000002", "a file, not a scene");
  EXPECT_EQ(p.ListScenes("test"), (std::vector<int>{1, 10}));
}

TEST(BopPathsTest, AWrongSplitIsNamedWithTheSplitsTheDatasetHas) {
  const std::string root = testing_util::MakeTempDir();
  const BopPaths p(root);
  for (const char* d : {"test_top/000001", "test_hand200/000003", "models", "test_empty"}) {
    MakeDirectories(root + "/" + d);
  }
  EXPECT_EQ(p.ListSplits(), (std::vector<std::string>{"test_hand200", "test_top"}));
  EXPECT_NO_THROW(p.RequireSplit("test_top"));
  for (const std::string split : {"test_hand_200", "", "../test_top"}) {
    try {
      p.RequireSplit(split);
      ADD_FAILURE() << split;
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("split '" + split + "'"), std::string::npos) << what;
      EXPECT_NE(what.find("the dataset's splits are test_hand200, test_top"), std::string::npos) << what;
      // The old name of the split is pointed to the new one.
      EXPECT_EQ(what.find("dlppf names it test_hand200 now") != std::string::npos, split == "test_hand_200") << what;
    }
  }
}

SceneAnnotations MakeScene() {
  SceneAnnotations s;
  for (int im : {0, 3, 12}) {
    SceneCamera c;
    c.cam_K << 572.4114, 0, 325.2611, 0, 573.57043, 242.04899, 0, 0, 1;
    s.cameras[im] = c;
    s.gt[im] = {GtInstance::FromPose(1, MakePose(Eigen::Matrix3d::Identity(), {0, 0, 800.0 + im})),
                GtInstance::FromPose(8, MakePose(Eigen::Matrix3d::Identity(), {50, 0, 900}))};
    GtInfo g;
    g.visib_fract = 0.25 * (im % 4);
    s.gt_info[im] = {g, g};
  }
  return s;
}

TEST(BopSceneTest, WriteAndReadScene) {
  const BopPaths p(testing_util::MakeTempDir());
  const SceneAnnotations s = MakeScene();
  WriteScene(p, "test", 2, s);
  EXPECT_TRUE(FileExists(p.SceneCameraJson("test", 2)));
  EXPECT_TRUE(FileExists(p.SceneGtJson("test", 2)));
  EXPECT_TRUE(FileExists(p.SceneGtInfoJson("test", 2)));
  EXPECT_EQ(p.ListScenes("test"), (std::vector<int>{2}));
  const SceneAnnotations back = ReadScene(p, "test", 2);
  ASSERT_EQ(back.cameras.size(), 3u);
  ASSERT_EQ(back.gt.size(), 3u);
  ASSERT_EQ(back.gt_info.size(), 3u);
  EXPECT_EQ(back.gt.at(12)[0].cam_t_m2c.z(), 812.0);
  EXPECT_EQ(back.gt.at(3)[1].obj_id, 8);
  EXPECT_EQ(back.gt_info.at(3)[0].visib_fract, 0.75);
  EXPECT_EQ(back.cameras.at(0).cam_K, s.cameras.at(0).cam_K);
  // Without GT info: no file is written and none is required.
  SceneAnnotations no_info = s;
  no_info.gt_info.clear();
  WriteScene(p, "val", 1, no_info);
  EXPECT_FALSE(FileExists(p.SceneGtInfoJson("val", 1)));
  EXPECT_TRUE(ReadScene(p, "val", 1).gt_info.empty());
}

TEST(BopSceneTest, InconsistentScenesAreRejected) {
  const BopPaths p(testing_util::MakeTempDir());
  SceneAnnotations s = MakeScene();
  s.cameras.erase(3);  // GT of image 3 without a camera
  WriteScene(p, "test", 1, s);
  EXPECT_THROW(ReadScene(p, "test", 1), Error);
  s = MakeScene();
  s.gt_info[12].pop_back();  // GT info not aligned with GT
  WriteScene(p, "test", 2, s);
  try {
    ReadScene(p, "test", 2);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(p.SceneGtInfoJson("test", 2)), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("[\"12\"]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadScene(p, "test", 99), Error);  // missing files
}

// The real LM-O meshes: every file parses, and the geometry matches models_info.json.
struct Measured {
  double diameter;
  Aabb box;
  size_t vertices;
};

Measured MeasureLmoModel(int obj_id, const std::string& model_type) {
  const BopPaths p(testing_util::LmoDir());
  const TriangleMesh mesh = ReadPly(p.ModelPly(obj_id, model_type));
  EXPECT_EQ(mesh.Check(), "") << p.ModelPly(obj_id, model_type);
  EXPECT_GT(mesh.faces.size(), 1000u) << p.ModelPly(obj_id, model_type);
  if (model_type.empty()) {  // full models: ASCII PLY with normals and colours (README)
    EXPECT_TRUE(mesh.HasNormals()) << obj_id;
    EXPECT_TRUE(mesh.HasColors()) << obj_id;
  }
  return {ComputeDiameter(mesh.vertices), ComputeAabb(mesh.vertices), mesh.vertices.size()};
}

TEST(LmoModelsTest, FullModelsMatchModelsInfoWithinTenthOfMillimetre) {
  const BopPaths p(testing_util::LmoDir());
  const ModelsInfo info = ReadModelsInfo(p.ModelsInfo());
  ASSERT_EQ(info.size(), 8u);
  for (const auto& [obj_id, m] : info) {
    const Measured got = MeasureLmoModel(obj_id, "");
    EXPECT_GT(got.vertices, 1000u);
    EXPECT_NEAR(got.diameter, m.diameter, 0.1) << "obj " << obj_id;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(got.box.min[k], m.min[k], 0.1) << "obj " << obj_id << " axis " << k;
      EXPECT_NEAR(got.box.Size()[k], m.size[k], 0.1) << "obj " << obj_id << " axis " << k;
    }
  }
}

// models_eval/models_info.json is a byte-for-byte copy of models/models_info.json: it describes the
// full-resolution models, not the resampled eval meshes next to it (BOP uses the full models'
// diameter for the error thresholds).
TEST(LmoModelsTest, EvalModelsInfoIsACopyOfTheFullModelsInfo) {
  const BopPaths p(testing_util::LmoDir());
  EXPECT_EQ(ReadFileToString(p.ModelsInfo("eval")), ReadFileToString(p.ModelsInfo()));
}

// The eval meshes are resampled (VCGLIB) versions of the full models, so their extreme vertices sit
// a few hundredths of a millimetre inside the full models' extremes. All values agree with
// models_info.json within 0.1 mm except these measured deviations (eval mesh minus json), which are
// properties of the data, not of the PLY reader (an independent reader gives the same numbers):
//  - obj 10 (eggbox): a patch of 16 vertices (the first ones in the file) bulges 0.86 mm below the
//  full
//    model's min_y, 1.1-1.8 mm away from any full-model vertex; the diameter is 0.155 mm shorter.
//  - obj 12 (holepuncher): size_x is 0.1008 mm smaller.
struct KnownDeviation {
  int obj_id;
  const char* quantity;  // "diameter", "min_y", "size_x", ...
  double deviation;      // measured (eval mesh - json), mm
};
constexpr KnownDeviation kEvalDeviations[] = {{10, "diameter", -0.1546},
                                              {10, "min_y", -0.8601},
                                              {10, "size_y", 0.8601},
                                              {12, "size_x", -0.1008}};

TEST(LmoModelsTest, EvalModelsMatchModelsInfoExceptKnownResamplingArtifacts) {
  const BopPaths p(testing_util::LmoDir());
  const ModelsInfo info = ReadModelsInfo(p.ModelsInfo("eval"));
  ASSERT_EQ(info.size(), 8u);
  int deviations_seen = 0;
  for (const auto& [obj_id, m] : info) {
    const Measured got = MeasureLmoModel(obj_id, "eval");
    EXPECT_GT(got.vertices, 2000u);
    auto check = [&](const std::string& quantity, double measured, double expected) {
      for (const KnownDeviation& d : kEvalDeviations) {
        if (d.obj_id == obj_id && quantity == d.quantity) {
          ++deviations_seen;
          EXPECT_NEAR(measured - expected, d.deviation, 0.001)
              << "obj " << obj_id << " " << quantity;
          return;
        }
      }
      EXPECT_NEAR(measured, expected, 0.1) << "obj " << obj_id << " " << quantity;
    };
    check("diameter", got.diameter, m.diameter);
    for (int k = 0; k < 3; ++k) {
      const std::string axis(1, "xyz"[k]);
      check("min_" + axis, got.box.min[k], m.min[k]);
      check("size_" + axis, got.box.Size()[k], m.size[k]);
    }
  }
  EXPECT_EQ(deviations_seen, 4);
}

}  // namespace
}  // namespace dlppf
