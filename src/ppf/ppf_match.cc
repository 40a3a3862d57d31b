// PPF matching: voting, pose clustering, ICP refinement and verification.
#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <limits>
#include <memory>
#include <optional>

#include "src/core/error.h"
#include "src/core/kdtree.h"
#include "src/ppf/ppf.h"
#include "src/ppf/ppf_common.h"

namespace dlppf {

std::string PpfMatchOptions::Check() const {
  if (!(reference_fraction > 0 && reference_fraction <= 1)) return "reference_fraction must be in (0, 1]";
  if (!(scene_sampling_rel > 0.005 && scene_sampling_rel <= 0.5)) return "scene_sampling_rel must be in (0.005, 0.5]";
  if (!(pair_radius_rel > 0 && pair_radius_rel <= 2)) return "pair_radius_rel must be in (0, 2]";
  if (!(cluster_translation_rel > 0) || !(cluster_rotation_deg > 0)) return "clustering thresholds must be positive";
  if (max_hypotheses < 1) return "max_hypotheses must be >= 1";
  if (max_clusters < 1 || coarse_refine < 1 || refine_top < 1) return "max_clusters, coarse_refine and refine_top must be >= 1";
  if (!(score_tie >= 0.0 && score_tie <= 1.0)) return "score_tie must be in [0, 1]";
  if (!(near_symmetry_margin >= 0.0 && near_symmetry_margin < 1.0)) return "near_symmetry_margin must be in [0, 1)";
  if (icp_max_points < 10 || coarse_icp_points < 10) return "icp_max_points and coarse_icp_points must be >= 10";
  if (coarse_icp_iterations < 0) return "coarse_icp_iterations must be >= 0";
  if (icp_iterations < 0) return "icp_iterations must be >= 0";
  if (!(icp_max_distance_rel > 0) || !(verify_distance_rel > 0)) return "ICP and verification distances must be positive";
  if (!(icp_scene_sampling_rel > 0)) return "icp_scene_sampling_rel must be positive";
  if (!(distance_floor_spacing >= 0.0 && distance_floor_spacing <= 10.0)) return "distance_floor_spacing must be in [0, 10]";
  if (min_reference_points < 1) return "min_reference_points must be >= 1";
  if (peaks_per_reference < 1 || peaks_per_reference > 64) return "peaks_per_reference must be in [1, 64]";
  if (!(peak_ratio > 0.0 && peak_ratio <= 1.0)) return "peak_ratio must be in (0, 1]";
  if (!(overlap_suppression >= 0.0 && overlap_suppression <= 1.0)) return "overlap_suppression must be in [0, 1]";
  return "";
}

PpfMatchOptions WholeSceneMatchOptions() {
  PpfMatchOptions o;
  o.peaks_per_reference = 3;
  o.peak_ratio = 0.9;
  o.max_clusters = 256;
  o.coarse_refine = 32;
  o.refine_top = 6;
  o.overlap_suppression = 0.5;
  return o;
}

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

// The quantised cells a feature votes in: its own, plus (Vidal 2018) the neighbour on the side of a bin
// border when the value lies within a third of a bin from it. At most 2^4 = 16 cells.
int VoteCells(const PpfModel& m, const Eigen::Vector4f& f, bool spread, uint32_t* cells) {
  const int A = m.options.angle_bins;
  const float steps[4] = {static_cast<float>(m.step), static_cast<float>(M_PI / A), static_cast<float>(M_PI / A),
                          static_cast<float>(M_PI / A)};
  const int limits[4] = {m.distance_bins, A, A, A};
  int lo[4], hi[4];
  for (int k = 0; k < 4; ++k) {
    const float x = f[k] / steps[k];
    const int q = std::min(limits[k] - 1, static_cast<int>(x));
    lo[k] = hi[k] = q;
    if (spread) {
      const float frac = x - q;
      if (frac < 1.0f / 3.0f && q > 0) lo[k] = q - 1;
      if (frac > 2.0f / 3.0f && q + 1 < limits[k]) hi[k] = q + 1;
    }
  }
  int n = 0;
  for (int a = lo[0]; a <= hi[0]; ++a)
    for (int b = lo[1]; b <= hi[1]; ++b)
      for (int c = lo[2]; c <= hi[2]; ++c)
        for (int d = lo[3]; d <= hi[3]; ++d) cells[n++] = ((static_cast<uint32_t>(a) * A + b) * A + c) * A + d;
  return n;
}

struct Candidate {
  Pose T;
  double votes;
};

// The normal equations of one point-to-plane ICP step (Chen and Medioni 1992): the residual
// r = ((I + [w]x) p + v - q) . n, linearised, has J = [p x n, n].
struct PointToPlaneStep {
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  double sum2 = 0.0;
  int n = 0;

