#include "src/core/kdtree.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace dlppf {
namespace {

struct Brute {
  int index;
  float d2;
};

std::vector<Brute> SortedByDistance(const std::vector<Eigen::Vector3f>& pts,
                                    const Eigen::Vector3f& q) {
  std::vector<Brute> out;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!pts[i].allFinite()) continue;
    out.push_back({static_cast<int>(i), (pts[i] - q).squaredNorm()});
  }
  std::sort(out.begin(), out.end(), [](const Brute& a, const Brute& b) { return a.d2 < b.d2; });
  return out;
}

class KdTreeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::mt19937 rng(2024);
    std::uniform_real_distribution<float> u(-100.0f, 100.0f);
    for (int i = 0; i < 2000; ++i) points_.emplace_back(u(rng), u(rng), 0.3f * u(rng));
    for (int i = 0; i < 100; ++i) queries_.emplace_back(u(rng), u(rng), u(rng));
    queries_.push_back(points_[17]);  // exactly on a point
  }
  std::vector<Eigen::Vector3f> points_, queries_;
};

TEST_F(KdTreeTest, NearestEqualsBruteForce) {
  const KdTree3 tree(points_);
  EXPECT_EQ(tree.size(), points_.size());
  for (const Eigen::Vector3f& q : queries_) {
    const std::vector<Brute> brute = SortedByDistance(points_, q);
    const Neighbour nn = tree.Nearest(q);
    EXPECT_EQ(nn.index, brute[0].index);
    EXPECT_NEAR(nn.squared_distance, brute[0].d2, 1e-3f * (1.0f + brute[0].d2));
  }
  EXPECT_EQ(tree.Nearest(points_[17]).index, 17);
  EXPECT_EQ(tree.Nearest(points_[17]).squared_distance, 0.0f);
}

TEST_F(KdTreeTest, KnnEqualsBruteForce) {
  const KdTree3 tree(points_);
  for (int k : {1, 5, 32}) {
    for (const Eigen::Vector3f& q : queries_) {
      const std::vector<Brute> brute = SortedByDistance(points_, q);
      const std::vector<Neighbour> knn = tree.Knn(q, k);
      ASSERT_EQ(knn.size(), static_cast<size_t>(k));
      for (int i = 0; i < k; ++i) {
        EXPECT_EQ(knn[i].index, brute[i].index) << "k=" << k << " i=" << i;
        EXPECT_NEAR(knn[i].squared_distance, brute[i].d2, 1e-3f * (1.0f + brute[i].d2));
        if (i) {
          EXPECT_LE(knn[i - 1].squared_distance, knn[i].squared_distance);
        }
      }
    }
  }
}

TEST_F(KdTreeTest, RadiusEqualsBruteForce) {
  const KdTree3 tree(points_);
  int compared = 0;
  for (float r : {0.5f, 10.0f, 35.0f}) {
    for (const Eigen::Vector3f& q : queries_) {
      const std::vector<Brute> brute = SortedByDistance(points_, q);
      std::vector<int> expected;
      bool on_sphere = false;  // float rounding could put such a point on either side
      for (const Brute& b : brute) {
        on_sphere |= std::abs(b.d2 - r * r) < 1e-4f * r * r;
        if (b.d2 < r * r) expected.push_back(b.index);
      }
      if (on_sphere) continue;
      ++compared;
      const std::vector<Neighbour> found = tree.Radius(q, r);
      std::vector<int> got;
      for (size_t i = 0; i < found.size(); ++i) {
        got.push_back(found[i].index);
        EXPECT_LT(found[i].squared_distance, r * r * (1 + 1e-5f));
        if (i) {
          EXPECT_LE(found[i - 1].squared_distance, found[i].squared_distance);  // closest first
        }
      }
      EXPECT_EQ(got, expected) << "r=" << r;
    }
  }
  EXPECT_GT(compared, 250);
}

TEST(KdTreeEdgeTest, EmptyTreeAndOversizedK) {
  const KdTree3 empty({});
  EXPECT_EQ(empty.size(), 0u);
  EXPECT_EQ(empty.Nearest(Eigen::Vector3f::Zero()).index, -1);
  EXPECT_TRUE(empty.Knn(Eigen::Vector3f::Zero(), 3).empty());
  EXPECT_TRUE(empty.Radius(Eigen::Vector3f::Zero(), 100.0f).empty());
  const KdTree3 three({{0, 0, 0}, {1, 0, 0}, {0, 3, 0}});
  const std::vector<Neighbour> all = three.Knn(Eigen::Vector3f(0.1f, 0, 0), 10);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].index, 0);
  EXPECT_EQ(all[1].index, 1);
  EXPECT_EQ(all[2].index, 2);
  EXPECT_NEAR(all[2].squared_distance, 0.01f + 9.0f, 1e-5f);
  EXPECT_TRUE(three.Knn(Eigen::Vector3f::Zero(), 0).empty());
}

TEST(KdTreeEdgeTest, NonFinitePointsAreSkippedButIndicesKept) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const KdTree3 tree(
      {{nan, 0, 0}, {5, 5, 5}, {0, std::numeric_limits<float>::infinity(), 0}, {1, 1, 1}});
  EXPECT_EQ(tree.size(), 2u);
  EXPECT_EQ(tree.Nearest(Eigen::Vector3f::Zero()).index, 3);
  const std::vector<Neighbour> all = tree.Knn(Eigen::Vector3f::Zero(), 4);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[1].index, 1);
  const std::vector<Neighbour> near = tree.Radius(Eigen::Vector3f::Zero(), 2.0f);
  ASSERT_EQ(near.size(), 1u);
  EXPECT_EQ(near[0].index, 3);
  EXPECT_NEAR(near[0].squared_distance, 3.0f, 1e-6f);
}

}  // namespace
}  // namespace dlppf
