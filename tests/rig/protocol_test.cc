// The turntable protocol: R * O * P samples per split with consistent ids, BOP visibility rule in the
// written masks and GT info, byte-identical output for the same seed, the rig's noise models.
#include "src/rig/protocol.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "datasets/visibility.h"
#include "src/core/depth_filter.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"
#include "src/sim/renderer.h"
#include "tests/core/test_util.h"
#include "tests/rig/rig_test_util.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

TurntableProtocolOptions SmallProtocol() {
  TurntableProtocolOptions o;
  o.objects = {3, 5};
  o.steps = 2;
  o.repeats = 2;
  o.distances_mm = {1000.0, 200.0};
  o.occluders = 1;
  o.seed = 11;
  o.mesh_cell_mm = 3.0;
  o.layout.clutter_objects = 3;
  return o;
}

// A folder name unique to this test process (ctest runs the tests of a suite in parallel processes).
std::string UniqueTemp(const std::string& name) {
  return testing::TempDir() + "/dlppf_" + name + "_" + std::to_string(getpid());
}

// The dataset of SmallProtocol(), generated once per test process.
const std::string& SmallDataset() {
  static const std::string dir = [] {
    const std::string d = UniqueTemp("protocol_small");
    fs::remove_all(d);
    CollectTurntableDataset(d, SmallProtocol());
    return d;
  }();
  return dir;
}

std::map<std::string, std::string> ReadTree(const std::string& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), root).string()] = ReadFileToString(e.path().string());
  }
  return files;
}

TEST(ProtocolTest, WritesROPSamplesPerSplitWithConsistentIds) {
  const TurntableProtocolOptions o = SmallProtocol();
  const BopPaths paths(SmallDataset());
  const std::vector<std::string> splits = {"test_top", "test_hand1000", "test_hand200"};
  for (const std::string& split : splits) {
    EXPECT_EQ(paths.ListScenes(split), std::vector<int>({3, 5})) << split;
    size_t samples = 0;
    for (int scene : paths.ListScenes(split)) {
      const SceneAnnotations s = ReadScene(paths, split, scene);
      ASSERT_EQ(s.cameras.size(), static_cast<size_t>(o.steps * o.repeats));
      for (int im = 0; im < o.steps * o.repeats; ++im) {
        ASSERT_TRUE(s.gt.count(im)) << split << " " << scene << " " << im;
        ASSERT_EQ(s.gt.at(im).size(), 2u);  // target + one occluder
        EXPECT_EQ(s.gt.at(im)[0].obj_id, scene);
        EXPECT_NE(s.gt.at(im)[1].obj_id, scene);
        EXPECT_TRUE(FileExists(paths.RgbPath(split, scene, im)));
        EXPECT_TRUE(FileExists(paths.DepthPath(split, scene, im)));
        EXPECT_TRUE(FileExists(paths.MaskPath(split, scene, im, 1)));
        EXPECT_TRUE(FileExists(paths.MaskVisibPath(split, scene, im, 0)));
        EXPECT_GT(s.gt_info.at(im)[0].visib_fract, 0.3) << split << " " << scene << " " << im;
        ++samples;
      }
    }
    EXPECT_EQ(samples, o.objects.size() * o.steps * o.repeats);
    const std::vector<TestTarget> targets = ReadTestTargets(SmallDataset() + "/test_targets_bop19_" + split + ".json");
    EXPECT_GE(targets.size(), samples);  // the target of every image, plus visible occluders
    const CameraInfo cam = ReadCameraInfo(SmallDataset() + "/camera_" + split.substr(5) + ".json");
    EXPECT_EQ(cam.intrinsics.width, split == "test_top" ? 1280 : 640);
    // The hand's depth PNGs are rs2::align's output of the decimated stream: every second pixel is one
    // 320x240 measurement, and those hold no copied 2x2 blocks.
    EXPECT_EQ(cam.depth_decimation.value_or(1), split == "test_top" ? 1 : 2);
    if (split != "test_top") {
      const SceneAnnotations s = ReadScene(paths, split, o.objects[0]);
      const int im = s.gt.begin()->first;
      const DepthImage d =
          SubsampleAlignedDepth(ReadDepthPng(paths.DepthPath(split, o.objects[0], im), s.cameras.at(im).depth_scale), 2);
      ASSERT_EQ(d.width, 320);
      size_t blocks = 0;
      EXPECT_LT(testing_util::CopiedBlockFraction(d, &blocks), 0.01) << split;
      EXPECT_GT(blocks, 10000u);
    }
  }
  EXPECT_TRUE(FileExists(paths.ModelPly(3)));
  EXPECT_TRUE(FileExists(paths.ModelsInfo()));
}

