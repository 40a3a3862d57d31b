#include "datasets/bop_images.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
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

// A baseline TIFF (little-endian, one uncompressed strip, one grey sample per pixel) of 16-bit
// unsigned or 32-bit float values, as ITODD's depth images and BlenderProc's float depth are written;
// bytes by hand, so the test does not rely on the reader's own library to make its input.
std::string GreyTiff(int w, int h, bool float32, const std::vector<float>& values) {
  std::string b = "II";
  auto u16 = [&](uint32_t v) { b += static_cast<char>(v & 0xff), b += static_cast<char>((v >> 8) & 0xff); };
  auto u32 = [&](uint32_t v) { u16(v & 0xffff), u16(v >> 16); };
  const uint32_t bytes_per = float32 ? 4 : 2, data_size = static_cast<uint32_t>(w * h) * bytes_per;
  const uint32_t n_tags = 9, ifd = 8 + data_size;
  u16(42), u32(ifd);
  for (float v : values) {
    if (float32) {
      uint32_t bits;
      std::memcpy(&bits, &v, 4);
      u32(bits);
    } else {
      u16(static_cast<uint32_t>(v));
    }
  }
  u16(n_tags);
  auto tag = [&](uint32_t id, uint32_t type, uint32_t value) {
    u16(id), u16(type), u32(1);
    if (type == 3) u16(value), u16(0);
    else u32(value);
  };
  tag(256, 4, w);                    // ImageWidth
  tag(257, 4, h);                    // ImageLength
  tag(258, 3, bytes_per * 8);        // BitsPerSample
  tag(259, 3, 1);                    // Compression: none
  tag(262, 3, 1);                    // Photometric: black is zero
  tag(273, 4, 8);                    // StripOffsets
  tag(278, 4, h);                    // RowsPerStrip
  tag(279, 4, data_size);            // StripByteCounts
  tag(339, 3, float32 ? 3 : 1);      // SampleFormat: IEEE float or unsigned
  u32(0);                            // no next IFD
  return b;
}

TEST_F(BopImagesTest, DepthInEveryBopFormatIsScaledByDepthScale) {
  // bop_toolkit: inout.load_depth (any format) times the scene camera's depth_scale.
  const std::vector<float> raw = {0, 1000, 1234, 65535, 7, 300};
  WriteFileAtomic(dir_ + "/d16.tif", GreyTiff(3, 2, false, raw));
  const DepthImage t16 = ReadDepth(dir_ + "/d16.tif", 0.1);
  ASSERT_EQ(t16.width, 3);
  ASSERT_EQ(t16.height, 2);
  for (size_t i = 0; i < raw.size(); ++i) EXPECT_FLOAT_EQ(t16.data[i], static_cast<float>(raw[i] * 0.1)) << i;
  const std::vector<float> mm = {0.0f, 812.25f, -3.0f, std::numeric_limits<float>::quiet_NaN(), 1500.5f, 99.0f};
  WriteFileAtomic(dir_ + "/f32.tiff", GreyTiff(2, 3, true, mm));
  const DepthImage t32 = ReadDepth(dir_ + "/f32.tiff", 1.0);
  ASSERT_EQ(t32.width, 2);
  EXPECT_EQ(t32.data, (std::vector<float>{0.0f, 812.25f, 0.0f, 0.0f, 1500.5f, 99.0f}));  // invalid -> 0
  DepthImage depth(4, 2, 1, 640.0f);
  depth.at(1, 1) = 0.0f;
  WriteDepthExr(dir_ + "/d.exr", depth);
  EXPECT_EQ(ReadDepth(dir_ + "/d.exr", 1.0).data, depth.data);
  EXPECT_FLOAT_EQ(ReadDepth(dir_ + "/d.exr", 0.5).data[0], 320.0f);
  WriteDepthPng(dir_ + "/d.png", depth, 0.1);
  EXPECT_EQ(ReadDepth(dir_ + "/d.png", 0.1).data, ReadDepthPng(dir_ + "/d.png", 0.1).data);
  // Other extensions and broken files: one clear error.
  WriteFileAtomic(dir_ + "/d.bmp", "BM");
  EXPECT_THROW(ReadDepth(dir_ + "/d.bmp", 1.0), Error);
  WriteFileAtomic(dir_ + "/broken.tif", GreyTiff(3, 2, false, raw).substr(0, 20));
  EXPECT_THROW(ReadDepth(dir_ + "/broken.tif", 1.0), Error);
  EXPECT_THROW(ReadDepth(dir_ + "/d16.tif", 0.0), Error);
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