  void Add(const Eigen::Vector3d& p, const Eigen::Vector3d& normal, double r) {
    Eigen::Matrix<double, 6, 1> J;
    J << p.cross(normal), normal;
    A += J * J.transpose();
    b -= J * r;
    sum2 += r * r;
    ++n;
  }
  // Solves and applies the update to *T (rms of the residuals, norm of the update); false with fewer
  // than 6 pairs or a singular system, *T unchanged.
  bool Apply(Pose* T, double* rms, double* update_norm) const {
    if (n < 6) return false;
    *rms = std::sqrt(sum2 / n);
    const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
    if (!x.allFinite()) return false;
    *T = MakePose(AxisAngleToRotation(x.head<3>()), x.tail<3>()) * *T;
    *update_norm = x.norm();
    return true;
  }
};

// The model seen from the camera at the origin under T: its points are projected onto a grid in
// normalised image coordinates whose cells are 2 x `spacing` wide at the object's depth, and a
// per-cell z-buffer of the model itself says which points are visible (facing the camera and not
// behind the model's own front surface). View-dependent scoring and ICP use the visible points only
// (Vidal 2018): hidden parts (a drill's handle under its body) would otherwise be pulled onto
// whatever scene surface is nearest.
// A row-major grid of square cells over normalised image coordinates (x / z, y / z) of the camera at
// the origin: the model's view and the scene's projective index both bin points by their ray.
struct ImageGrid {
  float u0 = 1e30f, v0 = 1e30f, cell = 1;
  int W = 0, H = 0;
  int Col(const Eigen::Vector3f& p) const { return static_cast<int>(std::floor((p.x() / p.z() - u0) / cell)); }
  int Row(const Eigen::Vector3f& p) const { return static_cast<int>(std::floor((p.y() / p.z() - v0) / cell)); }
  // The cell of p's ray, -1 outside the grid.
  int CellOf(const Eigen::Vector3f& p) const {
    const int x = Col(p), y = Row(p);
    return (x < 0 || y < 0 || x >= W || y >= H) ? -1 : y * W + x;
  }
  size_t Cells() const { return static_cast<size_t>(W) * H; }
  // Spans the rays of points whose normalised coordinates range over [u0, u_max] x [v0, v_max] (at
  // most 4096 cells a side).
  void Span(float u_max, float v_max) {
    W = std::min(4096, static_cast<int>((u_max - u0) / cell) + 1);
    H = std::min(4096, static_cast<int>((v_max - v0) / cell) + 1);
  }
};

struct ModelView : ImageGrid {
  std::vector<uint32_t> visible;          // indices into the model point set
  std::vector<Eigen::Vector3f> visible_cam;  // those points in the camera frame
  std::vector<int> visible_cell;
};

ModelView ViewModel(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                    double spacing, const Pose& T) {
  ModelView v;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  if (!(t.z() > 1e-3f)) return v;
  v.cell = static_cast<float>(2.0 * spacing / t.z());
  // A point faces the camera when its normal points towards the camera centre: (R n) . (R x + t) < 0,
  // i.e. n . (x - c) < 0 with c = -R^T t the camera centre in the model frame (one dot product per point;
  // only the facing points are transformed).
  const Eigen::Vector3f c = -R.transpose() * t;
  float u_max = -1e30f, v_max = -1e30f;
  std::vector<uint32_t> facing;
  std::vector<Eigen::Vector3f> cam;
  facing.reserve(points.size() / 2);
  cam.reserve(points.size() / 2);
  for (size_t i = 0; i < points.size(); ++i) {
    if (normals[i].dot(points[i] - c) >= 0) continue;  // faces away from the camera
    const Eigen::Vector3f p = R * points[i] + t;
    if (p.z() <= 1e-3f) continue;
    facing.push_back(static_cast<uint32_t>(i));
    cam.push_back(p);
    const float u = p.x() / p.z(), w = p.y() / p.z();
    v.u0 = std::min(v.u0, u), u_max = std::max(u_max, u);
    v.v0 = std::min(v.v0, w), v_max = std::max(v_max, w);
  }
  if (facing.empty()) return v;
  v.Span(u_max, v_max);
  std::vector<float> model_z(v.Cells(), std::numeric_limits<float>::infinity());
  std::vector<int> cells(cam.size());
  for (size_t k = 0; k < cam.size(); ++k) {
    cells[k] = v.CellOf(cam[k]);
    if (cells[k] >= 0) model_z[cells[k]] = std::min(model_z[cells[k]], cam[k].z());
  }
  const float self_tol = static_cast<float>(2.0 * spacing);
  v.visible.reserve(cam.size());
  v.visible_cam.reserve(cam.size());
  v.visible_cell.reserve(cam.size());
  for (size_t k = 0; k < cam.size(); ++k) {
    if (cells[k] < 0 || cam[k].z() > model_z[cells[k]] + self_tol) continue;  // self-occluded
    v.visible.push_back(facing[k]);
    v.visible_cam.push_back(cam[k]);
    v.visible_cell.push_back(cells[k]);
  }
  return v;
}

// The ICP scene's nearest points by projection (PpfMatchOptions::projective_association), or by a
// kd-tree. The projective index is a z-buffer of the scene on a grid in normalised image coordinates
// whose cells are one voxel wide at the scene's median depth: each cell keeps its nearest-to-camera
// point, and a query looks at the 3x3 cells around its projection.
class SceneLookup {
 public:
  SceneLookup(const PointCloud& scene, double voxel_mm, bool projective) : scene_(scene) {
    if (!projective) {
      tree_ = std::make_unique<KdTree3>(scene.points);
      return;
    }
    std::vector<float> z;
    float u_max = -1e30f, v_max = -1e30f;
    for (const Eigen::Vector3f& q : scene.points) {
      if (!(q.z() > 1e-3f) || !q.allFinite()) continue;
      z.push_back(q.z());
      grid_.u0 = std::min(grid_.u0, q.x() / q.z()), u_max = std::max(u_max, q.x() / q.z());
      grid_.v0 = std::min(grid_.v0, q.y() / q.z()), v_max = std::max(v_max, q.y() / q.z());
    }
    if (z.empty()) return;
    std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
    grid_.cell = static_cast<float>(voxel_mm) / z[z.size() / 2];
    grid_.Span(u_max, v_max);
    cell_point_.assign(grid_.Cells(), -1);
    for (size_t i = 0; i < scene.points.size(); ++i) {
      const Eigen::Vector3f& q = scene.points[i];
      if (!(q.z() > 1e-3f) || !q.allFinite()) continue;
      const int c = grid_.CellOf(q);
      if (c >= 0 && (cell_point_[c] < 0 || q.z() < scene.points[cell_point_[c]].z())) cell_point_[c] = static_cast<int>(i);
    }
  }

  // The median distance between a scene point and its nearest neighbour (over up to 256 evenly spaced
  // points): the scene's sampling step where the sensor is coarser than the voxel (kd-tree lookups only).
  double MedianSpacing() const {
    if (!tree_ || scene_.points.size() < 2) return 0.0;
    const size_t n = scene_.points.size(), m = std::min<size_t>(n, 256);
    std::vector<float> d;
    for (size_t k = 0; k < m; ++k) {
      const std::vector<Neighbour> nb = tree_->Knn(scene_.points[k * n / m], 2);
      if (nb.size() == 2) d.push_back(std::sqrt(nb[1].squared_distance));
    }
    if (d.empty()) return 0.0;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
  }