TEST(ProtocolTest, PosesAndGeometryAreConsistent) {
  const BopPaths paths(SmallDataset());
  const SceneAnnotations far = ReadScene(paths, "test_hand1000", 3);
  const SceneAnnotations close = ReadScene(paths, "test_hand200", 3);
  const CatalogueEntry& duck = CatalogueLookup(3);
  for (int im = 0; im < 4; ++im) {
    // The working distance is measured to the target's highest point along the optical axis (close)
    // or along the line of sight to it (far).
    const Pose T_cam_obj = close.gt.at(im)[0].T_cam_obj();
    const Eigen::Vector3d top_cam = T_cam_obj * Eigen::Vector3d(0, 0, 0.5 * duck.size_mm.z());
    EXPECT_NEAR(top_cam.z(), 200.0, 0.5);
    const Pose T_cam_obj_far = far.gt.at(im)[0].T_cam_obj();
    EXPECT_NEAR((T_cam_obj_far * Eigen::Vector3d(0, 0, 0.5 * duck.size_mm.z())).norm(), 1000.0, 40.0);
    // cam_R_w2c / cam_t_w2c is T_cam_base; with the true T_base_obj it gives scene_gt.
    const SceneCamera& sc = close.cameras.at(im);
    ASSERT_TRUE(sc.T_cam_world());
    EXPECT_TRUE(IsRotation(T_cam_obj.linear(), 1e-9));
  }
  // Steps rotate the target by 30 degrees about the turntable axis (plus encoder noise).
  const Pose a = close.gt.at(0)[0].T_cam_obj(), b = close.gt.at(2)[0].T_cam_obj();
  const Pose T_base_a = close.cameras.at(0).T_cam_world()->inverse() * a;
  const Pose T_base_b = close.cameras.at(2).T_cam_world()->inverse() * b;
  EXPECT_NEAR(RotationAngleBetween(T_base_a.linear(), T_base_b.linear()) * 180 / M_PI, 30.0, 0.2);
  // Repeats differ by noise only: the same pose to within robot repeatability and camera noise.
  const Pose r0 = close.gt.at(0)[0].T_cam_obj(), r1 = close.gt.at(1)[0].T_cam_obj();
  EXPECT_LT((r0.translation() - r1.translation()).norm(), 0.5);
  EXPECT_GT((r0.translation() - r1.translation()).norm(), 0.0);
}

