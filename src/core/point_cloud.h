// Point clouds as parallel arrays (Open3D style) and the depth image <-> point cloud conversions.
#ifndef DLPPF_SRC_CORE_POINT_CLOUD_H_
#define DLPPF_SRC_CORE_POINT_CLOUD_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "src/core/camera.h"
#include "src/core/image.h"
#include "src/core/pose.h"

namespace dlppf {

struct PointCloud {
  std::vector<Eigen::Vector3f> points;   // mm
  std::vector<Eigen::Vector3f> normals;  // unit, or empty; NaN where unknown
  std::vector<std::array<uint8_t, 3>> colors;  // RGB, or empty
  // Organized clouds keep the image grid: points.size() == width * height and invalid pixels hold NaN.
  int width = 0;
  int height = 0;

  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool IsOrganized() const {
    return width > 0 && height > 0 && points.size() == static_cast<size_t>(width) * height;
  }
  bool HasNormals() const { return !normals.empty() && normals.size() == points.size(); }
};

// Back-projects every pixel with depth > 0: p = ((u - cx) Z / fx, (v - cy) Z / fy, Z), in the camera
// frame. organized = true keeps the grid (NaN for invalid pixels), false keeps only valid points.
PointCloud DepthToPointCloud(const DepthImage& depth_mm, const PinholeIntrinsics& K,
                             bool organized = false);

// Projects the points (camera frame, mm) into a depth image with a z-buffer (nearest point per pixel,
// rounded to the nearest pixel centre); points behind the camera or non-finite are skipped.
DepthImage PointCloudToDepth(const PointCloud& cloud_cam, const PinholeIntrinsics& K);

// Applies T_a_b to a cloud given in frame b (points and normals); returns it in frame a.
PointCloud TransformPointCloud(const PointCloud& cloud_b, const Pose& T_a_b);

// Drops non-finite points (an organized cloud becomes unorganized).
PointCloud RemoveInvalidPoints(const PointCloud& cloud);

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_POINT_CLOUD_H_
