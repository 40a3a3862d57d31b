// The protocol rig: every draw seeded by its sample (the same capture in any order and on any rig), the
// views aimed at the nominal highest point, and the ground truth of a capture consistent with the world.
#include "src/rig/protocol_rig.h"

#include <gtest/gtest.h>

#include <set>

#include "src/core/error.h"
#include "src/core/seed.h"

namespace dlppf {
namespace {

ProtocolRigOptions SmallOptions() {
  ProtocolRigOptions o;
  o.rig.layout.clutter_objects = 2;
  o.rig.mesh_cell_mm = 4.0;
  o.rig.seed = 5;
  o.occluders = 2;
  o.placement_sigma_mm = 3.0;
  o.placement_sigma_deg = 2.0;
  return o;
}

TEST(ProtocolSeedTest, EveryStreamAndIdGivesItsOwnSeed) {
  std::set<uint64_t> seeds;
  for (RigStream s : {RigStream::kOccluders, RigStream::kTurntable, RigStream::kHandCamera, RigStream::kPlacementNoise})
    for (int obj : {0, 1, 3})
      for (int step : {0, 1})
        for (uint64_t view : {0, 1, 2}) seeds.insert(ProtocolSeed(1, s, obj, step, 0, view));
  EXPECT_EQ(seeds.size(), 4u * 3 * 2 * 3);
  EXPECT_NE(ProtocolSeed(1, RigStream::kRobot, 3), ProtocolSeed(2, RigStream::kRobot, 3));
  // The scheme is SeedOf over the stream and the ids (+1000).
  EXPECT_EQ(ProtocolSeed(7, RigStream::kTopLight, 3, 2, 1, 9), SeedOf(7, {6, 1003, 1002, 1001, 9}));
}

TEST(ProtocolRigTest, ACaptureDependsOnItsSampleOnlyNotOnWhatCameBefore) {
  ProtocolRig fresh(SmallOptions()), used(SmallOptions());
  // The used rig has seen other objects, steps and moves first.
  used.SetSample(1, 0);
  used.CaptureTop(0);
  used.SetSample(3, 4);
  used.CaptureHand(1, 2, used.FarView(3, 850) * used.options().rig.layout.T_flange_cam_hand.inverse());
  for (ProtocolRig* rig : {&fresh, &used}) rig->SetSample(3, 2);
  const Pose flange = fresh.HandView(3, 200) * fresh.options().rig.layout.T_flange_cam_hand.inverse();
  const RgbdFrame a = fresh.CaptureHand(1, 3, flange), b = used.CaptureHand(1, 3, flange);
  EXPECT_EQ(a.depth.data, b.depth.data);
  EXPECT_EQ(a.rgb.data, b.rgb.data);
  EXPECT_EQ(fresh.robot().TruePose().matrix(), used.robot().TruePose().matrix());
  EXPECT_EQ(fresh.turntable().Angle(), used.turntable().Angle());
  EXPECT_EQ(fresh.world().turntable_angle(), used.world().turntable_angle());
  EXPECT_EQ(fresh.CaptureTop(1).depth.data, used.CaptureTop(1).depth.data);
  // Another repeat of the same view is another draw of the sensor's noise.
  EXPECT_NE(fresh.CaptureHand(2, 3, flange).depth.data, a.depth.data);
}

TEST(ProtocolRigTest, ViewsAimAtTheNominalTopAndTheGtMatchesTheWorld) {
  ProtocolRig rig(SmallOptions());
  const std::vector<SimWorld::PlacedObject>& placed = rig.SetSample(3, 1);
  ASSERT_EQ(placed.size(), 3u);
  EXPECT_EQ(placed[0].obj_id, 3);
  const double height = rig.world().object_set().Lookup(3).size_mm.z();
  const Eigen::Vector3d top = rig.NominalTop(3);
  EXPECT_NEAR((top - rig.options().rig.layout.T_base_table * Eigen::Vector3d(0, 0, height)).norm(), 0.0, 1e-9);
  // Far views: 1 m from the nominal top, tilted 35 deg towards the robot; close ones straight down.
  const Pose far = rig.HandView(3, 1000), close = rig.HandView(3, 200);
  EXPECT_NEAR((far.translation() - top).norm(), 1000.0, 1e-6);
  EXPECT_NEAR(std::acos(-far.linear().col(2).z()) * 180 / M_PI, 35.0, 1e-6);
  EXPECT_NEAR((close.translation() - (top + Eigen::Vector3d(0, 0, 200))).norm(), 0.0, 1e-6);
  EXPECT_NEAR(rig.FarView(3, 200).translation().z() - top.z(), 200 * std::cos(35 * M_PI / 180), 1e-6);
  // The top view's GT: every placed object in gt order, at its true pose, the target in view.
  const RgbdFrame frame = rig.CaptureTop(0);
  const Pose T_base_cam = rig.top().CurrentPose();
  const std::vector<PlacedGt> gt = PlacedObjectsGt(rig.world(), frame, T_base_cam, 15.0, 1);
  ASSERT_EQ(gt.size(), placed.size());
  for (size_t k = 0; k < gt.size(); ++k) {
    EXPECT_EQ(gt[k].gt_index, static_cast<int>(k));
    EXPECT_EQ(gt[k].obj_id, placed[k].obj_id);
    const Pose expected = T_base_cam.inverse() * rig.world().T_base_obj(placed[k]);
    EXPECT_LT((gt[k].T_cam_obj.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE(gt[k].info.px_count_visib, gt[k].info.px_count_all);
  }
  EXPECT_GT(gt[0].info.visib_fract, 0.5);
  EXPECT_EQ(gt[0].mask_visib.width, frame.rgb.width);
}

TEST(ProtocolRigTest, BadOptionsAreRefused) {
  ProtocolRigOptions o = SmallOptions();
  o.occluders = 5;
  EXPECT_NE(o.Check().find("occluders"), std::string::npos);
  o = SmallOptions();
  o.rig.object_set = "nope";
  EXPECT_NE(o.Check().find("object_set"), std::string::npos);
  o = SmallOptions();
  o.far_view_tilt_deg = 85;
  EXPECT_THROW(ProtocolRig rig(o), Error);
}

}  // namespace
}  // namespace dlppf