  // The scene point nearest to `p` within `max_distance` (mm), -1 if none; projective: among the 3x3
  // cells around p's projection. `hint` (kd-tree only; -1 for none) is a scene point that is probably
  // near p, e.g. p's match in the previous ICP iteration: the nearest point is no farther than it, so
  // the search starts with that bound (it prunes more of the tree, and the answer is the same).
  int NearestWithin(const Eigen::Vector3f& p, float max_distance, int hint = -1) const {
    if (tree_) {
      if (hint >= 0) {
        const float bound = (scene_.points[hint] - p).norm() * (1.0f + 1e-5f) + 1e-6f;  // keeps the hint itself
        max_distance = std::min(max_distance, bound);
      }
      return tree_->NearestWithin(p, max_distance).index;
    }
    if (grid_.W == 0 || !(p.z() > 1e-3f)) return -1;
    const int x = grid_.Col(p), y = grid_.Row(p);
    int best = -1;
    float best_d2 = max_distance * max_distance;
    for (int yy = std::max(0, y - 1); yy <= std::min(grid_.H - 1, y + 1); ++yy) {
      for (int xx = std::max(0, x - 1); xx <= std::min(grid_.W - 1, x + 1); ++xx) {
        const int q = cell_point_[static_cast<size_t>(yy) * grid_.W + xx];
        if (q < 0) continue;
        const float d2 = (scene_.points[q] - p).squaredNorm();
        if (d2 <= best_d2) best_d2 = d2, best = q;
      }
    }
    return best;
  }

 private:
  const PointCloud& scene_;
  std::unique_ptr<KdTree3> tree_;
  ImageGrid grid_;
  std::vector<int> cell_point_;
};

// View-dependent score with a free-space check. The scene points are projected onto the view's grid:
// a visible model point is supported when a scene point lies within `dist`; it violates free space
// when, along its ray, the scene surface lies more than `dist` behind it (the camera saw through
// where the hypothesis puts the object).
struct ViewScore {
  double supported = 0.0;   // fraction of the visible model points
  double violating = 0.0;   // fraction of the visible model points
  size_t visible = 0;
  double Score() const { return std::max(0.0, supported - violating); }
};

// `support` (optional) gets the indices of the scene points that support the view, sorted and unique.
ViewScore ScoreView(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                    double spacing, const PointCloud& scene, const SceneLookup& lookup, const Pose& T, double dist,
                    std::vector<int>* support = nullptr) {
  if (support) support->clear();
  ViewScore out;
  const ModelView v = ViewModel(points, normals, spacing, T);
  if (v.visible.empty()) return out;
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> scene_z(v.Cells(), inf);
  for (const Eigen::Vector3f& q : scene.points) {
    if (!(q.z() > 1e-3f)) continue;
    const int c = v.CellOf(q);
    if (c >= 0) scene_z[c] = std::min(scene_z[c], q.z());
  }
  size_t supported = 0, violating = 0;
  for (size_t k = 0; k < v.visible.size(); ++k) {
    const Eigen::Vector3f& p = v.visible_cam[k];
    const int q = lookup.NearestWithin(p, static_cast<float>(dist));
    if (q >= 0) {
      ++supported;
      if (support) support->push_back(q);
    } else if (scene_z[v.visible_cell[k]] < inf && scene_z[v.visible_cell[k]] > p.z() + dist) ++violating;
  }
  if (support) {
    std::sort(support->begin(), support->end());
    support->erase(std::unique(support->begin(), support->end()), support->end());
  }
  out.visible = v.visible.size();
  out.supported = static_cast<double>(supported) / out.visible;
  out.violating = static_cast<double>(violating) / out.visible;
  return out;
}

// Point-to-plane ICP of the model points visible under the current pose, with a free-space term
// (view-dependent refinement). Each iteration re-renders the model's visibility (ModelView) and
// pairs every visible point (at most `max_points`, evenly spaced) with the nearest scene point (SceneLookup) within
// the inlier distance; a visible point without one that lies in front of the observed surface along
// its ray (free space: the camera saw past it) is paired with that surface point instead. The second
// kind pushes parts that the pose wrongly shows back behind the scene: a drill seen from above is a
// capsule that ICP alone can turn about its axis, but only one turn hides the handle under the body.
// `settle_lookup` (optional) replaces `lookup` once the inlier distance has shrunk (the second half of
// the iterations), so that the final pairs and residual come from it.
Pose RefineVisible(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                   double spacing, const PointCloud& scene, const SceneLookup& lookup, const Pose& T0, int iterations,
                   double max_dist, int max_points, double* rms_out, const SceneLookup* settle_lookup = nullptr) {
  Pose T = T0;
  double rms = 0.0;
  const int shrink = std::max(1, iterations / 2);
  std::vector<int> scene_cell_point;
  std::vector<int> last_match(points.size(), -1);  // per model point: the exact lookup's hint
  ModelView v;
  Pose T_view = T;
  for (int it = 0; it < iterations; ++it) {
    const double d = max_dist * (1.0 - 2.0 / 3.0 * std::min(1.0, static_cast<double>(it) / shrink));
    // The view (visibility and the scene's grid) is rendered again every few iterations: between two
    // renderings the pose moves little, and the visible set hardly changes.
    if (it % 4 == 0) {
      v = ViewModel(points, normals, spacing, T);
      T_view = T;
      if (v.visible.size() < 6) break;
      // The nearest scene point along each cell's rays.
      scene_cell_point.assign(v.Cells(), -1);
      for (size_t q = 0; q < scene.points.size(); ++q) {
        const Eigen::Vector3f& p = scene.points[q];
        if (!(p.z() > 1e-3f)) continue;
        const int c = v.CellOf(p);
        if (c >= 0 && (scene_cell_point[c] < 0 || p.z() < scene.points[scene_cell_point[c]].z()))
          scene_cell_point[c] = static_cast<int>(q);
      }
    }
    const Eigen::Isometry3f dT = (T * T_view.inverse()).cast<float>();  // view pose -> current pose
    PointToPlaneStep step;
    const size_t total = v.visible.size(), used = std::min(total, static_cast<size_t>(max_points));
    for (size_t k = 0; k < used; ++k) {
      const size_t j = k * total / used;
      const Eigen::Vector3f pf = dT * v.visible_cam[j];
      const Eigen::Vector3d p = pf.cast<double>();
      int& last = last_match[v.visible[j]];
      int match = (settle_lookup && it >= shrink) ? settle_lookup->NearestWithin(pf, static_cast<float>(d), last)
                                                  : lookup.NearestWithin(pf, static_cast<float>(d), last);
      last = match;
      bool free_space = false;
      if (match < 0) {
        const int q = scene_cell_point[v.visible_cell[j]];
        if (q < 0 || !(scene.points[q].z() > p.z() + d)) continue;
        match = q;
        free_space = true;
      }
      const Eigen::Vector3d q = scene.points[match].cast<double>();
      const Eigen::Vector3d nq = scene.normals[match].cast<double>();
      if (!nq.allFinite()) continue;
      double r = (p - q).dot(nq);
      // A free-space pair pushes by at most the inlier distance per iteration: the surface behind may
      // be far (the support plane), and a few such points must not drag the whole object onto it.
      if (free_space) r = std::max(-d, std::min(d, r));
      step.Add(p, nq, r);
    }
    double update = 0.0;
    if (!step.Apply(&T, &rms, &update)) break;
    if (it >= shrink && update < 1e-6) break;
  }
  if (rms_out) *rms_out = rms;
  return T;
}

}  // namespace

