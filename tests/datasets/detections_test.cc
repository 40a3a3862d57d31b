#include <gtest/gtest.h>

#include <random>

#include "datasets/results.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "tests/core/test_util.h"

namespace dlppf {
namespace {

// Builds a mask from rows of '0'/'1'.
MaskImage MaskFromRows(const std::vector<std::string>& rows) {
  MaskImage m(static_cast<int>(rows[0].size()), static_cast<int>(rows.size()));
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) m.at(x, y) = rows[y][x] == '1' ? 255 : 0;
  return m;
}

TEST(RleTest, HandComputedColumnMajorCounts) {
  // H = 3, W = 2:        column 0 = (0, 1, 0), column 1 = (1, 1, 0)
  //   0 1                flattened in Fortran order: 0 1 0 1 1 0
  //   1 1                runs: 1 zero, 1 one, 1 zero, 2 ones, 1 zero
  //   0 0
  const MaskImage mask = MaskFromRows({"01", "11", "00"});
  const Rle rle = MaskToRle(mask);
  EXPECT_EQ(rle.height, 3);
  EXPECT_EQ(rle.width, 2);
  EXPECT_EQ(rle.counts, (std::vector<uint32_t>{1, 1, 1, 2, 1}));
  EXPECT_EQ(RleArea(rle), 3);
  EXPECT_EQ(RleToMask(rle).data, mask.data);
}

TEST(RleTest, FirstPixelSetStartsWithZeroRun) {
  // Column 0 = (1, 1), column 1 = (1, 0): 1 1 1 0.
  const Rle rle = MaskToRle(MaskFromRows({"11", "10"}));
  EXPECT_EQ(rle.counts, (std::vector<uint32_t>{0, 3, 1}));
  EXPECT_EQ(RleArea(rle), 3);
}

TEST(RleTest, EmptyAndFullMasks) {
  const Rle empty = MaskToRle(MaskFromRows({"00", "00", "00"}));
  EXPECT_EQ(empty.counts, (std::vector<uint32_t>{6}));
  EXPECT_EQ(RleArea(empty), 0);
  const Rle full = MaskToRle(MaskFromRows({"11", "11", "11"}));
  EXPECT_EQ(full.counts, (std::vector<uint32_t>{0, 6}));
  EXPECT_EQ(RleArea(full), 6);
  EXPECT_EQ(RleToMask(full).data, std::vector<uint8_t>(6, 255));
  // Last pixel only.
  EXPECT_EQ(MaskToRle(MaskFromRows({"00", "00", "01"})).counts, (std::vector<uint32_t>{5, 1}));
}

TEST(RleTest, RandomMasksRoundTrip) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const int w = 1 + trial % 7, h = 1 + (trial * 3) % 11;
    MaskImage m(w, h);
    std::bernoulli_distribution on(0.1 + 0.04 * trial);
    int area = 0;
    for (uint8_t& v : m.data) {
      v = on(rng) ? 255 : 0;
      area += v != 0;
    }
    const Rle rle = MaskToRle(m);
    uint64_t total = 0;
    for (uint32_t c : rle.counts) total += c;
    EXPECT_EQ(total, static_cast<uint64_t>(w * h));
    for (size_t i = 1; i < rle.counts.size(); ++i)
      EXPECT_GT(rle.counts[i], 0u);  // only the first may be 0
    EXPECT_EQ(RleArea(rle), area);
    EXPECT_EQ(RleToMask(rle).data, m.data) << "trial " << trial;
  }
}

TEST(RleTest, CountsThatDoNotSumToTheImageAreRejected) {
  Rle rle;
  rle.height = 3;
  rle.width = 2;
  rle.counts = {1, 1, 1, 2};  // 5 != 6
  EXPECT_THROW(RleToMask(rle), Error);
  rle.counts = {1, 1, 1, 2, 1, 1};  // 7 != 6
  EXPECT_THROW(RleToMask(rle), Error);
  try {
    RleToMask(rle);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("counts"), std::string::npos) << e.what();
  }
}

Detection2D MakeDetection() {
  Detection2D d;
  d.scene_id = 48;
  d.image_id = 3;
  d.category_id = 5;
  d.score = 0.9;
  d.bbox = {10.0, 20.0, 30.5, 40.0};
  d.time = 0.25;
  d.segmentation = MaskToRle(MaskFromRows({"01", "11", "00"}));
  return d;
}

