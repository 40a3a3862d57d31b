// Support-plane removal for whole-scene pose estimation: the largest planes of a view (the table,
// the turntable's disc) are found by RANSAC (Fischler and Bolles 1981, PCL's SACSegmentation) and
// their points dropped, as a whole-scene PPF baseline may do before matching (the object stands on
// them, and a plane's pairs vote for every flat face of the model).
#ifndef DLPPF_SRC_CORE_PLANES_H_
#define DLPPF_SRC_CORE_PLANES_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "src/core/point_cloud.h"

namespace dlppf {

struct PlaneRemovalOptions {
  int max_planes = 2;  // removed at most, largest first
  // A plane is removed only when it holds this fraction of the input points.
  double min_fraction = 0.1;
  // RANSAC inlier band: about three times the D435's delivered depth noise at 1 m (2.2 mm decimated).
  double distance_mm = 6.0;
  // An inlier is removed only when its normal is within this of the plane's (points of an object's
  // sides just above the plane stay); points without a normal go by distance alone.
  double normal_deg = 30.0;
  int max_iterations = 200;  // RANSAC iterations per plane (a plane of >= 10 % needs ~ 50)
  std::string Check() const;
};

struct PlaneRemovalResult {
  PointCloud kept;  // the input without the removed planes' points (unorganized)
  std::vector<Eigen::Vector4f> planes;  // n.x, n.y, n.z, d with n.p + d = 0, n towards the camera
  std::vector<size_t> plane_points;     // points removed per plane
};

// cloud_cam: camera frame, normals optional. Deterministic (PCL's RANSAC with its fixed seed).
PlaneRemovalResult RemoveLargestPlanes(const PointCloud& cloud_cam,
                                       const PlaneRemovalOptions& options = {});

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_PLANES_H_