Pose RefinePointToPlane(const PpfModel& m, const PointCloud& scene, const Pose& T0, int iterations, double max_dist,
                        double* rms_out) {
  if (!scene.HasNormals()) ThrowError("", "RefinePointToPlane", "the scene needs normals");
  const KdTree3 tree(scene.points);
  return RefinePointToPlane(m.refine_points, scene, tree, T0, iterations, max_dist, rms_out);
}

Pose RefinePointToPlane(const std::vector<Eigen::Vector3f>& model_points, const PointCloud& scene,
                        const KdTree3& tree, const Pose& T0, int iterations, double max_dist, double* rms_out) {
  Pose T = T0;
  double rms = 0.0;
  const int shrink = std::max(1, iterations / 2);
  for (int it = 0; it < iterations; ++it) {
    // The inlier distance shrinks from max_dist to a third of it over the first half of the
    // iterations, then stays there until the update is below a micrometre / microradian.
    const double d = max_dist * (1.0 - 2.0 / 3.0 * std::min(1.0, static_cast<double>(it) / shrink));
    PointToPlaneStep step;
    for (size_t i = 0; i < model_points.size(); ++i) {
      const Eigen::Vector3d p = T * model_points[i].cast<double>();
      const Neighbour nb = tree.NearestWithin(p.cast<float>(), static_cast<float>(d));
      if (nb.index < 0) continue;
      const Eigen::Vector3d q = scene.points[nb.index].cast<double>();
      const Eigen::Vector3d nq = scene.normals[nb.index].cast<double>();
      if (!nq.allFinite()) continue;
      step.Add(p, nq, (p - q).dot(nq));
    }
    double update = 0.0;
    if (!step.Apply(&T, &rms, &update)) break;
    if (it >= shrink && update < 1e-6) break;
  }
  if (rms_out) *rms_out = rms;
  return T;
}

