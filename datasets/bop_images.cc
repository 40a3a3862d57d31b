#include "datasets/bop_images.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <Imath/ImathBox.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace {

cv::Mat Decode(const std::string& path, int flags) {
  const std::string bytes = ReadFileToString(path);
  if (bytes.empty()) ThrowError(path, "", "empty image file");
  cv::Mat m;
  try {
    m = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())), flags);
  } catch (const cv::Exception& e) {
    ThrowError(path, "", std::string("cannot decode image: ") + e.what());
  }
  if (m.empty()) ThrowError(path, "", "cannot decode image (corrupt or unsupported format)");
  return m;
}

// The file's extension in lower case, with its dot ("" without one).
std::string LowerExtension(const std::string& path) {
  std::string ext = path.substr(path.find_last_of('.') == std::string::npos ? path.size() : path.find_last_of('.'));
  for (char& c : ext) c = static_cast<char>(std::tolower(c));
  return ext;
}

void Encode(const std::string& path, const cv::Mat& m, const std::vector<int>& params = {}) {
  const std::string ext = LowerExtension(path);
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg" && ext != ".tif" && ext != ".tiff") {
    ThrowError(path, "", "unsupported image extension '" + ext + "', expected .png or .jpg");
  }
  std::vector<uchar> buf;
  bool ok = false;
  try {
    ok = cv::imencode(ext, m, buf, params);
  } catch (const cv::Exception& e) {
    ThrowError(path, "", std::string("cannot encode image: ") + e.what());
  }
  if (!ok) ThrowError(path, "", "cannot encode image");
  WriteFileAtomic(path, std::string(buf.begin(), buf.end()));
}

}  // namespace

DepthImage ReadDepthPng(const std::string& path, double depth_scale) {
  Require(depth_scale > 0 && std::isfinite(depth_scale), path, "depth_scale", "expected a positive number");
  const cv::Mat m = Decode(path, cv::IMREAD_UNCHANGED);
  if (m.channels() != 1 || (m.depth() != CV_16U && m.depth() != CV_8U)) {
    ThrowError(path, "", "expected a single-channel 16-bit depth PNG");
  }
  cv::Mat m16;
  m.convertTo(m16, CV_16U);
  DepthImage d(m16.cols, m16.rows);
  for (int y = 0; y < m16.rows; ++y) {
    const uint16_t* row = m16.ptr<uint16_t>(y);
    for (int x = 0; x < m16.cols; ++x) d.at(x, y) = static_cast<float>(row[x] * depth_scale);
  }
  return d;
}

void WriteDepthPng(const std::string& path, const DepthImage& depth, double depth_scale) {
  Require(depth_scale > 0 && std::isfinite(depth_scale), path, "depth_scale", "expected a positive number");
  Require(depth.channels == 1 && !depth.empty(), path, "", "expected a non-empty single-channel depth image");
  cv::Mat m(depth.height, depth.width, CV_16U);
  for (int y = 0; y < depth.height; ++y) {
    uint16_t* row = m.ptr<uint16_t>(y);
    for (int x = 0; x < depth.width; ++x) {
      const double v = std::round(depth.at(x, y) / depth_scale);
      if (!(v >= 0.0)) ThrowError(path, "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")", "negative or NaN depth");
      if (v > 65535.0) {
        ThrowError(path, "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")",
                   "depth " + std::to_string(depth.at(x, y)) + " mm does not fit 16 bits at depth_scale " +
                       std::to_string(depth_scale) + " (use a larger depth_scale)");
      }
      row[x] = static_cast<uint16_t>(v);
    }
  }
  Encode(path, m);
}

DepthImage ReadDepthExr(const std::string& path) {
  ReadFileToString(path);  // clear errors for missing files and directories
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    if (w <= 0 || h <= 0 || static_cast<long long>(w) * h > (1LL << 28)) ThrowError(path, "", "invalid data window");
    const char* channel = nullptr;
    for (const char* c : {"Z", "Y", "R"}) {
      if (file.header().channels().findChannel(c)) {
        channel = c;
        break;
      }
    }
    if (channel == nullptr) ThrowError(path, "", "no Z, Y or R channel");
    DepthImage d(w, h);
    Imf::FrameBuffer fb;
    fb.insert(channel, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(d.data.data() - dw.min.x - dw.min.y * w),
                                  sizeof(float), sizeof(float) * w));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    for (float& v : d.data) {
      if (!std::isfinite(v) || v < 0) v = 0.0f;  // invalid measurements read as "no depth"
    }
    return d;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    ThrowError(path, "", std::string("cannot read OpenEXR depth: ") + e.what());
  }
}

