#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

#include "datasets/visibility.h"
#include "src/core/error.h"

namespace dlppf {

double RotationErrorDeg(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_gt) {
  // bop_toolkit's pose_error.re uses inv(R_gt), not its transpose: real annotations are not exactly
  // orthonormal (LM-O's singular values reach 1.001), and there the two differ by degrees.
  const double c = 0.5 * ((R_est * R_gt.inverse()).trace() - 1.0);
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
}

double TranslationErrorMm(const Eigen::Vector3d& t_est, const Eigen::Vector3d& t_gt) { return (t_gt - t_est).norm(); }

bool CmDegCorrect(const Pose& T_est, const Pose& T_gt, double cm, double deg) {
  return TranslationErrorMm(T_est.translation(), T_gt.translation()) < 10.0 * cm &&
         RotationErrorDeg(T_est.linear(), T_gt.linear()) < deg;
}

Eigen::Vector3d TranslationErrorPerAxisMm(const Pose& T_est, const Pose& T_gt) {
  return T_gt.linear().transpose() * (T_est.translation() - T_gt.translation());
}

Eigen::Vector3d RotationErrorPerAxisDeg(const Pose& T_est, const Pose& T_gt) {
  return RotationToAxisAngle(T_gt.linear().transpose() * T_est.linear()) * 180.0 / M_PI;
}

double Add(const Pose& T_est, const Pose& T_gt, const std::vector<Eigen::Vector3d>& pts) {
  if (pts.empty()) ThrowError("", "ADD", "the model has no points");
  double sum = 0.0;
  for (const Eigen::Vector3d& p : pts) sum += ((T_est * p) - (T_gt * p)).norm();
  return sum / pts.size();
}

// nanoflann over double points (float trees would round distances at the 1e-5 mm level).
struct ModelPoints::Tree {
  struct Adaptor {
    const std::vector<Eigen::Vector3d>* pts;
    size_t kdtree_get_point_count() const { return pts->size(); }
    double kdtree_get_pt(size_t i, size_t d) const { return (*pts)[i][static_cast<int>(d)]; }
    template <class B>
    bool kdtree_get_bbox(B&) const { return false; }
  };
  using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Adaptor>, Adaptor, 3, size_t>;
  Adaptor adaptor;
  Index index;
  explicit Tree(const std::vector<Eigen::Vector3d>* pts)
      : adaptor{pts}, index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(12)) {
    index.buildIndex();
  }
};

ModelPoints::ModelPoints(std::vector<Eigen::Vector3d> pts) : pts_(std::move(pts)) {
  if (pts_.empty()) ThrowError("", "ModelPoints", "the model has no points");
  tree_ = std::make_unique<Tree>(&pts_);
}

ModelPoints::~ModelPoints() = default;

size_t ModelPoints::Nearest(const Eigen::Vector3d& q) const {
  size_t idx = 0;
  double d2 = 0.0;
  nanoflann::KNNResultSet<double, size_t> rs(1);
  rs.init(&idx, &d2);
  tree_->index.findNeighbors(rs, q.data(), nanoflann::SearchParams());
  return idx;
}

double Adds(const Pose& T_est, const Pose& T_gt, const ModelPoints& model) {
  const Eigen::Matrix3d& R = T_est.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-12) {
    // Not a rotation (a results file may hold R^T R = I within 1e-3): the model-frame search below would
    // measure distances in a scaled frame, so search the estimated points themselves, as bop_toolkit's
    // adi does (a kd-tree over R_est p + t_est).
    std::vector<Eigen::Vector3d> est(model.pts().size());
    for (size_t i = 0; i < est.size(); ++i) est[i] = T_est * model.pts()[i];
    const ModelPoints est_pts(est);
    double sum = 0.0;
    for (const Eigen::Vector3d& p : model.pts()) {
      const Eigen::Vector3d gt_cam = T_gt * p;
      sum += (gt_cam - est[est_pts.Nearest(gt_cam)]).norm();
    }
    return sum / model.pts().size();
  }
  const Pose T_est_inv = T_est.inverse();
  double sum = 0.0;
  for (const Eigen::Vector3d& p : model.pts()) {
    const Eigen::Vector3d gt_cam = T_gt * p;
    const size_t q = model.Nearest(T_est_inv * gt_cam);
    sum += (gt_cam - T_est * model.pts()[q]).norm();
  }
  return sum / model.pts().size();
}