namespace {

// MatchPpf's stages, each a function with its own result: sampling, voting, clustering, verification and
// refinement (with the ranking, the near symmetries and the overlap check).

// Sampling: the scene voxel-averaged at the model's step (normal-aware), its flat regions thinned.
PointCloud SampleScene(const PpfModel& m, const PointCloud& scene_in, const PpfMatchOptions& opt) {
  PointCloud scene = NormalAwareDownsample(scene_in, opt.scene_sampling_rel * m.diameter, m.options.normal_cluster_deg);
  if (m.options.flat_radius_rel > 0) scene = ThinFlatRegions(scene, m.options.flat_radius_rel * m.step, m.options.flat_deg);
  return scene;
}

// One reference point's votes: the (model point, alpha bin) accumulator and the counts.
struct ReferenceVotes {
  std::vector<float> acc;          // n_model x n_alpha
  std::vector<uint32_t> flags;     // Hinterstoisser's flag per model key (one bit per alpha_s bin)
  std::vector<uint32_t> touched;   // the keys whose flags are set
  size_t pairs = 0, votes = 0;
};

// Voting of reference point r (Drost 2010 with Hinterstoisser 2016's flags and spread votes): every scene
// point within the pair radius looks up its feature's model pairs and votes for (model point, alpha).
void VoteReference(const PpfModel& m, const PointCloud& scene, const KdTree3& tree, size_t r,
                   const PpfMatchOptions& opt, ReferenceVotes* rv) {
  using namespace ppf_internal;
  const int n_alpha = m.options.alpha_bins;
  const float alpha_step = static_cast<float>(2 * M_PI / n_alpha);
  const float radius = static_cast<float>(opt.pair_radius_rel * m.diameter);
  const float filter_d = static_cast<float>(m.options.pair_filter_distance_rel * m.diameter);
  const float filter_a = static_cast<float>(m.options.pair_filter_deg * M_PI / 180.0);
  constexpr uint32_t kPointMask = (1u << PpfModel::kPointBits) - 1;
  // Level difference d in [0, 256) stands for alpha = d * 2 pi / 256 in [0, 2 pi): its accumulator bin.
  uint8_t level_to_bin[PpfModel::kAlphaLevels];
  for (int d = 0; d < PpfModel::kAlphaLevels; ++d) {
    level_to_bin[d] = static_cast<uint8_t>(std::min(n_alpha - 1, d * n_alpha / PpfModel::kAlphaLevels));
  }
  const Eigen::Vector3f& sr = scene.points[r];
  const Eigen::Vector3f& nr = scene.normals[r];
  const Eigen::Matrix3f R_s = AlignToX(nr);
  std::fill(rv->acc.begin(), rv->acc.end(), 0.0f);
  for (uint32_t k : rv->touched) rv->flags[k] = 0;
  rv->touched.clear();
  uint32_t cells[16];
  for (const Neighbour& nb : tree.Radius(sr, radius)) {
    if (static_cast<size_t>(nb.index) == r) continue;
    const Eigen::Vector3f& si = scene.points[nb.index];
    const Eigen::Vector4f f = Feature(sr, nr, si, scene.normals[nb.index]);
    if (f[0] >= m.step * (m.distance_bins - 1)) continue;
    if (IsFilteredPair(f, filter_d, filter_a, m.options.filter_coplanar_pairs)) continue;  // not in the model either
    ++rv->pairs;
    const float alpha_s = Alpha(R_s, sr, si);
    const int alpha_s_bin = std::min(n_alpha - 1, static_cast<int>((alpha_s + M_PI) / alpha_step));
    const uint8_t alpha_s_level = static_cast<uint8_t>(
        std::min(PpfModel::kAlphaLevels - 1, static_cast<int>((alpha_s + M_PI) / (2 * M_PI) * PpfModel::kAlphaLevels)));
    const int nc = VoteCells(m, f, opt.spread_votes, cells);
    for (int c = 0; c < nc; ++c) {
      const uint32_t key = cells[c];
      // Hinterstoisser's flag array: one vote per (cell, alpha_s bin) and reference point.
      const uint32_t bit = 1u << alpha_s_bin;
      if (rv->flags[key] & bit) continue;
      if (!rv->flags[key]) rv->touched.push_back(key);
      rv->flags[key] |= bit;
      rv->votes += m.offsets[key + 1] - m.offsets[key];
      // R_x(alpha) maps the model pair onto the scene pair: alpha = alpha_s - alpha_m (mod 2 pi), in
      // 256 levels, then the accumulator bin of that level.
      const uint32_t* entry = m.entries.data();
      for (uint32_t e = m.offsets[key]; e < m.offsets[key + 1]; ++e) {
        const uint8_t level = static_cast<uint8_t>(alpha_s_level - (entry[e] >> PpfModel::kPointBits));
        rv->acc[(entry[e] & kPointMask) * n_alpha + level_to_bin[level]] += 1.0f;
      }
    }
  }
}

struct Peak {
  float votes;
  uint32_t cell;  // model point x n_alpha + alpha bin
};

// The accumulator's peaks, with the adjacent alpha bins summed in (noise spreads alpha too): the maximum
// first, then (peaks_per_reference > 1) further local maxima along alpha within peak_ratio of it, the
// strongest first. None for an empty accumulator.
std::vector<Peak> AccumulatorPeaks(const std::vector<float>& acc, size_t n_model, int n_alpha,
                                   const PpfMatchOptions& opt) {
  auto smoothed = [&](size_t i, int j) {
    const float* a = &acc[i * n_alpha];
    return a[j] + 0.5f * (a[(j + n_alpha - 1) % n_alpha] + a[(j + 1) % n_alpha]);
  };
  float best = 0;
  size_t best_i = 0;
  int best_bin = 0;
  for (size_t i = 0; i < n_model; ++i) {
    // smoothed(i, j) without the modulo inside the row (the same sums, in the same order).
    const float* a = &acc[i * n_alpha];
    for (int j = 0; j < n_alpha; ++j) {
      const float left = a[j == 0 ? n_alpha - 1 : j - 1], right = a[j + 1 == n_alpha ? 0 : j + 1];
      const float v = a[j] + 0.5f * (left + right);
      if (v > best) {
        best = v;
        best_i = i;
        best_bin = j;
      }
    }
  }
  if (best <= 0) return {};
  std::vector<Peak> out = {{best, static_cast<uint32_t>(best_i * n_alpha + best_bin)}};
  if (opt.peaks_per_reference <= 1) return out;
  // A peak's own neighbour bins are part of it: further peaks are local maxima along alpha.
  const float floor_votes = static_cast<float>(opt.peak_ratio) * best;
  std::vector<Peak> peaks;
  for (size_t i = 0; i < n_model; ++i) {
    for (int j = 0; j < n_alpha; ++j) {
      if (i == best_i && j == best_bin) continue;
      const float v = smoothed(i, j);
      if (v < floor_votes) continue;
      if (v < smoothed(i, (j + n_alpha - 1) % n_alpha) || v < smoothed(i, (j + 1) % n_alpha)) continue;
      peaks.push_back({v, static_cast<uint32_t>(i * n_alpha + j)});
    }
  }
  const size_t extra = std::min(peaks.size(), static_cast<size_t>(opt.peaks_per_reference - 1));
  std::partial_sort(peaks.begin(), peaks.begin() + extra, peaks.end(),
                    [](const Peak& a, const Peak& b) { return a.votes > b.votes || (a.votes == b.votes && a.cell < b.cell); });
  out.insert(out.end(), peaks.begin(), peaks.begin() + extra);
  return out;
}

struct VotingResult {
  std::vector<Candidate> candidates;  // in the order of the reference points, each one's peaks best first
  size_t reference_points = 0, pairs = 0, votes = 0;
};

// Voting: every 1/reference_fraction-th sampled point is a reference point, but at least
// min_reference_points of them where the scene has that many points (see PpfMatchOptions); each one's
// accumulator peaks become candidate poses T_cam_obj = T_s_g^-1 R_x(alpha) T_m_g.
VotingResult VoteScene(const PpfModel& m, const PointCloud& scene, const PpfMatchOptions& opt) {
  using namespace ppf_internal;
  VotingResult out;
  const KdTree3 tree(scene.points);
  const int n_alpha = m.options.alpha_bins;
  const float alpha_step = static_cast<float>(2 * M_PI / n_alpha);
  const size_t n_model = m.points.size();
  ReferenceVotes rv;
  rv.acc.resize(n_model * n_alpha);
  rv.flags.assign(m.KeyCount(), 0);
  int stride = std::max(1, static_cast<int>(std::lround(1.0 / opt.reference_fraction)));
  stride = std::max(1, std::min(stride, static_cast<int>(scene.size()) / opt.min_reference_points));
  for (size_t r = 0; r < scene.size(); r += stride) {
    ++out.reference_points;
    VoteReference(m, scene, tree, r, opt, &rv);
    const std::vector<Peak> peaks = AccumulatorPeaks(rv.acc, n_model, n_alpha, opt);
    if (peaks.empty()) continue;
    const Eigen::Matrix3f R_s = AlignToX(scene.normals[r]);
    Eigen::Affine3f T_s_g = Eigen::Affine3f::Identity();
    T_s_g.linear() = R_s;
    T_s_g.translation() = -R_s * scene.points[r];
    for (const Peak& p : peaks) {
      const size_t i = p.cell / n_alpha;
      const float alpha = (p.cell % n_alpha + 0.5f) * alpha_step;
      const Eigen::Matrix3f R_m = AlignToX(m.normals[i]);
      Eigen::Affine3f T_m_g = Eigen::Affine3f::Identity();
      T_m_g.linear() = R_m;
      T_m_g.translation() = -R_m * m.points[i];
      const Eigen::Affine3f T = T_s_g.inverse() * Eigen::AngleAxisf(alpha, Eigen::Vector3f::UnitX()) * T_m_g;
      out.candidates.push_back({MakePose(T.linear().cast<double>(), T.translation().cast<double>()), p.votes});
    }
  }
  out.pairs = rv.pairs;
  out.votes = rv.votes;
  return out;
}

struct ClusterResult {
  std::vector<Candidate> clusters;  // each cluster's best pose and its summed votes, best first; max_clusters
  size_t formed = 0;                // clusters before the cut
};

// Clustering: greedy pose clustering by votes (Drost 2010; thresholds relative to the cluster's best pose,
// Vidal 2018).
ClusterResult ClusterCandidates(const PpfModel& m, std::vector<Candidate> candidates, const PpfMatchOptions& opt) {
  std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.votes > b.votes; });
  ClusterResult out;
  const double t_th = opt.cluster_translation_rel * m.diameter, r_th = opt.cluster_rotation_deg * M_PI / 180.0;
  for (const Candidate& c : candidates) {
    bool joined = false;
    for (Candidate& cl : out.clusters) {
      if ((cl.T.translation() - c.T.translation()).norm() < t_th && RotationAngleBetween(cl.T.linear(), c.T.linear()) < r_th) {
        cl.votes += c.votes;
        joined = true;
        break;
      }
    }
    if (!joined) out.clusters.push_back(c);
  }
  std::stable_sort(out.clusters.begin(), out.clusters.end(), [](const Candidate& a, const Candidate& b) { return a.votes > b.votes; });
  out.formed = out.clusters.size();
  if (static_cast<int>(out.clusters.size()) > opt.max_clusters) out.clusters.resize(opt.max_clusters);
  return out;
}

