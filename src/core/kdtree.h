// A 3D kd-tree over a fixed point set (nanoflann behind a small interface, so its header stays out of
// every other translation unit).
#ifndef DLPPF_SRC_CORE_KDTREE_H_
#define DLPPF_SRC_CORE_KDTREE_H_

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace dlppf {

struct Neighbour {
  int index = -1;
  float squared_distance = 0.0f;
};

class KdTree3 {
 public:
  // Builds the tree over a copy of `points` (non-finite points are never returned).
  explicit KdTree3(std::vector<Eigen::Vector3f> points);
  ~KdTree3();
  KdTree3(const KdTree3&) = delete;
  KdTree3& operator=(const KdTree3&) = delete;

  size_t size() const;
  // Nearest point to `query`; index -1 if the tree is empty.
  Neighbour Nearest(const Eigen::Vector3f& query) const;
  // Nearest point within `max_distance` (mm); index -1 if there is none. Much faster than Nearest when
  // most queries have no close point (the bound prunes the search), e.g. ICP with an inlier distance.
  Neighbour NearestWithin(const Eigen::Vector3f& query, float max_distance) const;
  // The k nearest points, closest first.
  std::vector<Neighbour> Knn(const Eigen::Vector3f& query, int k) const;
  // All points within `radius` (mm), closest first (or in no particular order if !sorted).
  std::vector<Neighbour> Radius(const Eigen::Vector3f& query, float radius, bool sorted = true) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_KDTREE_H_
