// ChArUco boards through OpenCV's aruco module (opencv_contrib 4.6).
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgproc.hpp>

#include "calibration/calibration.h"
#include "src/core/error.h"

namespace dlppf {

namespace {
cv::Ptr<cv::aruco::CharucoBoard> MakeBoard(const CharucoBoardSpec& b) {
  const std::string problem = b.Check();
  if (!problem.empty()) ThrowError("", "CharucoBoardSpec", problem);
  return cv::aruco::CharucoBoard::create(b.squares_x, b.squares_y, static_cast<float>(b.square_mm),
                                         static_cast<float>(b.marker_mm),
                                         cv::aruco::getPredefinedDictionary(b.dictionary));
}
}  // namespace

std::string CharucoBoardSpec::Check() const {
  if (squares_x < 3 || squares_y < 3) return "a ChArUco board needs at least 3 x 3 squares";
  if (!(square_mm > 0) || !(marker_mm > 0) || marker_mm >= square_mm) return "need 0 < marker_mm < square_mm";
  if (dictionary < 0 || dictionary > 16) return "dictionary must be one of OpenCV's predefined aruco dictionaries (0-16)";
  return "";
}

Eigen::Vector3d CharucoBoardSpec::Corner(int id) const {
  const int x = id % (squares_x - 1), y = id / (squares_x - 1);
  return Eigen::Vector3d((x + 1) * square_mm, (y + 1) * square_mm, 0.0);
}

std::vector<uint8_t> DrawCharucoBoard(const CharucoBoardSpec& spec, double px_per_mm, int* width, int* height) {
  const auto board = MakeBoard(spec);
  const int margin = static_cast<int>(std::lround(spec.square_mm * px_per_mm));
  *width = static_cast<int>(std::lround(spec.squares_x * spec.square_mm * px_per_mm)) + 2 * margin;
  *height = static_cast<int>(std::lround(spec.squares_y * spec.square_mm * px_per_mm)) + 2 * margin;
  cv::Mat img;
  board->draw(cv::Size(*width, *height), img, margin, 1);
  return std::vector<uint8_t>(img.data, img.data + static_cast<size_t>(img.total()));
}

ChessboardCorners DetectCharucoCorners(const CharucoBoardSpec& spec, const std::vector<uint8_t>& gray, int width,
                                       int height, const PinholeIntrinsics& K) {
  if (gray.size() != static_cast<size_t>(width) * height) ThrowError("", "DetectCharucoCorners", "image size mismatch");
  const auto board = MakeBoard(spec);
  const cv::Mat img(height, width, CV_8UC1, const_cast<uint8_t*>(gray.data()));
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  cv::aruco::detectMarkers(img, board->dictionary, marker_corners, marker_ids, params);
  ChessboardCorners out;
  if (marker_ids.empty()) return out;
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  if (K.fx > 0) {
    const cv::Mat cam = (cv::Mat_<double>(3, 3) << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1);
    cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, img, board, corners, ids, cam, cv::noArray(), 2);
  } else {  // no intrinsics: local homographies
    cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, img, board, corners, ids, cv::noArray(), cv::noArray(), 2);
  }
  // interpolateCornersCharuco (4.6) returns corners half a pixel off towards +x, +y on sharp images
  // (measured on OpenCV's own drawing: 479.99 for a corner at 479.5); one more cornerSubPix pass on
  // the image, from its corners, removes the bias (cornerSubPix alone is unbiased).
  if (!corners.empty()) {
    cv::cornerSubPix(img, corners, cv::Size(3, 3), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  }
  for (size_t i = 0; i < ids.size(); ++i) {
    out.ids.push_back(ids[i]);
    out.pixels.emplace_back(corners[i].x, corners[i].y);
  }
  return out;
}

}  // namespace dlppf