// What verification and refinement work against: the scene voxel-averaged at a fine step (which keeps
// their cost independent of the camera resolution), its lookups and the distances.
struct VerificationScene {
  VerificationScene(const PpfModel& m, const PointCloud& scene_in, const PpfMatchOptions& opt)
      : full(NormalAwareDownsample(scene_in, opt.icp_scene_sampling_rel * m.diameter, m.options.normal_cluster_deg)),
        exact(full, 0.0, /*projective=*/false) {
    // The short ICP, and the full ICP while its inlier distance shrinks, pair points by projection
    // (PpfMatchOptions::projective_association). Every score and the full ICP's second half use exact
    // nearest neighbours: the scores pick which clusters go on (a projective score let a flipped carton
    // crowd out the right pose), the full ICP's final residuals rank near-symmetric poses (a few mm of a
    // seam or a flap). On the quick 0.2 m bench the projective first half took the full ICP from 6.2 to
    // 4.9 ms per target.
    const double median_spacing = exact.MedianSpacing();
    // The projective grid's cells are a voxel wide, or the scene's own sampling step where the sensor is
    // coarser (the duck at 1 m: 5 mm between measurements): finer cells would leave most 3x3 windows empty.
    if (opt.projective_association) {
      projective.emplace(full, std::max(opt.icp_scene_sampling_rel * m.diameter, median_spacing), true);
    }
    // The verification and ICP distances are relative to the object's size, but never below the scene's
    // own sampling step: a small object seen from afar (the duck at 1 m: 5 mm between measurements, 3-4 mm
    // of depth noise) has no scene point within 3 % of its diameter for many of its model points, and
    // an ICP whose inlier and free-space band is below the noise pushes the right pose away.
    const double spacing = opt.distance_floor_spacing > 0 ? opt.distance_floor_spacing * median_spacing : 0.0;
    verify_d = std::max(opt.verify_distance_rel * m.diameter, spacing);
    // Both ICPs shrink their inlier distance to a third: the short one from icp_d, the full one from half
    // of it; neither ends below the spacing.
    icp_d = std::max(opt.icp_max_distance_rel * m.diameter, 3.0 * spacing);
    fine_icp_d = std::max(icp_d / 2, 3.0 * spacing);
    icp = full.HasNormals() && opt.icp_iterations > 0 && full.size() >= 6;
  }
  VerificationScene(const VerificationScene&) = delete;
  VerificationScene& operator=(const VerificationScene&) = delete;
  const SceneLookup& IcpLookup() const { return projective ? *projective : exact; }