double AddOrAdds(const Pose& T_est, const Pose& T_gt, const ModelPoints& model, bool symmetric) {
  return symmetric ? Adds(T_est, T_gt, model) : Add(T_est, T_gt, model.pts());
}

double Mssd(const Pose& T_est, const Pose& T_gt, const std::vector<Eigen::Vector3d>& pts,
            const std::vector<Pose>& syms) {
  if (pts.empty() || syms.empty()) ThrowError("", "MSSD", "needs model points and at least the identity symmetry");
  std::vector<Eigen::Vector3d> est(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) est[i] = T_est * pts[i];
  double best = std::numeric_limits<double>::infinity();
  for (const Pose& S : syms) {
    const Pose T_gt_sym = MakePose(T_gt.linear() * S.linear(), T_gt.linear() * S.translation() + T_gt.translation());
    double worst = 0.0;
    for (size_t i = 0; i < pts.size() && worst < best; ++i) worst = std::max(worst, (est[i] - T_gt_sym * pts[i]).norm());
    best = std::min(best, worst);
  }
  return best;
}

double Mspd(const Pose& T_est, const Pose& T_gt, const PinholeIntrinsics& K, const std::vector<Eigen::Vector3d>& pts,
            const std::vector<Pose>& syms) {
  if (pts.empty() || syms.empty()) ThrowError("", "MSPD", "needs model points and at least the identity symmetry");
  std::vector<Eigen::Vector2d> est(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) est[i] = K.Project(T_est * pts[i]);
  double best = std::numeric_limits<double>::infinity();
  for (const Pose& S : syms) {
    const Pose T_gt_sym = MakePose(T_gt.linear() * S.linear(), T_gt.linear() * S.translation() + T_gt.translation());
    double worst = 0.0;
    for (size_t i = 0; i < pts.size() && worst < best; ++i) {
      worst = std::max(worst, (est[i] - K.Project(T_gt_sym * pts[i])).norm());
    }
    best = std::min(best, worst);
  }
  return best;
}

VsdGt PrepareVsdGt(const Pose& T_gt, const DepthImage& depth_test, const PinholeIntrinsics& K, double delta,
                   const ModelDepthRenderer& render) {
  VsdGt g;
  g.dist_test = DepthToDistance(depth_test, K);
  g.dist_gt = DepthToDistance(render(T_gt, K), K);
  g.visib_gt = EstimateVisibMask(g.dist_test, g.dist_gt, delta, VisibilityMode::kBop19);
  return g;
}

std::vector<double> VsdFromEstimate(const VsdGt& g, const DepthImage& depth_est, const PinholeIntrinsics& K,
                                    double delta, const std::vector<double>& taus) {
  const DepthImage dist_est = DepthToDistance(depth_est, K);
  MaskImage visib_est = EstimateVisibMask(g.dist_test, dist_est, delta, VisibilityMode::kBop19);
  for (size_t i = 0; i < visib_est.data.size(); ++i) {
    if (g.visib_gt.data[i] && dist_est.data[i] > 0) visib_est.data[i] = 255;  // Hodan 2016, eq. 14
  }
  std::vector<double> dists;
  size_t union_count = 0, inter_count = 0;
  for (size_t i = 0; i < g.visib_gt.data.size(); ++i) {
    const bool in_gt = g.visib_gt.data[i] != 0, in_est = visib_est.data[i] != 0;
    union_count += in_gt || in_est;
    if (in_gt && in_est) {
      ++inter_count;
      dists.push_back(std::abs(static_cast<double>(g.dist_gt.data[i]) - dist_est.data[i]));
    }
  }
  std::vector<double> errors;
  for (double tau : taus) {
    if (union_count == 0) {
      errors.push_back(1.0);
      continue;
    }
    size_t cost = 0;
    for (double d : dists) cost += d >= tau;  // step cost
    errors.push_back(static_cast<double>(cost + (union_count - inter_count)) / union_count);
  }
  return errors;
}

std::vector<double> Vsd(const Pose& T_est, const Pose& T_gt, const DepthImage& depth_test, const PinholeIntrinsics& K,
                        double delta, const std::vector<double>& taus, const ModelDepthRenderer& render) {
  const VsdGt g = PrepareVsdGt(T_gt, depth_test, K, delta, render);
  return VsdFromEstimate(g, render(T_est, K), K, delta, taus);
}

}  // namespace dlppf