TEST(DetectionsTest, ExactBytes) {
  Detection2D bbox_only = MakeDetection();
  bbox_only.segmentation.reset();
  bbox_only.category_id = 1;
  EXPECT_EQ(SerializeDetections({MakeDetection(), bbox_only}),
            "[\n"
            "  {\"bbox\": [10.0, 20.0, 30.5, 40.0], \"category_id\": 5, \"image_id\": 3, "
            "\"scene_id\": 48, "
            "\"score\": 0.9, \"segmentation\": {\"counts\": [1, 1, 1, 2, 1], \"size\": [3, 2]}, "
            "\"time\": 0.25},\n"
            "  {\"bbox\": [10.0, 20.0, 30.5, 40.0], \"category_id\": 1, \"image_id\": 3, "
            "\"scene_id\": 48, "
            "\"score\": 0.9, \"time\": 0.25}\n"
            "]");
}

TEST(DetectionsTest, FileRoundTrip) {
  std::vector<Detection2D> dets = {MakeDetection()};
  Detection2D other = MakeDetection();
  other.image_id = 4;
  other.score = 1.0 / 7.0;
  other.time = 0.5;
  other.bbox = {-3.5, 0.0, 0.0, 12.25};  // x may be negative (amodal), w may be 0
  other.segmentation.reset();
  dets.push_back(other);
  const std::string path = testing_util::MakeTempDir() + "/dets_lmo-test.json";
  WriteDetections(path, dets);
  const std::vector<Detection2D> back = ReadDetections(path);
  ASSERT_EQ(back.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].scene_id, dets[i].scene_id);
    EXPECT_EQ(back[i].image_id, dets[i].image_id);
    EXPECT_EQ(back[i].category_id, dets[i].category_id);
    EXPECT_EQ(back[i].score, dets[i].score);
    EXPECT_EQ(back[i].bbox, dets[i].bbox);
    EXPECT_EQ(back[i].time, dets[i].time);
    ASSERT_EQ(back[i].segmentation.has_value(), dets[i].segmentation.has_value());
  }
  EXPECT_EQ(back[0].segmentation->height, 3);
  EXPECT_EQ(back[0].segmentation->width, 2);
  EXPECT_EQ(back[0].segmentation->counts, dets[0].segmentation->counts);
  EXPECT_EQ(SerializeDetections(back), ReadFileToString(path));
}

// Found by fuzz_detections_json: an image whose detections are partly timed read fine, but the untimed
// one was written back with time -1, which the reader then refused as inconsistent. Unknown times stay
// unwritten.
TEST(DetectionsTest, UntimedDetectionBesideTimedOneRoundTrips) {
  const std::string text =
      "[{\"scene_id\": 1, \"image_id\": 0, \"category_id\": 5, \"score\": 0.9, \"bbox\": [1, 2, 3, 4], \"time\": 0.06},"
      " {\"scene_id\": 1, \"image_id\": 0, \"category_id\": 6, \"score\": 0.8, \"bbox\": [5, 6, 7, 8]}]";
  const std::vector<Detection2D> dets = ParseDetections(text, "mixed.json");
  ASSERT_EQ(dets.size(), 2u);
  EXPECT_EQ(dets[1].time, -1.0);
  const std::string again = SerializeDetections(dets);
  EXPECT_EQ(again.find("\"time\": -1"), std::string::npos) << again;
  const std::vector<Detection2D> back = ParseDetections(again, "again.json");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].time, 0.06);
  EXPECT_EQ(back[1].time, -1.0);
}

TEST(DetectionsTest, ParsesDefaultDetectionStyle) {
  // Integer score, no time, null segmentation, another key order, extra keys ignored.
  const std::vector<Detection2D> d = ParseDetections(
      R"([{"image_id": 7, "scene_id": 2, "category_id": 1, "score": 1, "bbox": [1, 2, 3, 4],
          "segmentation": null, "extra": "ignored"}])",
      "default_detections.json");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].score, 1.0);
  EXPECT_EQ(d[0].time, -1.0);
  EXPECT_FALSE(d[0].segmentation.has_value());
  EXPECT_EQ(d[0].bbox, (std::array<double, 4>{1, 2, 3, 4}));
  EXPECT_TRUE(ParseDetections("[]", "empty.json").empty());
}

}  // namespace
}  // namespace dlppf