  PointCloud full;
  SceneLookup exact;
  std::optional<SceneLookup> projective;
  double verify_d = 0, icp_d = 0, fine_icp_d = 0;
  bool icp = false;
};

struct Stage {
  PoseHypothesis h;
  int level = 0;  // 0 scored, 1 short ICP, 2 full ICP
  // The scene points the full ICP's score found support in (overlap suppression only).
  std::vector<int> support;
  bool has_support = false;
};

bool ByLevelThenScore(const Stage& a, const Stage& b) {
  if (a.level != b.level) return a.level > b.level;
  return a.h.score > b.h.score;
}

// Verification: every cluster scored with the sparse voting points (the first of three stages of growing
// cost and shrinking numbers), best first.
std::vector<Stage> ScoreClusters(const PpfModel& m, const std::vector<Candidate>& clusters, const VerificationScene& vs) {
  std::vector<Stage> hyps;
  for (const Candidate& cl : clusters) {
    Stage st;
    st.h.votes = cl.votes;
    st.h.T_cam_obj = cl.T;
    const ViewScore v = ScoreView(m.points, m.normals, m.step, vs.full, vs.exact, cl.T, 2 * vs.verify_d);
    st.h.score = v.Score();
    st.h.free_space_violation = v.violating;
    hyps.push_back(st);
  }
  std::stable_sort(hyps.begin(), hyps.end(), ByLevelThenScore);
  return hyps;
}

// The full ICP from the stage's pose (the camera-facing refinement points, up to icp_max_points) and the
// dense view-dependent score; the score's supported scene points are kept for the overlap check.
void RefineFully(const PpfModel& m, const VerificationScene& vs, const PpfMatchOptions& opt, Stage* st) {
  PoseHypothesis& h = st->h;
  const bool keep_support = opt.overlap_suppression > 0.0;
  h.T_cam_obj = RefineVisible(m.refine_points, m.refine_normals, m.step / 3, vs.full, vs.IcpLookup(), h.T_cam_obj,
                              opt.icp_iterations, vs.fine_icp_d, opt.icp_max_points, &h.icp_rms_mm, &vs.exact);
  const ViewScore v = ScoreView(m.refine_points, m.refine_normals, m.step / 3, vs.full, vs.exact, h.T_cam_obj,
                                vs.verify_d, keep_support ? &st->support : nullptr);
  h.score = v.Score();
  h.free_space_violation = v.violating;
  st->level = 2;
  st->has_support = keep_support;
}

// Refinement: the best `coarse_refine` get a short ICP with few points and are scored again; the best
// `refine_top` distinct ones of those get the full ICP and the dense score.
void RefineHypotheses(const PpfModel& m, const VerificationScene& vs, const PpfMatchOptions& opt, std::vector<Stage>* hyps) {
  for (size_t k = 0; k < hyps->size() && static_cast<int>(k) < opt.coarse_refine; ++k) {
    PoseHypothesis& h = (*hyps)[k].h;
    h.T_cam_obj = RefineVisible(m.points, m.normals, m.step, vs.full, vs.IcpLookup(), h.T_cam_obj,
                                opt.coarse_icp_iterations, vs.icp_d, opt.coarse_icp_points, &h.icp_rms_mm);
    const ViewScore v = ScoreView(m.points, m.normals, m.step, vs.full, vs.exact, h.T_cam_obj, vs.verify_d);
    h.score = v.Score();
    h.free_space_violation = v.violating;
    (*hyps)[k].level = 1;
  }
  std::stable_sort(hyps->begin(), hyps->end(), ByLevelThenScore);
  // Clusters that the short ICP brought to the same pose are one hypothesis: the duplicates are
  // dropped so that the full ICP goes to `refine_top` distinct poses (a flipped carton found by
  // two clusters must not crowd out the right pose).
  const double same_t = 0.5 * opt.cluster_translation_rel * m.diameter;
  const double same_r = 0.5 * opt.cluster_rotation_deg * M_PI / 180.0;
  std::vector<Stage> distinct;
  for (const Stage& st : *hyps) {
    bool duplicate = false;
    for (const Stage& d : distinct) {
      if (st.level != 1 || d.level != 1) continue;
      const Pose D = d.h.T_cam_obj.inverse() * st.h.T_cam_obj;
      duplicate |= D.translation().norm() < same_t && Eigen::AngleAxisd(D.linear()).angle() < same_r;
    }
    if (!duplicate) distinct.push_back(st);
  }
  *hyps = std::move(distinct);
  for (size_t k = 0; k < hyps->size() && static_cast<int>(k) < opt.refine_top; ++k) RefineFully(m, vs, opt, &(*hyps)[k]);
}

// Best first. The verification score counts support within verify_distance (a few % of the diameter),
// which a pose turned onto a near symmetry also earns: a carton flipped end over end or the glue
// turned onto its plain side, a tell-tale of a few mm off, scores within a percent or two of the right
// pose. What tells them apart is how closely the surface fits after the full ICP, so the fully
// refined hypotheses that score within `score_tie` of the best are ranked by their ICP residual; the
// rest follow by score (in steps of half a percent), then residual. A flip that leaves a larger part
// unsupported (the hole puncher's swapped ends: 5 % of its visible points) is beyond the tie and
// loses on score, even where it fits the rest as closely.
void RankHypotheses(const PpfMatchOptions& opt, std::vector<Stage>* hyps) {
  double best_score = -std::numeric_limits<double>::infinity();
  for (const Stage& st : *hyps) best_score = std::max(best_score, st.h.score);
  auto tied = [&](const PoseHypothesis& h) { return h.score >= 0.0 && h.score >= best_score - opt.score_tie; };
  auto bucket = [](double score) { return static_cast<int>(std::floor(score / 0.005)); };
  std::stable_sort(hyps->begin(), hyps->end(), [&](const Stage& sa, const Stage& sb) {
    const PoseHypothesis &a = sa.h, &b = sb.h;
    if (tied(a) != tied(b)) return tied(a);
    if (!tied(a) && bucket(a.score) != bucket(b.score)) return bucket(a.score) > bucket(b.score);
    return a.icp_rms_mm < b.icp_rms_mm;
  });
}

