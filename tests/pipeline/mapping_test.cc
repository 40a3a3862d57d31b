// Eq. 2 and the min-Z search (Step 4), the one-stage move (Step 5) and the cloud removal (Step 6) on
// hand-built inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "src/core/error.h"
#include "src/pipeline/cloud_removal.h"
#include "src/pipeline/mapping.h"
#include "src/pipeline/move.h"

namespace dlppf {
namespace {

PinholeIntrinsics Intrinsics(int w, int h, double f) {
  PinholeIntrinsics K;
  K.width = w;
  K.height = h;
  K.fx = K.fy = f;
  K.cx = 0.5 * (w - 1);
  K.cy = 0.5 * (h - 1);
  return K;
}

TEST(MappingTest, EquationTwoOnAConstantDisparity) {
  // f = 500 px, t = 65 mm, d = 32.5 px: Z = f t / d = 1000 mm. Pixel (400, 300) of a 640x480 image is
  // (80.5, 60.5) px from the principal point: X = px t / d = 161 mm, Y = 121 mm.
  const PinholeIntrinsics K = Intrinsics(640, 480, 500);
  Image<float> disp(640, 480, 1, 32.5f);
  const TargetLocation loc = LocateTarget(disp, K, 65.0, K, {400, 300, 20}, {});
  ASSERT_TRUE(loc.ok) << loc.error;
  ASSERT_TRUE(loc.has_B);
  EXPECT_NEAR(loc.B_cam.z(), 1000.0, 1e-9);
  EXPECT_NEAR(loc.B_cam.x(), 80.5 * 2.0, 1e-9);
  EXPECT_NEAR(loc.B_cam.y(), 60.5 * 2.0, 1e-9);
  EXPECT_NEAR((loc.A_cam - loc.B_cam).norm(), 0.0, 1e-9);
  // A disc of diameter 20 px: every pixel within 10 px of the centre.
  EXPECT_GT(loc.region_pixels, 300);
  EXPECT_LT(loc.region_pixels, 330);
  EXPECT_EQ(loc.valid_pixels, loc.region_pixels);
}

TEST(MappingTest, ZminIsTheClosestPointOfTheRegionAndXyFollowTheCentreRay) {
  const PinholeIntrinsics K = Intrinsics(640, 480, 500);
  Image<float> disp(640, 480, 1, 32.5f);  // the table at 1000 mm
  // The object's top, 200 mm closer (d = 500 * 65 / 800 = 40.625 px), a 5x5 patch 12 px off the centre.
  for (int v = 298; v <= 302; ++v)
    for (int u = 310; u <= 314; ++u) disp.at(u, v) = 40.625f;
  // A taller object outside the region (30 px away) must not count.
  for (int v = 300; v <= 304; ++v)
    for (int u = 330; u <= 334; ++u) disp.at(u, v) = 65.0f;
  const TargetLocation loc = LocateTarget(disp, K, 65.0, K, {300, 300, 40}, {});
  ASSERT_TRUE(loc.ok) << loc.error;
  EXPECT_NEAR(loc.z_min_mm, 800.0, 1e-9);
  EXPECT_NEAR(loc.B_cam.z(), 1000.0, 1e-9);  // the centre pixel sees the table
  EXPECT_NEAR(loc.A_cam.z(), 800.0, 1e-9);
  EXPECT_NEAR(loc.A_cam.x(), (300 - K.cx) * 800.0 / 500.0, 1e-9);
  EXPECT_NEAR(loc.A_cam.y(), (300 - K.cy) * 800.0 / 500.0, 1e-9);
}

TEST(MappingTest, ColourAndDisparityResolutionsDiffer) {
  // The rc_visard: the detector sees 1280x960 colour, the disparity is 640x480 of the same camera.
  const PinholeIntrinsics Kd = Intrinsics(640, 480, 500);
  const PinholeIntrinsics Kc = Kd.Scaled(2.0);
  Image<float> disp(640, 480, 1, 32.5f);
  const TargetLocation a = LocateTarget(disp, Kd, 65.0, Kd, {400, 300, 20}, {});
  const TargetLocation b = LocateTarget(disp, Kd, 65.0, Kc, {2 * 400 + 0.5, 2 * 300 + 0.5, 40}, {});
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_NEAR((a.A_cam - b.A_cam).norm(), 0.0, 1e-9);
  EXPECT_EQ(a.region_pixels, b.region_pixels);
}

TEST(MappingTest, InvalidInputsAreFailuresNotCrashes) {
  const PinholeIntrinsics K = Intrinsics(640, 480, 500);
  Image<float> disp(640, 480, 1, 0.0f);  // no valid disparity anywhere
  TargetLocation loc = LocateTarget(disp, K, 65.0, K, {320, 240, 30}, {});
  EXPECT_FALSE(loc.ok);
  EXPECT_NE(loc.error.find("no valid depth"), std::string::npos) << loc.error;
  disp = Image<float>(640, 480, 1, 30.0f);
  EXPECT_FALSE(LocateTarget(disp, K, 65.0, K, {700, 240, 30}, {}).ok);       // outside the image
  EXPECT_FALSE(LocateTarget(disp, K, 65.0, K, {NAN, 240, 30}, {}).ok);
  EXPECT_FALSE(LocateTarget(disp, K, 65.0, K, {320, 240, 0}, {}).ok);        // no box
  EXPECT_FALSE(LocateTarget(disp, K, 0.0, K, {320, 240, 30}, {}).ok);        // no baseline
  EXPECT_FALSE(LocateTarget(Image<float>(), K, 65.0, K, {320, 240, 30}, {}).ok);
  MappingOptions bad;
  bad.z_quantile = 1.0;
  EXPECT_FALSE(LocateTarget(disp, K, 65.0, K, {320, 240, 30}, bad).ok);
  // The quantile ignores a few stray near matches.
  for (int u = 318; u <= 320; ++u) disp.at(u, 240) = 300.0f;
  MappingOptions robust;
  robust.z_quantile = 0.05;
  EXPECT_NEAR(LocateTarget(disp, K, 65.0, K, {320, 240, 30}, robust).z_min_mm, 500.0 * 65.0 / 30.0, 1e-9);
  EXPECT_NEAR(LocateTarget(disp, K, 65.0, K, {320, 240, 30}, {}).z_min_mm, 500.0 * 65.0 / 300.0, 1e-9);
}

TEST(MappingTest, DepthInputGivesTheSameLocationAsTheDisparity) {
  // A recording without disparity: depth Z = f t / d of the same scene.
  const PinholeIntrinsics K = Intrinsics(640, 480, 500);
  Image<float> disp(640, 480, 1, 32.5f), depth(640, 480, 1, 1000.0f);
  for (int v = 298; v <= 302; ++v)
    for (int u = 310; u <= 314; ++u) disp.at(u, v) = 40.625f, depth.at(u, v) = 800.0f;
  depth.at(0, 0) = 0.0f;
  const TargetLocation a = LocateTarget(disp, K, 65.0, K, {300, 300, 40}, {});
  const TargetLocation b = LocateTargetInDepth(depth, K, K, {300, 300, 40}, {});
  ASSERT_TRUE(a.ok && b.ok) << b.error;
  EXPECT_NEAR((a.A_cam - b.A_cam).norm(), 0.0, 1e-9);
  EXPECT_NEAR((a.B_cam - b.B_cam).norm(), 0.0, 1e-9);
  EXPECT_FALSE(LocateTargetInDepth(Image<float>(), K, K, {300, 300, 40}, {}).ok);
}

TEST(MoveTest, TheTargetLandsAtTheImageCentreAtTheWorkingDistance) {
  const Pose T_base_cam_top = LookAt({600, 0, 1100}, {600, 0, 0}, {-1, 0, 0});
  const Pose T_flange_cam = MakePose(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix(), {0, 60, 40});
  const Eigen::Vector3d A_base(640, -30, 95);
  const Eigen::Vector3d A_cam_top = T_base_cam_top.inverse() * A_base;
  MoveOptions o;
  o.working_distance_mm = 200;
  const MovePlan plan = PlanOneStageMove(A_cam_top, T_base_cam_top, T_flange_cam, o);
  ASSERT_TRUE(plan.ok) << plan.error;
  EXPECT_NEAR((plan.A_base - A_base).norm(), 0.0, 1e-9);
  const Eigen::Vector3d in_hand = (plan.T_base_flange * T_flange_cam).inverse() * A_base;
  EXPECT_NEAR(in_hand.x(), 0.0, 1e-9);  // on the optical axis: the image centre
  EXPECT_NEAR(in_hand.y(), 0.0, 1e-9);
  EXPECT_NEAR(in_hand.z(), 200.0, 1e-9);
  // Looking straight down: the camera's z is the base's -z.
  EXPECT_NEAR(plan.T_base_cam_hand.linear().col(2).z(), -1.0, 1e-12);
}

TEST(MoveTest, OutsideTheWorkspaceIsRefused) {
  const Pose T_base_cam_top = LookAt({600, 0, 1100}, {600, 0, 0}, {-1, 0, 0});
  MoveOptions o;
  o.workspace.max_mm.z() = 250;  // the flange cannot go up to 200 mm above a 95 mm target
  const MovePlan plan = PlanOneStageMove(T_base_cam_top.inverse() * Eigen::Vector3d(600, 0, 95), T_base_cam_top,
                                         Pose::Identity(), o);
  EXPECT_FALSE(plan.ok);
  EXPECT_NE(plan.error.find("workspace"), std::string::npos) << plan.error;
  o = MoveOptions();
  o.working_distance_mm = -1;
  EXPECT_FALSE(PlanOneStageMove(Eigen::Vector3d(0, 0, 1000), T_base_cam_top, Pose::Identity(), o).ok);
}

TEST(CloudRemovalTest, KeepsTheObjectAndDropsTheTable) {
  // A camera 200 mm above a 60 mm tall 40 x 40 mm box standing on a table at z = 20 mm, a second box
  // 150 mm away; points on a 2 mm grid.
  const Pose T_base_cam = LookAt({600, 0, 280}, {600, 0, 0}, {1, 0, 0});
  const Pose T_cam_base = T_base_cam.inverse();
  PointCloud cloud;
  size_t object = 0;
  for (double x = 450; x <= 750; x += 2)
    for (double y = -150; y <= 150; y += 2) {
      double z = 20;  // table
      const bool on_box = std::abs(x - 600) <= 20 && std::abs(y) <= 20;
      const bool on_other = std::abs(x - 750 + 10) <= 20 && std::abs(y) <= 20;
      if (on_box) z = 80;
      if (on_other) z = 120;
      object += on_box;
      cloud.points.push_back((T_cam_base * Eigen::Vector3d(x, y, z)).cast<float>());
    }
  cloud.points.push_back(Eigen::Vector3f::Constant(NAN));
  CloudRemovalOptions o;
  o.support_z_mm = 20.0;
  CloudRemovalStats stats;
  const PointCloud cut = RemoveOutsideTarget(cloud, T_base_cam, {600, 0, 80}, 80.0, o, &stats);
  EXPECT_EQ(stats.input_points, cloud.points.size() - 1);
  EXPECT_EQ(cut.points.size(), object);
  for (const Eigen::Vector3f& p : cut.points) EXPECT_NEAR((T_base_cam * p.cast<double>()).z(), 80.0, 1e-3);
  // Without the support height the cylinder alone keeps the table under the object.
  o.support_z_mm.reset();
  EXPECT_GT(RemoveOutsideTarget(cloud, T_base_cam, {600, 0, 80}, 80.0, o).points.size(), 2 * object);
  o.radius_scale = -1;
  EXPECT_THROW(RemoveOutsideTarget(cloud, T_base_cam, {600, 0, 80}, 80.0, o), Error);
}

TEST(CloudRemovalTest, MaskCropKeepsTheMaskGrownByTheDilation) {
  PointCloud c;
  c.width = 10;
  c.height = 8;
  for (int i = 0; i < 80; ++i) c.points.push_back(Eigen::Vector3f(i % 10, i / 10, 500));
  c.points[44] = Eigen::Vector3f::Constant(NAN);
  MaskImage m(10, 8);
  m.at(4, 4) = 255;
  m.at(5, 4) = 255;
  EXPECT_EQ(KeepInsideMask(c, m, 0).points.size(), 1u);  // (4, 4) is invalid
  EXPECT_EQ(KeepInsideMask(c, m, 1).points.size(), 4u * 3 - 1);
  EXPECT_THROW(KeepInsideMask(c, MaskImage(5, 5), 0), Error);
}

}  // namespace
}  // namespace dlppf
