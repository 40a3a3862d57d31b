// The detector's training data: deterministic per seed, and its protocol-style images lay a target
// out at the turntable's centre as the turntable protocol does (the held-out split's layout).
#include "src/rig/detector_data.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "datasets/bop.h"
#include "src/core/file_io.h"
#include "tests/core/test_util.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

DetectorDataOptions Small(double protocol_fraction) {
  DetectorDataOptions o;
  o.images = 4;
  o.images_per_world = 2;
  o.heldout_occluders = -1;
  o.protocol_fraction = protocol_fraction;
  o.seed = 5;
  return o;
}

TEST(DetectorDataTest, SameSeedSameFilesAndProtocolScenesCentreTheTarget) {
  const std::string dir = testing_util::MakeTempDir();
  WriteDetectorTrainingSet(dir + "/a", Small(1.0));
  WriteDetectorTrainingSet(dir + "/b", Small(1.0));
  for (const char* f :
       {"train_pbr/000000/scene_gt.json", "train_pbr/000000/scene_gt_info.json",
        "train_pbr/000000/rgb/000003.png", "train_pbr/000000/mask_visib/000002_000000.png"})
    EXPECT_EQ(ReadFileToString(dir + "/a/" + f), ReadFileToString(dir + "/b/" + f)) << f;
  // Every image a protocol scene: gt 0 is the target, upright at the disc's centre, which the top
  // camera sees at about 1 m; 0-3 occluders follow it.
  const SceneGt gt = ReadSceneGt(dir + "/a/train_pbr/000000/scene_gt.json");
  const SceneCameras cams = ReadSceneCameras(dir + "/a/train_pbr/000000/scene_camera.json");
  ASSERT_EQ(gt.size(), 4u);
  const Eigen::Vector3d centre_base(600, 0, 20);  // RigLayout's T_base_table
  for (const auto& [im, instances] : gt) {
    ASSERT_GE(instances.size(), 1u);
    EXPECT_LE(instances.size(), 4u);
    const Pose T_world_cam = cams.at(im).T_cam_world()->inverse();  // the world is the robot base
    const Eigen::Vector3d target_base = T_world_cam * instances[0].cam_t_m2c;
    EXPECT_LT((target_base - centre_base).head<2>().norm(), 25.0) << "image " << im;
  }
  // Another fraction draws other scenes.
  WriteDetectorTrainingSet(dir + "/c", Small(0.0));
  EXPECT_NE(ReadFileToString(dir + "/a/train_pbr/000000/scene_gt.json"),
            ReadFileToString(dir + "/c/train_pbr/000000/scene_gt.json"));
  DetectorDataOptions bad = Small(1.5);
  EXPECT_NE(bad.Check(), "");
}

// The banana beside the nine (Table 6's detector): shown and labelled in the random subsets, exported
// with the models (class 10), never in the protocol's scenes; a set's own object or an unknown id as an
// extra is refused.
TEST(DetectorDataTest, ExtraObjectsAppearInTheRandomScenesOnly) {
  const std::string dir = testing_util::MakeTempDir();
  DetectorDataOptions o = Small(0.0);
  o.images = 12;
  o.min_objects = 6;
  o.max_objects = 10;
  o.extra_objects = {kBananaId};
  ASSERT_EQ(o.Check(), "");
  WriteDetectorTrainingSet(dir + "/x", o);
  int bananas = 0;
  for (const auto& [im, instances] : ReadSceneGt(dir + "/x/train_pbr/000000/scene_gt.json"))
    for (const GtInstance& g : instances) bananas += g.obj_id == kBananaId;
  EXPECT_GE(bananas, 4);  // 6-10 of 10 objects in each of 12 images
  EXPECT_TRUE(fs::exists(dir + "/x/models/obj_000010.ply"));
  o.protocol_fraction = 1.0;
  WriteDetectorTrainingSet(dir + "/y", o);
  for (const auto& [im, instances] : ReadSceneGt(dir + "/y/train_pbr/000000/scene_gt.json"))
    for (const GtInstance& g : instances) EXPECT_NE(g.obj_id, kBananaId) << "image " << im;
  o.extra_objects = {3};
  EXPECT_NE(o.Check().find("one of the set's own"), std::string::npos);
  o.extra_objects = {42};
  EXPECT_NE(o.Check().find("extra_objects"), std::string::npos);
  o.extra_objects = {kBananaId};
  o.max_objects = 11;
  EXPECT_NE(o.Check(), "");
}

}  // namespace
}  // namespace dlppf