TEST(ProtocolTest, MasksAndGtInfoFollowTheBopVisibilityRule) {
  const BopPaths paths(SmallDataset());
  for (const std::string split : {"test_hand200", "test_hand1000"}) {
    const int scene = 5, im = 1;
    const SceneAnnotations s = ReadScene(paths, split, scene);
    const SceneCamera& sc = s.cameras.at(im);
    const PinholeIntrinsics K = PinholeIntrinsics::FromK(sc.cam_K, 640, 480);
    const DepthImage depth = ReadDepthPng(paths.DepthPath(split, scene, im), sc.depth_scale);
    for (size_t g = 0; g < s.gt.at(im).size(); ++g) {
      const GtInstance& gt = s.gt.at(im)[g];
      // Render the model alone at its GT pose, independently of the protocol's scene.
      RenderScene alone;
      alone.AddInstance(alone.AddMesh(ReadPly(paths.ModelPly(gt.obj_id))), gt.T_cam_obj(), 0);
      const DepthImage model = Render(alone, K, Pose::Identity(), RenderOptions{{}, false, 0}).depth;
      const MaskImage visib = EstimateVisibMask(DepthToDistance(depth, K), DepthToDistance(model, K), 15.0);
      const MaskImage mask_file = ReadMask(paths.MaskPath(split, scene, im, static_cast<int>(g)));
      const MaskImage visib_file = ReadMask(paths.MaskVisibPath(split, scene, im, static_cast<int>(g)));
      size_t mask_diff = 0, visib_diff = 0, visib_count = 0, mask_count = 0;
      for (size_t i = 0; i < visib.data.size(); ++i) {
        mask_diff += (model.data[i] > 0) != (mask_file.data[i] > 0);
        visib_diff += (visib.data[i] > 0) != (visib_file.data[i] > 0);
        visib_count += visib_file.data[i] > 0;
        mask_count += mask_file.data[i] > 0;
        EXPECT_FALSE(visib_file.data[i] && !mask_file.data[i]);  // visible part of the silhouette
      }
      // The independent render places the model by T_cam_obj while the protocol's scene places it by
      // T_base_obj and the camera by T_base_cam (and casts the 3x canvas): float rounding may flip a
      // silhouette pixel or two, nothing more.
      const size_t tolerance = std::max<size_t>(2, mask_count / 500);
      EXPECT_LE(mask_diff, tolerance) << split << " gt " << g;
      EXPECT_LE(visib_diff, tolerance) << split << " gt " << g;
      const GtInfo& info = s.gt_info.at(im)[g];
      EXPECT_EQ(static_cast<size_t>(info.px_count_visib), visib_count);
      EXPECT_GE(info.px_count_all, static_cast<int>(mask_count));  // the 3x canvas counts outside pixels
      if (info.px_count_all > 0) {
        EXPECT_NEAR(info.visib_fract, static_cast<double>(info.px_count_visib) / info.px_count_all, 1e-12);
      }
    }
  }
}

TEST(ProtocolTest, SameSeedGivesByteIdenticalFiles) {
  const std::string other = UniqueTemp("protocol_again");
  fs::remove_all(other);
  CollectTurntableDataset(other, SmallProtocol());
  const auto a = ReadTree(SmallDataset()), b = ReadTree(other);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_TRUE(bytes == b.at(name)) << name << " differs";
  }
  // Another seed changes the noise.
  TurntableProtocolOptions o = SmallProtocol();
  o.seed = 12;
  o.objects = {3};
  const std::string third = UniqueTemp("protocol_seed12");
  fs::remove_all(third);
  CollectTurntableDataset(third, o);
  EXPECT_NE(ReadFileToString(third + "/test_hand200/000003/depth/000000.png"),
            a.at("test_hand200/000003/depth/000000.png"));
}

TEST(ProtocolTest, RejectsBadOptions) {
  TurntableProtocolOptions o = SmallProtocol();
  o.objects = {0};
  EXPECT_NE(o.Check(), "");
  o = SmallProtocol();
  o.repeats = 0;
  EXPECT_NE(o.Check(), "");
  o = SmallProtocol();
  o.distances_mm = {std::nan("")};
  EXPECT_NE(o.Check(), "");
  EXPECT_THROW(CollectTurntableDataset(UniqueTemp("never"), o), Error);
  EXPECT_FALSE(DirectoryExists(UniqueTemp("never")));
  // A run that fails after it started writing leaves neither the dataset nor its temporary folder.
  o = SmallProtocol();
  o.depth_scale = 0.001;  // 65 mm of range: below the sensors' min-Z, the cameras refuse it
  EXPECT_THROW(CollectTurntableDataset(UniqueTemp("failed"), o), Error);
  EXPECT_FALSE(DirectoryExists(UniqueTemp("failed")));
  EXPECT_FALSE(DirectoryExists(UniqueTemp("failed") + ".partial"));
}

