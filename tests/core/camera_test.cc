#include "src/core/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace dlppf {
namespace {

PinholeIntrinsics Kinect() {
  PinholeIntrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = 572.4114;
  K.fy = 573.57043;
  K.cx = 325.2611;
  K.cy = 242.04899;
  return K;
}

TEST(CameraTest, KMatrixLayoutAndFromK) {
  const PinholeIntrinsics in = Kinect();
  const Eigen::Matrix3d K = in.K();
  EXPECT_EQ(K(0, 0), in.fx);
  EXPECT_EQ(K(1, 1), in.fy);
  EXPECT_EQ(K(0, 2), in.cx);
  EXPECT_EQ(K(1, 2), in.cy);
  EXPECT_EQ(K(0, 1), 0.0);
  EXPECT_EQ(K(1, 0), 0.0);
  EXPECT_EQ(K(2, 0), 0.0);
  EXPECT_EQ(K(2, 1), 0.0);
  EXPECT_EQ(K(2, 2), 1.0);
  const PinholeIntrinsics back = PinholeIntrinsics::FromK(K, 640, 480);
  EXPECT_EQ(back.width, 640);
  EXPECT_EQ(back.height, 480);
  EXPECT_EQ(back.fx, in.fx);
  EXPECT_EQ(back.fy, in.fy);
  EXPECT_EQ(back.cx, in.cx);
  EXPECT_EQ(back.cy, in.cy);
}

TEST(CameraTest, ProjectKnownPoints) {
  const PinholeIntrinsics K = Kinect();
  const Eigen::Vector2d c = K.Project({0, 0, 1000});
  EXPECT_DOUBLE_EQ(c.x(), K.cx);
  EXPECT_DOUBLE_EQ(c.y(), K.cy);
  // x right, y down: a point right of and below the axis lands right of and below the centre.
  const Eigen::Vector2d p = K.Project({100, 50, 1000});
  EXPECT_NEAR(p.x(), K.cx + K.fx * 0.1, 1e-9);
  EXPECT_NEAR(p.y(), K.cy + K.fy * 0.05, 1e-9);
  // Same as K * p / z.
  const Eigen::Vector3d h = K.K() * Eigen::Vector3d(-30, 70, 650);
  EXPECT_NEAR(K.Project({-30, 70, 650}).x(), h.x() / h.z(), 1e-9);
  EXPECT_NEAR(K.Project({-30, 70, 650}).y(), h.y() / h.z(), 1e-9);
}

TEST(CameraTest, ProjectAndBackprojectAreInverse) {
  const PinholeIntrinsics K = Kinect();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 639), v(0, 479), z(100, 3000);
  for (int i = 0; i < 500; ++i) {
    const double uu = u(rng), vv = v(rng), zz = z(rng);
    const Eigen::Vector3d p = K.Backproject(uu, vv, zz);
    EXPECT_DOUBLE_EQ(p.z(), zz);
    const Eigen::Vector2d uv = K.Project(p);
    EXPECT_NEAR(uv.x(), uu, 1e-9);
    EXPECT_NEAR(uv.y(), vv, 1e-9);
    const Eigen::Vector3d q = K.Backproject(K.Project(p).x(), K.Project(p).y(), p.z());
    EXPECT_LT((q - p).norm(), 1e-9);
  }
}

TEST(CameraTest, ScaledHalvesVga) {
  PinholeIntrinsics K = Kinect();
  K.cx = 319.5;  // the exact image centre in the pixel-centre convention
  K.cy = 239.5;
  const PinholeIntrinsics S = K.Scaled(0.5);
  EXPECT_EQ(S.width, 320);
  EXPECT_EQ(S.height, 240);
  EXPECT_DOUBLE_EQ(S.fx, K.fx * 0.5);
  EXPECT_DOUBLE_EQ(S.fy, K.fy * 0.5);
  // The centre stays the centre: (319.5 + 0.5) * 0.5 - 0.5 = 159.5.
  EXPECT_DOUBLE_EQ(S.cx, 159.5);
  EXPECT_DOUBLE_EQ(S.cy, 119.5);
  // Off-centre principal point: c' = (c + 0.5) f - 0.5.
  const PinholeIntrinsics S2 = Kinect().Scaled(0.5);
  EXPECT_DOUBLE_EQ(S2.cx, (325.2611 + 0.5) * 0.5 - 0.5);
  EXPECT_DOUBLE_EQ(S2.cy, (242.04899 + 0.5) * 0.5 - 0.5);
  EXPECT_TRUE(S2.Check().empty());
}

TEST(CameraTest, ScaledKeepsTheRayThroughEachPixelArea) {
  // The left edge of pixel 0 (u = -0.5) and the right edge of the last pixel must map to the same
  // rays at both resolutions; equivalently the field of view is preserved.
  const PinholeIntrinsics K = Kinect();
  for (double f : {0.5, 0.25, 2.0}) {
    const PinholeIntrinsics S = K.Scaled(f);
    EXPECT_NEAR(S.HorizontalFov(), K.HorizontalFov(), 1e-12) << f;
    EXPECT_NEAR(S.VerticalFov(), K.VerticalFov(), 1e-12) << f;
    const Eigen::Vector3d ray = K.Backproject(-0.5, -0.5, 1.0);
    const Eigen::Vector3d ray_s = S.Backproject(-0.5, -0.5, 1.0);
    EXPECT_LT((ray - ray_s).norm(), 1e-12) << f;
  }
  const PinholeIntrinsics back = K.Scaled(0.5).Scaled(2.0);
  EXPECT_EQ(back.width, K.width);
  EXPECT_NEAR(back.cx, K.cx, 1e-12);
  EXPECT_NEAR(back.fy, K.fy, 1e-12);
}

TEST(CameraTest, FieldOfViewOfCentredCamera) {
  PinholeIntrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = K.fy = 320.0;
  K.cx = 319.5;
  K.cy = 239.5;
  EXPECT_NEAR(K.HorizontalFov(), M_PI / 2, 1e-12);  // half width 320 px at f = 320 px: 45 degrees
  EXPECT_NEAR(K.VerticalFov(), 2 * std::atan(240.0 / 320.0), 1e-12);
}

TEST(CameraTest, CheckReportsProblems) {
  EXPECT_EQ(Kinect().Check(), "");
  PinholeIntrinsics K = Kinect();
  K.width = 0;
  EXPECT_NE(K.Check().find("size"), std::string::npos) << K.Check();
  K = Kinect();
  K.fx = -1;
  EXPECT_NE(K.Check().find("focal"), std::string::npos) << K.Check();
  K = Kinect();
  K.cy = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(K.Check().find("finite"), std::string::npos) << K.Check();
  EXPECT_FALSE(PinholeIntrinsics().Check().empty());
}

}  // namespace
}  // namespace dlppf
