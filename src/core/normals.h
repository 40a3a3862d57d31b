// Surface normal estimation for point clouds.
#ifndef DLPPF_SRC_CORE_NORMALS_H_
#define DLPPF_SRC_CORE_NORMALS_H_

#include <Eigen/Core>
#include <string>

#include "src/core/point_cloud.h"

namespace dlppf {

struct OrganizedNormalOptions {
  int step = 2;                  // neighbour offset in pixels for the central differences
  float max_depth_jump = 20.0f;  // mm; neighbours farther apart in z are across a depth edge
  std::string Check() const;
};

// Normals of an organized cloud from the image grid: n = (p(u+s) - p(u-s)) x (p(v+s) - p(v-s)),
// falling back to one-sided differences at holes and depth edges, oriented towards the camera
// (origin). O(pixels), no search structure. Invalid where no pair of neighbours exists (NaN).
void EstimateNormalsOrganized(PointCloud* cloud, const OrganizedNormalOptions& options = {});

struct KnnNormalOptions {
  int k = 0;              // k nearest neighbours (used if > 0) ...
  double radius = 5.0;    // ... else all neighbours within this radius (mm)
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();  // normals are flipped to face it
  std::string Check() const;
};

// Normals by PCA of the neighbourhood (PCL's NormalEstimation with a kd-tree), for unorganized clouds.
void EstimateNormalsKnn(PointCloud* cloud, const KnnNormalOptions& options = {});

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_NORMALS_H_
