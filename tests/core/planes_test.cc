#include "src/core/planes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "src/core/error.h"

namespace dlppf {
namespace {

// A tilted table (a 400 x 400 mm plane 600 mm from the camera, 2 mm grid, 1 mm noise) with a 60 mm
// box standing on it: its top face (a small plane) and its four sides, all with their normals.
struct TableScene {
  PointCloud cloud;
  size_t table_points = 0;
};

TableScene MakeTableScene(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  const Eigen::Matrix3f R =
      Eigen::AngleAxisf(35.0f * static_cast<float>(M_PI) / 180.0f, Eigen::Vector3f::UnitX())
          .toRotationMatrix();
  const Eigen::Vector3f origin(0, 0, 600);
  const Eigen::Vector3f n = R * Eigen::Vector3f(0, 0, -1);  // towards the camera
  TableScene s;
  auto add = [&](const Eigen::Vector3f& p_table, const Eigen::Vector3f& n_table, bool on_table) {
    const Eigen::Vector3f p = origin + R * p_table;
    s.cloud.points.push_back(p + noise(rng) * n);
    s.cloud.normals.push_back(R * n_table);
    s.table_points += on_table;
  };
  for (float x = -200; x <= 200; x += 2) {
    for (float y = -200; y <= 200; y += 2) {
      if (std::abs(x) < 30 && std::abs(y) < 30) continue;  // under the box
      add({x, y, 0}, {0, 0, -1}, true);
    }
  }
  for (float x = -30; x <= 30; x += 2)
    for (float y = -30; y <= 30; y += 2) add({x, y, -60}, {0, 0, -1}, false);  // the box's top
  for (float t = -30; t <= 30; t += 2) {
    for (float h = 0; h <= 60; h += 2) {
      add({t, -30, -h}, {0, -1, 0}, false);
      add({t, 30, -h}, {0, 1, 0}, false);
      add({-30, t, -h}, {-1, 0, 0}, false);
      add({30, t, -h}, {1, 0, 0}, false);
    }
  }
  return s;
}

TEST(PlanesTest, RemovesTheTableAndKeepsTheObjectStandingOnIt) {
  const TableScene s = MakeTableScene(3);
  const PlaneRemovalResult r = RemoveLargestPlanes(s.cloud);
  ASSERT_EQ(r.planes.size(),
            1u);  // the box's top holds under 10 % of the points: not a support plane
  const Eigen::Vector3f n_true =
      Eigen::AngleAxisf(35.0f * static_cast<float>(M_PI) / 180.0f, Eigen::Vector3f::UnitX()) *
      Eigen::Vector3f(0, 0, -1);
  EXPECT_GT(r.planes[0].head<3>().dot(n_true), std::cos(0.5 * M_PI / 180.0));
  EXPECT_NEAR(r.planes[0][3], 600.0 * std::cos(35.0 * M_PI / 180.0),
              1.0);  // distance to the camera
  // Nearly all of the table goes (the tail of the 1 mm noise beyond 6 mm stays), and the box's
  // sides stay down to the table, their normals being across the plane's.
  EXPECT_GT(r.plane_points[0], 0.999 * s.table_points);
  const size_t box_points = s.cloud.size() - s.table_points;
  EXPECT_GE(r.kept.size(), box_points);
  EXPECT_LT(r.kept.size(), box_points + 0.001 * s.table_points);
  EXPECT_EQ(r.kept.normals.size(), r.kept.size());
  // Deterministic: the same cloud gives the same points.
  const PlaneRemovalResult again = RemoveLargestPlanes(s.cloud);
  ASSERT_EQ(again.kept.size(), r.kept.size());
  for (size_t i = 0; i < r.kept.size(); ++i) ASSERT_EQ(again.kept.points[i], r.kept.points[i]);
}

TEST(PlanesTest, WithoutNormalsTheBandDecidesAndBadOptionsAreRefused) {
  TableScene s = MakeTableScene(4);
  s.cloud.normals.clear();
  PlaneRemovalOptions o;
  const PlaneRemovalResult r = RemoveLargestPlanes(s.cloud, o);
  ASSERT_EQ(r.planes.size(), 1u);
  // The box's lowest 6 mm of each side (4 rows of 31 points x 4 sides) go with the table.
  const size_t box_points = s.cloud.size() - s.table_points;
  EXPECT_LT(r.kept.size(), box_points);
  EXPECT_GT(r.kept.size(), box_points - 4 * 4 * 31 - 10);
  EXPECT_TRUE(r.kept.normals.empty());
  o.max_planes = 0;
  EXPECT_EQ(RemoveLargestPlanes(s.cloud, o).kept.size(), s.cloud.size());
  o.max_planes = 2;
  o.distance_mm = 0.0;
  EXPECT_THROW(RemoveLargestPlanes(s.cloud, o), Error);
  o = PlaneRemovalOptions();
  o.min_fraction = 1.5;
  EXPECT_FALSE(o.Check().empty());
  EXPECT_TRUE(PlaneRemovalOptions().Check().empty());
}

}  // namespace
}  // namespace dlppf