TEST(ProtocolTest, LmoScansOnTheTurntable) {
  // The lmo set: LM-O's real duck and glue stand on the disc, are measured by both cameras, and the
  // dataset's models are the scans with LM-O's models_info (the glue's symmetry included).
  TurntableProtocolOptions o = SmallProtocol();
  o.object_set = "lmo";
  o.objects = {9, 11};
  o.steps = 1;
  o.repeats = 1;
  o.distances_mm = {200.0};
  const std::string dir = UniqueTemp("lmo");
  const TurntableDatasetSummary s = CollectTurntableDataset(dir, o);
  const BopPaths paths(dir);
  EXPECT_EQ(paths.ListScenes("test_hand200"), std::vector<int>({9, 11}));
  for (int obj : {9, 11}) {
    EXPECT_GT(s.target_points.at("test_top").at(obj), 200) << obj;
    EXPECT_GT(s.target_points.at("test_hand200").at(obj), 800) << obj;
    const SceneAnnotations scene = ReadScene(paths, "test_hand200", obj);
    EXPECT_GT(scene.gt_info.at(0)[0].visib_fract, 0.5) << obj;
    EXPECT_NE(scene.gt.at(0)[1].obj_id, obj);  // the occluder is another LM-O object
  }
  const ModelsInfo info = ReadModelsInfo(paths.ModelsInfo());
  const ModelsInfo published = ReadModelsInfo(testing_util::LmoDir() + "/models/models_info.json");
  for (const auto& [id, m] : info) {
    EXPECT_EQ(m.diameter, published.at(id).diameter) << id;
    EXPECT_EQ(m.symmetries_discrete.size(), published.at(id).symmetries_discrete.size()) << id;
  }
  EXPECT_EQ(info.at(11).symmetries_discrete.size(), 1u);
  EXPECT_NE(ReadFileToString(dir + "/rig.json").find("\"object_set\": \"lmo\""), std::string::npos);
  o.objects = {3};  // the paper's duck id is not an LM-O object
  EXPECT_NE(o.Check().find("not in the lmo set"), std::string::npos);
}

TEST(SimRigTest, RobotRepeatabilityAndTurntableEncoder) {
  SimNoiseOptions n;
  SimRobot robot(n, 3);
  const Pose target = MakePose(Eigen::Matrix3d::Identity(), {500, 0, 400});
  double sum2 = 0, rot2 = 0;
  const int trials = 4000;
  for (int i = 0; i < trials; ++i) {
    robot.MoveTo(target);
    EXPECT_TRUE(robot.CurrentPose().isApprox(target));
    const Pose e = target.inverse() * robot.TruePose();
    sum2 += e.translation().squaredNorm();
    rot2 += std::pow(RotationAngleBetween(Eigen::Matrix3d::Identity(), e.linear()), 2);
  }
  EXPECT_NEAR(std::sqrt(sum2 / trials / 3), n.robot_translation_sigma_mm, 0.1 * n.robot_translation_sigma_mm);
  EXPECT_NEAR(std::sqrt(rot2 / trials / 3) * 180 / M_PI, n.robot_rotation_sigma_deg, 0.1 * n.robot_rotation_sigma_deg);
  RigLayout layout;
  layout.clutter_objects = 0;
  SimWorld world(layout, 4.0);
  SimTurntable table(&world, n, 5);
  table.RotateTo(M_PI / 2);
  EXPECT_DOUBLE_EQ(table.Angle(), M_PI / 2);
  EXPECT_NEAR((world.turntable_angle() - M_PI / 2) * 180 / M_PI, n.turntable_offset_deg, 5 * n.turntable_sigma_deg);
}

}  // namespace
}  // namespace dlppf
