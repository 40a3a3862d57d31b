// PCL-backed part of normals.h, in its own translation unit so PCL headers compile once.
#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <limits>

#include "src/core/error.h"
#include "src/core/normals.h"

namespace dlppf {

void EstimateNormalsKnn(PointCloud* cloud, const KnnNormalOptions& opt) {
  const std::string err = opt.Check();
  if (!err.empty()) ThrowError("", "KnnNormalOptions", err);
  pcl::PointCloud<pcl::PointXYZ>::Ptr in(new pcl::PointCloud<pcl::PointXYZ>);
  in->reserve(cloud->points.size());
  std::vector<int> ids;
  for (size_t i = 0; i < cloud->points.size(); ++i) {
    const Eigen::Vector3f& p = cloud->points[i];
    if (!p.allFinite()) continue;
    in->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    ids.push_back(static_cast<int>(i));
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cloud->normals.assign(cloud->points.size(), Eigen::Vector3f(nan, nan, nan));
  if (in->empty()) return;
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(in);
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  ne.setSearchMethod(tree);
  if (opt.k > 0) ne.setKSearch(opt.k);
  else ne.setRadiusSearch(opt.radius);
  ne.setViewPoint(opt.viewpoint.x(), opt.viewpoint.y(), opt.viewpoint.z());
  pcl::PointCloud<pcl::Normal> out;
  ne.compute(out);
  for (size_t i = 0; i < out.size(); ++i) {
    const pcl::Normal& n = out[i];
    if (std::isfinite(n.normal_x)) cloud->normals[ids[i]] = Eigen::Vector3f(n.normal_x, n.normal_y, n.normal_z);
  }
}

}  // namespace dlppf
