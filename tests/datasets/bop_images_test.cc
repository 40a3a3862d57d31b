#include "datasets/bop_images.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "src/core/error.h"
#include "src/core/file_io.h"
#include "tests/core/test_util.h"

namespace dlppf {
namespace {

class BopImagesTest : public ::testing::Test {
 protected:
  std::string dir_ = testing_util::MakeTempDir();
};

TEST_F(BopImagesTest, DepthPngScaleOneIsExactForIntegers) {
  DepthImage depth(7, 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x) depth.at(x, y) = static_cast<float>(x * 1000 + y * 37);
  depth.at(6, 4) = 65535.0f;  // the largest value that fits
  depth.at(0, 0) = 0.0f;      // no measurement
  const std::string path = dir_ + "/depth/000001.png";
  WriteDepthPng(path, depth, 1.0);
  const DepthImage back = ReadDepthPng(path, 1.0);
  ASSERT_EQ(back.width, 7);
  ASSERT_EQ(back.height, 5);
  EXPECT_EQ(back.data, depth.data);
}

TEST_F(BopImagesTest, DepthPngScaleTenthStoresTenthsOfMillimetres) {
  DepthImage depth(4, 3);
  const float values[12] = {0.0f,    0.1f,   123.4f, 999.9f, 1000.0f, 1234.5f,
                            6553.5f, 42.04f, 42.06f, 500.0f, 1.0f,    2.0f};
  for (int i = 0; i < 12; ++i) depth.data[i] = values[i];
  const std::string path = dir_ + "/d01.png";
  WriteDepthPng(path, depth, 0.1);
  // Raw 16-bit values are round(mm / 0.1).
  const DepthImage raw = ReadDepthPng(path, 1.0);
  EXPECT_EQ(raw.data[2], 1234.0f);
  EXPECT_EQ(raw.data[6], 65535.0f);
  EXPECT_EQ(raw.data[7], 420.0f);  // 42.04 rounds down ...
  EXPECT_EQ(raw.data[8], 421.0f);  // ... 42.06 up
  const DepthImage back = ReadDepthPng(path, 0.1);
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(back.data[i], values[i], 0.05f + 1e-4f) << i;
  EXPECT_EQ(back.data[0], 0.0f);
}

TEST_F(BopImagesTest, DepthPngRejectsValuesThatDoNotFit) {
  DepthImage depth(2, 2, 1, 100.0f);
  depth.at(1, 0) = 6553.6f;  // 65536 at scale 0.1
  EXPECT_THROW(WriteDepthPng(dir_ + "/big.png", depth, 0.1), Error);
  EXPECT_NO_THROW(WriteDepthPng(dir_ + "/big.png", depth, 1.0));
  depth.at(1, 0) = -1.0f;
  EXPECT_THROW(WriteDepthPng(dir_ + "/neg.png", depth, 1.0), Error);
  depth.at(1, 0) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(WriteDepthPng(dir_ + "/nan.png", depth, 1.0), Error);
  EXPECT_FALSE(FileExists(dir_ + "/neg.png"));
  EXPECT_THROW(WriteDepthPng(dir_ + "/s.png", DepthImage(2, 2), 0.0), Error);
  EXPECT_THROW(WriteDepthPng(dir_ + "/e.png", DepthImage(), 1.0), Error);
  EXPECT_THROW(ReadDepthPng(dir_ + "/big.png", -1.0), Error);
}

TEST_F(BopImagesTest, DepthExrRoundTripIsBitExact) {
  DepthImage depth(9, 4);
  for (size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = 300.0f + 0.123456f * i * i;
  depth.data[3] = 0.0f;
  const std::string path = dir_ + "/depth/000002.exr";
  WriteDepthExr(path, depth);
  const DepthImage back = ReadDepthExr(path);
  ASSERT_EQ(back.width, 9);
  ASSERT_EQ(back.height, 4);
  EXPECT_EQ(back.data, depth.data);
}

TEST_F(BopImagesTest, DepthExrInvalidValuesReadAsNoDepth) {
  DepthImage depth(3, 1, 1, 10.0f);
  depth.data[0] = std::numeric_limits<float>::quiet_NaN();
  depth.data[1] = -5.0f;
  const std::string path = dir_ + "/invalid.exr";
  WriteDepthExr(path, depth);
  const DepthImage back = ReadDepthExr(path);
  EXPECT_EQ(back.data, (std::vector<float>{0.0f, 0.0f, 10.0f}));
}

TEST_F(BopImagesTest, MaskRoundTripIsBinary) {
  MaskImage mask(6, 3);
  mask.at(0, 0) = 1;
  mask.at(5, 2) = 255;
  mask.at(2, 1) = 77;
  const std::string path = dir_ + "/mask_visib/000000_000001.png";
  WriteMask(path, mask);
  const MaskImage back = ReadMask(path);
  ASSERT_EQ(back.width, 6);
  ASSERT_EQ(back.height, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 6; ++x) EXPECT_EQ(back.at(x, y), mask.at(x, y) ? 255 : 0) << x << "," << y;
  // The file itself holds 0/255 (calc_gt_masks.py): a greyscale read gives the same values.
  const RgbImage grey = ReadRgb(path);
  EXPECT_EQ(grey.channels, 3);
  EXPECT_EQ(grey.at(2, 1, 0), 255);
  EXPECT_EQ(grey.at(2, 1, 2), 255);
  EXPECT_EQ(grey.at(1, 1, 1), 0);
}

TEST_F(BopImagesTest, RgbPngIsLosslessAndKeepsChannelOrder) {
  RgbImage rgb(5, 4, 3);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 5; ++x) {
      rgb.at(x, y, 0) = static_cast<uint8_t>(x * 50);
      rgb.at(x, y, 1) = static_cast<uint8_t>(y * 60);
      rgb.at(x, y, 2) = static_cast<uint8_t>(255 - x * y);
    }
  rgb.at(0, 0, 0) = 255;  // pure red at the origin
  rgb.at(0, 0, 1) = 0;
  rgb.at(0, 0, 2) = 0;
  const std::string path = dir_ + "/rgb/000000.png";
  WriteRgb(path, rgb);
  const RgbImage back = ReadRgb(path);
  ASSERT_EQ(back.width, 5);
  ASSERT_EQ(back.height, 4);
  ASSERT_EQ(back.channels, 3);
  EXPECT_EQ(back.data, rgb.data);
}

TEST_F(BopImagesTest, RgbJpegIsCloseAndDepthPngIsNotRgb) {
  RgbImage rgb(32, 32, 3);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      rgb.at(x, y, 0) = static_cast<uint8_t>(4 * x);
      rgb.at(x, y, 1) = static_cast<uint8_t>(4 * y);
      rgb.at(x, y, 2) = 128;
    }
  const std::string path = dir_ + "/rgb/000001.jpg";
  WriteRgb(path, rgb);
  const RgbImage back = ReadRgb(path);
  ASSERT_EQ(back.data.size(), rgb.data.size());
  double err = 0.0;
  for (size_t i = 0; i < rgb.data.size(); ++i)
    err += std::abs(int(back.data[i]) - int(rgb.data[i]));
  EXPECT_LT(err / rgb.data.size(), 3.0);  // quality 95 on a smooth gradient
  EXPECT_THROW(WriteRgb(dir_ + "/x.bmp", rgb), Error);
  EXPECT_THROW(WriteRgb(dir_ + "/x.png", RgbImage(2, 2, 1)), Error);
  // A colour image is not a depth image.
  EXPECT_THROW(ReadDepthPng(dir_ + "/rgb/000001.jpg", 1.0), Error);
  EXPECT_THROW(ReadMask(dir_ + "/rgb/000001.jpg"), Error);
}

}  // namespace
}  // namespace dlppf
