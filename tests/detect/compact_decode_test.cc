// The compact detector's decoder on hand-built network outputs: heatmap peaks on one ridge of one
// class are one instance (a long object raising two maxima), peaks across a valley or of two
// classes are two. tests/python/test_detect.py runs the Python decoder on the same outputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

#include "src/detect/detector.h"

namespace dlppf {
namespace {

constexpr int kClasses = 10, kH = 30, kW = 40;

struct Outputs {
  std::vector<float> sem = std::vector<float>(kClasses * kH * kW, 0.0f);
  std::vector<float> heat = std::vector<float>(kH * kW, 0.0f);
  std::vector<float> off = std::vector<float>(2 * kH * kW, 0.0f);
  float& Sem(int c, int y, int x) { return sem[(c * kH + y) * kW + x]; }
  float& Heat(int y, int x) { return heat[y * kW + x]; }
  // Pixels of class c in rows y0..y1, columns x0..x1, voting for (cy, cx); background elsewhere.
  void Bar(int c, int y0, int y1, int x0, int x1, int cy, int cx) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        Sem(c, y, x) = 5.0f;
        off[y * kW + x] = static_cast<float>(cx - x);
        off[kH * kW + y * kW + x] = static_cast<float>(cy - y);
      }
  }
  std::vector<Detection2D> Decode(double ridge) {
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        bool any = false;
        for (int c = 1; c < kClasses; ++c) any = any || Sem(c, y, x) > 0;
        if (!any) Sem(0, y, x) = 5.0f;
      }
    DetectOptions o;
    o.merge_ridge = ridge;
    return DecodeCompactOutputs(sem.data(), kClasses, heat.data(), off.data(), kH, kW, 8 * kW,
                                8 * kH, o);
  }
};

// A phone-like bar (class 9, rows 4-25) whose heatmap has maxima at rows 8 and 20 and a saddle of
// 0.5 in between; the top half votes for the upper peak, the bottom half for the lower one.
Outputs LongObject(int lower_class) {
  Outputs o;
  o.Bar(9, 4, 14, 10, 15, 8, 12);
  o.Bar(lower_class, 15, 25, 10, 15, 20, 12);
  // Falling by 0.05 per row from each maximum, to a saddle of 0.5 at row 14.
  for (int y = 6; y <= 22; ++y)
    o.Heat(y, 12) = std::max(0.9f - 0.05f * std::abs(y - 8), 0.8f - 0.05f * std::abs(y - 20));
  o.Heat(14, 12) = 0.5f;
  return o;
}

TEST(CompactDecodeTest, PeaksOnOneRidgeAreOneInstance) {
  const std::vector<Detection2D> merged = LongObject(9).Decode(0.2);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_EQ(merged[0].category_id, 9);
  EXPECT_FLOAT_EQ(merged[0].score, 0.9f);
  // The whole bar, rows 4-25 and columns 10-15 of the grid, scaled by 8.
  EXPECT_NEAR(merged[0].bbox[1], 8 * 4, 8);
  EXPECT_NEAR(merged[0].bbox[3], 8 * 22, 8);
  EXPECT_NEAR(merged[0].bbox[2], 8 * 6, 8);
  // Without merging, the two halves.
  EXPECT_EQ(LongObject(9).Decode(0.0).size(), 2u);
  // A ridge too low for the threshold: 0.5 < 0.7 x 0.8.
  EXPECT_EQ(LongObject(9).Decode(0.7).size(), 2u);
}

TEST(CompactDecodeTest, PeaksOfTwoClassesOrAcrossAValleyStayApart) {
  EXPECT_EQ(LongObject(7).Decode(0.2).size(), 2u);
  Outputs o = LongObject(9);
  o.Heat(14, 12) = 0.05f;  // the heatmap falls between two touching objects of one class
  EXPECT_EQ(o.Decode(0.2).size(), 2u);
}

}  // namespace
}  // namespace dlppf
