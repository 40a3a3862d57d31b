#include "src/core/point_cloud.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace dlppf {
namespace {

PinholeIntrinsics SmallCamera() {
  PinholeIntrinsics K;
  K.width = 64;
  K.height = 48;
  K.fx = 60.0;
  K.fy = 62.0;
  K.cx = 31.7;
  K.cy = 23.2;
  return K;
}

// Depth of the plane n . p = d seen through pixel (u, v): p = Z * ((u - cx) / fx, (v - cy) / fy,
// 1).
float PlaneDepth(const PinholeIntrinsics& K, const Eigen::Vector3d& n, double d, int u, int v) {
  const Eigen::Vector3d ray((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
  return static_cast<float>(d / n.dot(ray));
}

DepthImage TiltedPlane(const PinholeIntrinsics& K, const Eigen::Vector3d& n, double d) {
  DepthImage depth(K.width, K.height);
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) depth.at(u, v) = PlaneDepth(K, n, d, u, v);
  return depth;
}

TEST(PointCloudTest, DepthToCloudBackprojectsEveryValidPixel) {
  const PinholeIntrinsics K = SmallCamera();
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.1, 1.0).normalized();
  DepthImage depth = TiltedPlane(K, n, 700.0);
  depth.at(3, 4) = 0.0f;                                       // no measurement
  depth.at(10, 11) = std::numeric_limits<float>::quiet_NaN();  // garbage
  depth.at(12, 13) = -5.0f;                                    // garbage
  const PointCloud cloud = DepthToPointCloud(depth, K, /*organized=*/false);
  ASSERT_EQ(cloud.size(), static_cast<size_t>(K.width * K.height - 3));
  EXPECT_FALSE(cloud.IsOrganized());
  for (const Eigen::Vector3f& p : cloud.points) {
    ASSERT_TRUE(p.allFinite());
    EXPECT_NEAR(n.dot(p.cast<double>()), 700.0, 1e-3);  // on the plane
  }
  // Row-major order: the first point is pixel (0, 0).
  const Eigen::Vector3f p0 = cloud.points[0];
  const double z0 = depth.at(0, 0);
  EXPECT_NEAR(p0.x(), (0 - K.cx) * z0 / K.fx, 1e-3);
  EXPECT_NEAR(p0.y(), (0 - K.cy) * z0 / K.fy, 1e-3);
  EXPECT_NEAR(p0.z(), z0, 1e-4);
}

TEST(PointCloudTest, OrganizedCloudKeepsTheGrid) {
  const PinholeIntrinsics K = SmallCamera();
  DepthImage depth = TiltedPlane(K, Eigen::Vector3d::UnitZ(), 500.0);
  depth.at(5, 7) = 0.0f;
  const PointCloud cloud = DepthToPointCloud(depth, K, /*organized=*/true);
  ASSERT_TRUE(cloud.IsOrganized());
  EXPECT_EQ(cloud.width, K.width);
  EXPECT_EQ(cloud.height, K.height);
  EXPECT_FALSE(cloud.points[7 * K.width + 5].allFinite());
  const Eigen::Vector3f& p = cloud.points[9 * K.width + 20];
  EXPECT_NEAR(p.x(), (20 - K.cx) * 500.0 / K.fx, 1e-3);
  EXPECT_NEAR(p.y(), (9 - K.cy) * 500.0 / K.fy, 1e-3);
  EXPECT_FLOAT_EQ(p.z(), 500.0f);
  EXPECT_EQ(RemoveInvalidPoints(cloud).size(), static_cast<size_t>(K.width * K.height - 1));
}

TEST(PointCloudTest, DepthCloudDepthRoundTripOnTiltedPlane) {
  const PinholeIntrinsics K = SmallCamera();
  const DepthImage depth = TiltedPlane(K, Eigen::Vector3d(-0.3, 0.25, 1.0).normalized(), 800.0);
  for (bool organized : {false, true}) {
    const DepthImage back = PointCloudToDepth(DepthToPointCloud(depth, K, organized), K);
    ASSERT_EQ(back.width, K.width);
    ASSERT_EQ(back.height, K.height);
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        ASSERT_NEAR(back.at(u, v), depth.at(u, v), 1e-3f * depth.at(u, v)) << u << "," << v;
      }
    }
  }
}

TEST(PointCloudTest, PointCloudToDepthZBufferAndClipping) {
  const PinholeIntrinsics K = SmallCamera();
  PointCloud cloud;
  const Eigen::Vector3d a = K.Backproject(10, 20, 900), b = K.Backproject(10, 20, 400);
  cloud.points = {a.cast<float>(),
                  b.cast<float>(),                                // same pixel: nearest wins
                  Eigen::Vector3f(0, 0, -100),                    // behind the camera
                  K.Backproject(-3, 5, 500).cast<float>(),        // left of the image
                  K.Backproject(30, 100, 500).cast<float>(),      // below the image
                  Eigen::Vector3f(std::nanf(""), 0, 500),         // not finite
                  K.Backproject(40.4, 30.6, 600).cast<float>()};  // rounds to pixel (40, 31)
  const DepthImage depth = PointCloudToDepth(cloud, K);
  EXPECT_FLOAT_EQ(depth.at(10, 20), 400.0f);
  EXPECT_FLOAT_EQ(depth.at(40, 31), 600.0f);
  int nonzero = 0;
  for (float d : depth.data) nonzero += d != 0.0f;
  EXPECT_EQ(nonzero, 2);
}

TEST(PointCloudTest, TransformPointCloudMovesPointsAndRotatesNormals) {
  PointCloud cloud;
  cloud.points = {Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(0, 2, 0)};
  cloud.normals = {Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(0, 1, 0)};
  const Pose T = MakePose(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                          Eigen::Vector3d(10, 0, 5));
  const PointCloud out = TransformPointCloud(cloud, T);
  EXPECT_TRUE(out.points[0].isApprox(Eigen::Vector3f(10, 1, 5), 1e-6f));
  EXPECT_TRUE(out.points[1].isApprox(Eigen::Vector3f(8, 0, 5), 1e-6f));
  // Normals rotate but do not translate.
  EXPECT_LT((out.normals[0] - Eigen::Vector3f(0, 1, 0)).norm(), 1e-6f);
  EXPECT_LT((out.normals[1] - Eigen::Vector3f(-1, 0, 0)).norm(), 1e-6f);
  // Inverse transform brings it back.
  const PointCloud back = TransformPointCloud(out, T.inverse());
  EXPECT_LT((back.points[1] - cloud.points[1]).norm(), 1e-5f);
}

TEST(PointCloudTest, RemoveInvalidPointsKeepsAttributesAligned) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  PointCloud cloud;
  cloud.width = 3;
  cloud.height = 1;
  cloud.points = {Eigen::Vector3f(1, 2, 3), Eigen::Vector3f(nan, nan, nan),
                  Eigen::Vector3f(4, 5, 6)};
  cloud.normals = {Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(0, 1, 0), Eigen::Vector3f(1, 0, 0)};
  cloud.colors = {{{1, 2, 3}}, {{4, 5, 6}}, {{7, 8, 9}}};
  const PointCloud out = RemoveInvalidPoints(cloud);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_FALSE(out.IsOrganized());
  EXPECT_EQ(out.points[1], Eigen::Vector3f(4, 5, 6));
  ASSERT_EQ(out.normals.size(), 2u);
  EXPECT_EQ(out.normals[1], Eigen::Vector3f(1, 0, 0));
  ASSERT_EQ(out.colors.size(), 2u);
  EXPECT_EQ(out.colors[1][0], 7);
}

}  // namespace
}  // namespace dlppf
