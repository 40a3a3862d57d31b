#include "datasets/visibility.h"

#include <gtest/gtest.h>

#include <cmath>

#include "src/core/error.h"

namespace dlppf {
namespace {

// 8 x 6 image, principal point at the centre.
PinholeIntrinsics SmallK() {
  PinholeIntrinsics K;
  K.width = 8;
  K.height = 6;
  K.fx = K.fy = 100.0;
  K.cx = 3.5;
  K.cy = 2.5;
  return K;
}

int Count(const MaskImage& m) {
  int n = 0;
  for (uint8_t v : m.data) n += v != 0;
  return n;
}

TEST(VisibilityTest, DepthToDistance) {
  const PinholeIntrinsics K = SmallK();
  DepthImage depth(8, 6, 1, 1000.0f);
  depth.at(1, 1) = 0.0f;
  const DepthImage dist = DepthToDistance(depth, K);
  const double x = (7 - 3.5) / 100.0 * 1000.0, y = (0 - 2.5) / 100.0 * 1000.0;
  EXPECT_NEAR(dist.at(7, 0), std::sqrt(x * x + y * y + 1000.0 * 1000.0), 1e-3);
  EXPECT_EQ(dist.at(1, 1), 0.0f);
  EXPECT_GT(dist.at(0, 0), dist.at(3, 2));  // farther off-axis, farther away
}

TEST(VisibilityTest, EstimateVisibMaskModes) {
  // Pixels: 0 visible, 1 occluded, 2 test missing, 3 model absent, 4 exactly at delta, 5 just over.
  DepthImage test(6, 1), model(6, 1);
  const float t[6] = {600, 500, 0, 500, 585, 584.9f};
  const float m[6] = {600, 600, 600, 0, 600, 600};
  for (int i = 0; i < 6; ++i) {
    test.data[i] = t[i];
    model.data[i] = m[i];
  }
  const MaskImage v19 = EstimateVisibMask(test, model, 15.0, VisibilityMode::kBop19);
  EXPECT_EQ(v19.data, (std::vector<uint8_t>{255, 0, 255, 0, 255, 0}));
  const MaskImage v18 = EstimateVisibMask(test, model, 15.0, VisibilityMode::kBop18);
  EXPECT_EQ(v18.data,
            (std::vector<uint8_t>{255, 0, 0, 0, 255, 0}));  // missing depth is not visible
  EXPECT_THROW(EstimateVisibMask(DepthImage(2, 2), DepthImage(2, 3), 15.0), Error);
}

TEST(VisibilityTest, MaskBboxHasNoPlusOne) {
  MaskImage m(10, 8);
  EXPECT_EQ(MaskBbox(m), (std::array<int, 4>{-1, -1, -1, -1}));
  m.at(4, 3) = 255;
  EXPECT_EQ(MaskBbox(m), (std::array<int, 4>{4, 3, 0, 0}));  // a single pixel has w = h = 0
  m.at(7, 6) = 1;
  m.at(2, 5) = 1;
  EXPECT_EQ(MaskBbox(m), (std::array<int, 4>{2, 3, 5, 3}));
  EXPECT_EQ(MaskBbox(m, -10, -8), (std::array<int, 4>{-8, -5, 5, 3}));
}

TEST(VisibilityTest, BigCanvasIntrinsics) {
  const PinholeIntrinsics big = BigCanvasIntrinsics(SmallK());
  EXPECT_EQ(big.width, 24);
  EXPECT_EQ(big.height, 18);
  EXPECT_EQ(big.cx, 11.5);
  EXPECT_EQ(big.cy, 8.5);
  EXPECT_EQ(big.fx, 100.0);
  EXPECT_EQ(big.fy, 100.0);
}

// The object's render on the 3x canvas: a block at depth `z` covering image columns [x0, x1] and
// rows [y0, y1] (image coordinates; may extend outside the image).
DepthImage BigRender(int x0, int x1, int y0, int y1, float z) {
  DepthImage big(24, 18);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) big.at(x + 8, y + 6) = z;
  return big;
}

TEST(ComputeGtInfoTest, PartlyOccludedAndTruncatedBlock) {
  const PinholeIntrinsics K = SmallK();
  // Object at 1000 mm over columns -2..5 and rows 1..3: 24 pixels, 18 of them inside the image.
  const DepthImage big = BigRender(-2, 5, 1, 3, 1000.0f);
  // Scene: background at 2000 mm, an occluder at 500 mm over columns 4..7 rows 0..3 (covers 6
  // object pixels), and one pixel without depth on the object (counts as visible in bop19, not as
  // valid).
  DepthImage test(8, 6, 1, 2000.0f);
  for (int y = 0; y <= 3; ++y)
    for (int x = 4; x <= 7; ++x) test.at(x, y) = 500.0f;
  test.at(0, 1) = 0.0f;
  MaskImage mask, mask_visib;
  const GtInfo info = ComputeGtInfo(test, big, K, 15.0, &mask, &mask_visib);
  EXPECT_EQ(info.px_count_all, 24);
  EXPECT_EQ(info.px_count_valid, 17);
  EXPECT_EQ(info.px_count_visib, 12);
  EXPECT_DOUBLE_EQ(info.visib_fract, 0.5);
  EXPECT_EQ(info.bbox_obj, (std::array<int, 4>{-2, 1, 7, 2}));  // x_max - x_min, no +1
  EXPECT_EQ(info.bbox_visib, (std::array<int, 4>{0, 1, 3, 2}));
  ASSERT_EQ(mask.width, 8);
  ASSERT_EQ(mask.height, 6);
  EXPECT_EQ(Count(mask), 18);
  EXPECT_EQ(Count(mask_visib), 12);
  EXPECT_EQ(mask.at(5, 2), 255);
  EXPECT_EQ(mask_visib.at(5, 2), 0);
  EXPECT_EQ(mask_visib.at(0, 1), 255);
  EXPECT_EQ(mask.at(6, 2), 0);
}

TEST(ComputeGtInfoTest, DeltaDecidesNearbySurfaces) {
  const PinholeIntrinsics K = SmallK();
  const DepthImage big = BigRender(2, 5, 1, 3, 1000.0f);  // 12 pixels, all inside
  DepthImage test(8, 6, 1, 2000.0f);
  for (int y = 1; y <= 3; ++y)
    for (int x = 2; x <= 3; ++x) test.at(x, y) = 995.0f;  // 5 mm in front of the object (Z)
  GtInfo info = ComputeGtInfo(test, big, K, 15.0);
  EXPECT_EQ(info.px_count_visib, 12);
  EXPECT_EQ(info.bbox_visib, (std::array<int, 4>{2, 1, 3, 2}));
  info = ComputeGtInfo(test, big, K, 1.0);
  EXPECT_EQ(info.px_count_visib, 6);
  EXPECT_EQ(info.bbox_visib, (std::array<int, 4>{4, 1, 1, 2}));
  EXPECT_DOUBLE_EQ(info.visib_fract, 0.5);
  EXPECT_EQ(info.px_count_valid, 12);
}

TEST(ComputeGtInfoTest, InvisibleInstancesGetMinusOneBoxes) {
  const PinholeIntrinsics K = SmallK();
  // Fully occluded.
  const DepthImage big = BigRender(2, 5, 1, 3, 1000.0f);
  GtInfo info = ComputeGtInfo(DepthImage(8, 6, 1, 300.0f), big, K, 15.0);
  EXPECT_EQ(info.px_count_all, 12);
  EXPECT_EQ(info.px_count_valid, 12);
  EXPECT_EQ(info.px_count_visib, 0);
  EXPECT_EQ(info.visib_fract, 0.0);
  EXPECT_EQ(info.bbox_obj, (std::array<int, 4>{-1, -1, -1, -1}));
  EXPECT_EQ(info.bbox_visib, (std::array<int, 4>{-1, -1, -1, -1}));
  // Entirely outside the image (right of it): counted on the big canvas only.
  info = ComputeGtInfo(DepthImage(8, 6, 1, 2000.0f), BigRender(9, 11, 0, 1, 800.0f), K, 15.0);
  EXPECT_EQ(info.px_count_all, 6);
  EXPECT_EQ(info.px_count_valid, 0);
  EXPECT_EQ(info.px_count_visib, 0);
  EXPECT_EQ(info.bbox_obj, (std::array<int, 4>{-1, -1, -1, -1}));
  // Not rendered at all.
  info = ComputeGtInfo(DepthImage(8, 6, 1, 2000.0f), DepthImage(24, 18), K, 15.0);
  EXPECT_EQ(info.px_count_all, 0);
  EXPECT_EQ(info.visib_fract, 0.0);
}

TEST(ComputeGtInfoTest, RejectsWrongSizes) {
  const PinholeIntrinsics K = SmallK();
  EXPECT_THROW(ComputeGtInfo(DepthImage(8, 5), DepthImage(24, 18), K, 15.0), Error);
  EXPECT_THROW(ComputeGtInfo(DepthImage(8, 6), DepthImage(8, 6), K, 15.0), Error);
}

}  // namespace
}  // namespace dlppf