void WriteDepthExr(const std::string& path, const DepthImage& depth) {
  Require(depth.channels == 1 && !depth.empty(), path, "", "expected a non-empty single-channel depth image");
  WriteFileAtomicWith(path, [&](const std::string& tmp) {
    try {
      Imf::Header header(depth.width, depth.height);
      header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
      Imf::OutputFile file(tmp.c_str(), header);
      Imf::FrameBuffer fb;
      fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(depth.data.data())),
                                sizeof(float), sizeof(float) * depth.width));
      file.setFrameBuffer(fb);
      file.writePixels(depth.height);
    } catch (const std::exception& e) {
      ThrowError(path, "", std::string("cannot write OpenEXR depth: ") + e.what());
    }
  });
}

DepthImage ReadDepth(const std::string& path, double depth_scale) {
  Require(depth_scale > 0 && std::isfinite(depth_scale), path, "depth_scale", "expected a positive number");
  const std::string ext = LowerExtension(path);
  if (ext == ".png") return ReadDepthPng(path, depth_scale);
  DepthImage d;
  if (ext == ".exr") {
    d = ReadDepthExr(path);
  } else if (ext == ".tif" || ext == ".tiff") {
    const cv::Mat m = Decode(path, cv::IMREAD_UNCHANGED);
    if (m.channels() != 1 || (m.depth() != CV_16U && m.depth() != CV_8U && m.depth() != CV_32F)) {
      ThrowError(path, "", "expected a single-channel 16-bit or 32-bit float depth TIFF");
    }
    cv::Mat f;
    m.convertTo(f, CV_32F);
    d = DepthImage(f.cols, f.rows);
    for (int y = 0; y < f.rows; ++y) {
      const float* row = f.ptr<float>(y);
      for (int x = 0; x < f.cols; ++x) d.at(x, y) = row[x];
    }
  } else {
    ThrowError(path, "", "unsupported depth extension '" + ext + "', expected .png, .tif, .tiff or .exr");
  }
  for (float& v : d.data) v = (std::isfinite(v) && v > 0) ? static_cast<float>(v * depth_scale) : 0.0f;
  return d;
}

MaskImage ReadMask(const std::string& path) {
  const cv::Mat m = Decode(path, cv::IMREAD_UNCHANGED);
  if (m.channels() != 1) ThrowError(path, "", "expected a single-channel mask");
  MaskImage mask(m.cols, m.rows);
  cv::Mat m8;
  m.convertTo(m8, CV_8U);
  cv::Mat nz = m != 0;
  for (int y = 0; y < m.rows; ++y) {
    const uchar* row = nz.ptr<uchar>(y);
    for (int x = 0; x < m.cols; ++x) mask.at(x, y) = row[x] ? 255 : 0;
  }
  return mask;
}

void WriteMask(const std::string& path, const MaskImage& mask) {
  Require(mask.channels == 1 && !mask.empty(), path, "", "expected a non-empty single-channel mask");
  cv::Mat m(mask.height, mask.width, CV_8U);
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x) m.at<uchar>(y, x) = mask.at(x, y) ? 255 : 0;
  Encode(path, m);
}

RgbImage ReadRgb(const std::string& path) {
  cv::Mat m = Decode(path, cv::IMREAD_COLOR);
  cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
  RgbImage rgb(m.cols, m.rows, 3);
  for (int y = 0; y < m.rows; ++y) std::memcpy(&rgb.at(0, y), m.ptr<uchar>(y), static_cast<size_t>(m.cols) * 3);
  return rgb;
}

void WriteRgb(const std::string& path, const RgbImage& rgb) {
  Require(rgb.channels == 3 && !rgb.empty(), path, "", "expected a non-empty 3-channel RGB image");
  cv::Mat m(rgb.height, rgb.width, CV_8UC3);
  for (int y = 0; y < rgb.height; ++y) std::memcpy(m.ptr<uchar>(y), &rgb.at(0, y), static_cast<size_t>(rgb.width) * 3);
  cv::cvtColor(m, m, cv::COLOR_RGB2BGR);
  Encode(path, m, {cv::IMWRITE_JPEG_QUALITY, 95});
}

}  // namespace dlppf
