// OoIDH: detections grouped by class, counted, and one query per instance in an order that does not
// depend on the order the network emitted them in.
#include "src/detect/ooidh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "src/core/error.h"
#include "src/detect/detector.h"

namespace dlppf {
namespace {

Detection2D Det(int cls, double score, double x, double y) {
  Detection2D d;
  d.category_id = cls;
  d.score = score;
  d.bbox = {x, y, 20, 10};
  return d;
}

TEST(OoidhTest, GroupsCountsAndOrdersWhateverTheInputOrder) {
  std::vector<Detection2D> dets = {Det(5, 0.7, 100, 10), Det(2, 0.9, 10, 10), Det(5, 0.95, 300, 40),
                                   Det(2, 0.9, 5, 50), Det(7, 0.5, 0, 0)};
  const OoidhResult ref = BuildQueryList(dets);
  ASSERT_EQ(ref.queries.size(), 5u);
  EXPECT_EQ(ref.count_per_class.at(2), 2);
  EXPECT_EQ(ref.count_per_class.at(5), 2);
  EXPECT_EQ(ref.count_per_class.at(7), 1);
  // By class, then score, then box (the two 0.9 class-2 detections tie on score: x decides).
  EXPECT_EQ(ref.queries[0].obj_id, 2);
  EXPECT_EQ(ref.queries[0].bbox[0], 5);
  EXPECT_EQ(ref.queries[1].bbox[0], 10);
  EXPECT_EQ(ref.queries[2].obj_id, 5);
  EXPECT_DOUBLE_EQ(ref.queries[2].score, 0.95);
  EXPECT_EQ(ref.queries[3].instance, 1);
  EXPECT_DOUBLE_EQ(ref.queries[4].u, 10.0);  // box centre
  EXPECT_DOUBLE_EQ(ref.queries[4].v, 5.0);
  for (size_t i = 0; i < ref.queries.size(); ++i) EXPECT_EQ(ref.queries[i].query_id, static_cast<int>(i));
  std::mt19937 rng(3);
  std::vector<size_t> order(dets.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  for (int trial = 0; trial < 20; ++trial) {
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<Detection2D> shuffled;
    for (size_t i : order) shuffled.push_back(dets[i]);
    const OoidhResult r = BuildQueryList(shuffled);
    for (size_t i = 0; i < r.queries.size(); ++i) {
      EXPECT_EQ(r.queries[i].obj_id, ref.queries[i].obj_id);
      EXPECT_EQ(r.queries[i].bbox, ref.queries[i].bbox);
      EXPECT_EQ(r.queries[i].instance, ref.queries[i].instance);
    }
  }
  const OoidhResult only5 = BuildQueryList(dets, {5});
  ASSERT_EQ(only5.queries.size(), 2u);
  EXPECT_EQ(only5.count_per_class.size(), 1u);
}

TEST(CompactDetectorTest, MissingOrCorruptModelIsAClearError) {
  EXPECT_THROW(LoadCompactDetector("/nonexistent/model"), Error);
  DetectOptions bad;
  bad.min_score = 1.5;
  EXPECT_NE(bad.Check(), "");
  bad.min_score = 0.3;
  bad.roi = std::array<int, 4>{0, 0, 0, 10};
  EXPECT_NE(bad.Check(), "");
}

}  // namespace
}  // namespace dlppf
