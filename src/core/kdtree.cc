#include "src/core/kdtree.h"

#include <cmath>
#include <limits>
#include <nanoflann.hpp>

namespace dlppf {

struct KdTree3::Impl {
  // nanoflann dataset adaptor over the finite points; `ids` maps back to the caller's indices.
  struct Adaptor {
    const std::vector<Eigen::Vector3f>* pts;
    size_t kdtree_get_point_count() const { return pts->size(); }
    float kdtree_get_pt(size_t i, size_t dim) const { return (*pts)[i][static_cast<int>(dim)]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const { return false; }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>,
                                                   Adaptor, 3, size_t>;
  std::vector<Eigen::Vector3f> pts;
  std::vector<int> ids;
  Adaptor adaptor{&pts};
  std::unique_ptr<Tree> tree;
};

KdTree3::KdTree3(std::vector<Eigen::Vector3f> points) : impl_(std::make_unique<Impl>()) {
  impl_->pts.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    impl_->pts.push_back(points[i]);
    impl_->ids.push_back(static_cast<int>(i));
  }
  impl_->tree = std::make_unique<Impl::Tree>(3, impl_->adaptor,
                                             nanoflann::KDTreeSingleIndexAdaptorParams(10));
  impl_->tree->buildIndex();
}

KdTree3::~KdTree3() = default;

size_t KdTree3::size() const { return impl_->pts.size(); }

namespace {
// nanoflann result set for the one nearest point within a bound: the bound prunes the search from
// the start (queries without a close point end after a few nodes), and nothing is allocated.
class NearestWithinResultSet {
 public:
  explicit NearestWithinResultSet(float bound_squared) : worst_(bound_squared) {}
  void init() {}
  size_t size() const { return found_ ? 1 : 0; }
  bool full() const { return true; }
  bool addPoint(float d2, size_t index) {
    if (d2 < worst_) {
      worst_ = d2;
      index_ = index;
      found_ = true;
    }
    return true;
  }
  float worstDist() const { return worst_; }
  bool found() const { return found_; }
  size_t index() const { return index_; }

 private:
  float worst_;
  size_t index_ = 0;
  bool found_ = false;
};
}  // namespace

Neighbour KdTree3::Nearest(const Eigen::Vector3f& query) const {
  return NearestWithin(query, std::numeric_limits<float>::infinity());
}

Neighbour KdTree3::NearestWithin(const Eigen::Vector3f& query, float max_distance) const {
  if (impl_->pts.empty()) return Neighbour{};
  const float bound = std::isfinite(max_distance) ? max_distance * max_distance : std::numeric_limits<float>::max();
  NearestWithinResultSet rs(bound);
  impl_->tree->findNeighbors(rs, query.data(), nanoflann::SearchParams());
  if (!rs.found()) return Neighbour{};
  return {impl_->ids[rs.index()], rs.worstDist()};
}

std::vector<Neighbour> KdTree3::Knn(const Eigen::Vector3f& query, int k) const {
  std::vector<Neighbour> out;
  if (impl_->pts.empty() || k <= 0) return out;
  const size_t n = std::min(static_cast<size_t>(k), impl_->pts.size());
  std::vector<size_t> idx(n);
  std::vector<float> d2(n);
  nanoflann::KNNResultSet<float, size_t> rs(n);
  rs.init(idx.data(), d2.data());
  impl_->tree->findNeighbors(rs, query.data(), nanoflann::SearchParams());
  const size_t found = rs.size();
  out.reserve(found);
  for (size_t i = 0; i < found; ++i) out.push_back({impl_->ids[idx[i]], d2[i]});
  return out;
}

std::vector<Neighbour> KdTree3::Radius(const Eigen::Vector3f& query, float radius, bool sorted) const {
  std::vector<Neighbour> out;
  if (impl_->pts.empty()) return out;
  std::vector<std::pair<size_t, float>> matches;
  nanoflann::SearchParams params;
  params.sorted = sorted;
  impl_->tree->radiusSearch(query.data(), radius * radius, matches, params);
  out.reserve(matches.size());
  for (const auto& m : matches) out.push_back({impl_->ids[m.first], m.second});
  return out;
}

}  // namespace dlppf