// The best pose turned by each of the model's near symmetries (try_near_symmetries) gets the full ICP
// and the dense score too, and the ranking is made again with those that fit clearly better. The
// clusters often hold only one of two near-symmetric poses (the right pose's votes went to the
// flipped one, which has as much surface to agree with), and a flip that is a few mm of a seam or a
// flap off fits worse only once it is refined: on the carton at 0.2 m the right pose, when refined,
// fit at 0.13-0.21 mm RMS against the half turn's 0.18-0.26, but 6 of 24 quick-sweep views never
// refined it (the full ICP's three went to the half turn and to poorer minima of it).
// A turned pose joins only where it is clearly the better one: it scores beyond the tie above the
// best, or within the tie with an ICP residual at least near_symmetry_margin lower. Where the sensor's
// noise is larger than the tell-tale (the carton at 1 m: 3-4 mm of noise, 2.5 mm flaps) the two fit
// alike and the residual would pick at random; there the votes' choice stands.
void TryNearSymmetries(const PpfModel& m, const VerificationScene& vs, const PpfMatchOptions& opt, std::vector<Stage>* hyps) {
  const Pose best = (*hyps)[0].h.T_cam_obj;
  const double votes = (*hyps)[0].h.votes, best_score = (*hyps)[0].h.score, best_rms = (*hyps)[0].h.icp_rms_mm;
  for (const Pose& S : m.near_symmetries) {
    Stage st;
    st.h.votes = votes;
    st.h.T_cam_obj = best * S;
    RefineFully(m, vs, opt, &st);
    const bool clearly_better = st.h.score > best_score + opt.score_tie ||
                                (st.h.score >= best_score - opt.score_tie &&
                                 st.h.icp_rms_mm < (1.0 - opt.near_symmetry_margin) * best_rms);
    if (clearly_better) hyps->push_back(std::move(st));
  }
  RankHypotheses(opt, hyps);
}

// Vidal's overlap check (overlap_suppression > 0) on the hypotheses that score >= 0 (the fully
// refined ones), best first: one that explains mostly scene points a better one explains already is
// the same object found twice (or a look-alike fitted into it), and is dropped. The less refined
// hypotheses carry no reliable support and are kept as ranked. The support is the full ICP's score's,
// computed here only for a hypothesis that did not get one. At most max_hypotheses are returned.
std::vector<PoseHypothesis> SuppressOverlaps(const PpfModel& m, const VerificationScene& vs, const PpfMatchOptions& opt,
                                             std::vector<Stage>* hyps) {
  std::vector<PoseHypothesis> out;
  std::vector<const std::vector<int>*> kept_support;
  for (Stage& st : *hyps) {
    if (opt.overlap_suppression > 0.0 && st.h.score >= 0.0) {
      if (!st.has_support) {
        ScoreView(m.refine_points, m.refine_normals, m.step / 3, vs.full, vs.exact, st.h.T_cam_obj, vs.verify_d,
                  &st.support);
      }
      bool overlaps = false;
      for (const std::vector<int>* other : kept_support) {
        std::vector<int> shared;
        std::set_intersection(st.support.begin(), st.support.end(), other->begin(), other->end(),
                              std::back_inserter(shared));
        overlaps |= !st.support.empty() && shared.size() > opt.overlap_suppression * st.support.size();
      }
      if (overlaps) continue;
      kept_support.push_back(&st.support);
    }
    out.push_back(st.h);
  }
  if (static_cast<int>(out.size()) > opt.max_hypotheses) out.resize(opt.max_hypotheses);
  return out;
}

}  // namespace

PpfResult MatchPpf(const PpfModel& m, const PointCloud& scene_in, const PpfMatchOptions& opt) {
  const std::string problem = opt.Check();
  if (!problem.empty()) ThrowError("", "PpfMatchOptions", problem);
  if (m.points.empty()) ThrowError("", "MatchPpf", "empty model");
  PpfResult result;
  auto t0 = Clock::now();
  const PointCloud scene = SampleScene(m, scene_in, opt);
  result.scene_points = scene.size();
  auto t1 = Clock::now();
  result.timing.sampling_ms = Ms(t0, t1);
  if (scene.size() < 3) return result;

  VotingResult voting = VoteScene(m, scene, opt);
  result.reference_points = voting.reference_points;
  result.pairs = voting.pairs;
  result.votes = voting.votes;
  result.candidates = voting.candidates.size();
  auto t2 = Clock::now();
  result.timing.voting_ms = Ms(t1, t2);

  const ClusterResult clusters = ClusterCandidates(m, std::move(voting.candidates), opt);
  result.clusters = clusters.formed;
  auto t3 = Clock::now();
  result.timing.clustering_ms = Ms(t2, t3);

  const VerificationScene vs(m, scene_in, opt);
  std::vector<Stage> hyps = ScoreClusters(m, clusters.clusters, vs);
  auto t4 = Clock::now();
  result.timing.verification_ms = Ms(t3, t4);

  if (vs.icp) RefineHypotheses(m, vs, opt, &hyps);
  // Less refined hypotheses rank after more refined ones: their scores are shifted down by a whole
  // unit per missing stage (scores stay comparable within a stage).
  const int top_level = vs.icp ? 2 : 0;
  for (Stage& st : hyps) st.h.score -= top_level - st.level;
  RankHypotheses(opt, &hyps);
  if (vs.icp && opt.try_near_symmetries && !hyps.empty() && hyps[0].level == 2) TryNearSymmetries(m, vs, opt, &hyps);
  result.poses = SuppressOverlaps(m, vs, opt, &hyps);
  result.timing.refinement_ms = Ms(t4, Clock::now());
  return result;
}

}  // namespace dlppf
