// RemoveLargestPlanes on PCL's sample consensus, in its own translation unit (PCL headers compile
// once).
#include "src/core/planes.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <cmath>

#include "src/core/error.h"

namespace dlppf {

std::string PlaneRemovalOptions::Check() const {
  if (max_planes < 0 || max_planes > 16) return "max_planes must be in [0, 16]";
  if (!(min_fraction > 0.0 && min_fraction <= 1.0)) return "min_fraction must be in (0, 1]";
  if (!(distance_mm > 0.0)) return "distance_mm must be positive";
  if (!(normal_deg > 0.0 && normal_deg <= 90.0)) return "normal_deg must be in (0, 90]";
  if (max_iterations < 1) return "max_iterations must be >= 1";
  return "";
}

PlaneRemovalResult RemoveLargestPlanes(const PointCloud& cloud, const PlaneRemovalOptions& opt) {
  const std::string problem = opt.Check();
  if (!problem.empty()) ThrowError("", "PlaneRemovalOptions", problem);
  const bool normals = cloud.HasNormals();
  std::vector<size_t> alive;  // indices into cloud of the points not removed yet
  for (size_t i = 0; i < cloud.points.size(); ++i)
    if (cloud.points[i].allFinite()) alive.push_back(i);
  const size_t input = alive.size();
  PlaneRemovalResult result;
  const double cos_normal = std::cos(opt.normal_deg * M_PI / 180.0);
  for (int k = 0; k < opt.max_planes && alive.size() >= 3; ++k) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
    pc->reserve(alive.size());
    for (size_t i : alive)
      pc->push_back(pcl::PointXYZ(cloud.points[i].x(), cloud.points[i].y(), cloud.points[i].z()));
    // random = false: PCL seeds its RANSAC with a fixed value, so the same view gives the same
    // planes.
    pcl::SACSegmentation<pcl::PointXYZ> seg(/*random=*/false);
    seg.setOptimizeCoefficients(true);
    seg.setModelType(pcl::SACMODEL_PLANE);
    seg.setMethodType(pcl::SAC_RANSAC);
    seg.setDistanceThreshold(opt.distance_mm);
    seg.setMaxIterations(opt.max_iterations);
    seg.setInputCloud(pc);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    seg.segment(inliers, coefficients);
    if (coefficients.values.size() != 4 || inliers.indices.size() < opt.min_fraction * input) break;
    Eigen::Vector4f plane(coefficients.values[0], coefficients.values[1], coefficients.values[2],
                          coefficients.values[3]);
    plane /= plane.head<3>().norm();
    if (plane[3] < 0)
      plane = -plane;  // n.p + d = 0 with d > 0: n points towards the camera at the origin
    std::vector<char> removed(alive.size(), 0);
    size_t count = 0;
    for (int j : inliers.indices) {
      const size_t i = alive[j];
      const Eigen::Vector3f& p = cloud.points[i];
      if (std::abs(plane.head<3>().dot(p) + plane[3]) > opt.distance_mm) continue;
      if (normals && cloud.normals[i].allFinite() &&
          std::abs(cloud.normals[i].dot(plane.head<3>())) < cos_normal)
        continue;
      removed[j] = 1;
      ++count;
    }
    std::vector<size_t> next;
    next.reserve(alive.size() - count);
    for (size_t j = 0; j < alive.size(); ++j)
      if (!removed[j]) next.push_back(alive[j]);
    alive = std::move(next);
    result.planes.push_back(plane);
    result.plane_points.push_back(count);
  }
  result.kept.points.reserve(alive.size());
  for (size_t i : alive) {
    result.kept.points.push_back(cloud.points[i]);
    if (normals) result.kept.normals.push_back(cloud.normals[i]);
    if (cloud.colors.size() == cloud.points.size()) result.kept.colors.push_back(cloud.colors[i]);
  }
  return result;
}

}  // namespace dlppf
