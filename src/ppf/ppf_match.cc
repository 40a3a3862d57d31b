// PPF matching: voting, pose clustering, ICP refinement and verification.
#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>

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
  if (icp_iterations < 0) return "icp_iterations must be >= 0";
  if (!(icp_max_distance_rel > 0) || !(verify_distance_rel > 0)) return "ICP and verification distances must be positive";
  if (!(icp_scene_sampling_rel > 0)) return "icp_scene_sampling_rel must be positive";
  return "";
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

// Fraction of the model points that face the camera under T and have a scene point within `dist`.
double Verify(const PpfModel& m, const KdTree3& scene_tree, const Pose& T, double dist) {
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  size_t facing = 0, supported = 0;
  const float d2 = static_cast<float>(dist * dist);
  for (size_t i = 0; i < m.refine_points.size(); ++i) {
    const Eigen::Vector3f p = R * m.refine_points[i] + t;
    const Eigen::Vector3f n = R * m.refine_normals[i];
    if (n.dot(p) >= 0) continue;  // faces away from the camera at the origin
    ++facing;
    if (scene_tree.Nearest(p).squared_distance <= d2) ++supported;
  }
  return facing ? static_cast<double>(supported) / facing : 0.0;
}

}  // namespace

Pose RefinePointToPlane(const PpfModel& m, const PointCloud& scene, const Pose& T0, int iterations, double max_dist,
                        double* rms_out) {
  if (!scene.HasNormals()) ThrowError("", "RefinePointToPlane", "the scene needs normals");
  const KdTree3 tree(scene.points);
  Pose T = T0;
  double rms = 0.0;
  for (int it = 0; it < iterations; ++it) {
    // Inlier distance shrinks from max_dist to a third of it over the iterations.
    const double d = max_dist * (1.0 - 2.0 / 3.0 * it / std::max(1, iterations - 1));
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    double sum2 = 0.0;
    int n = 0;
    for (size_t i = 0; i < m.refine_points.size(); ++i) {
      const Eigen::Vector3d p = T * m.refine_points[i].cast<double>();
      const Neighbour nb = tree.Nearest(p.cast<float>());
      if (nb.index < 0 || nb.squared_distance > d * d) continue;
      const Eigen::Vector3d q = scene.points[nb.index].cast<double>();
      const Eigen::Vector3d nq = scene.normals[nb.index].cast<double>();
      if (!nq.allFinite()) continue;
      // Linearised residual r = ((I + [w]x) p + v - q) . nq  ->  J = [p x nq, nq].
      Eigen::Matrix<double, 6, 1> J;
      J << p.cross(nq), nq;
      const double r = (p - q).dot(nq);
      A += J * J.transpose();
      b -= J * r;
      sum2 += r * r;
      ++n;
    }
    if (n < 6) break;
    rms = std::sqrt(sum2 / n);
    const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
    if (!x.allFinite()) break;
    const Pose dT = MakePose(AxisAngleToRotation(x.head<3>()), x.tail<3>());
    T = dT * T;
    if (x.norm() < 1e-5) break;  // converged: below 10 micrometres / microradians
  }
  if (rms_out) *rms_out = rms;
  return T;
}

PpfResult MatchPpf(const PpfModel& m, const PointCloud& scene_in, const PpfMatchOptions& opt) {
  const std::string problem = opt.Check();
  if (!problem.empty()) ThrowError("", "PpfMatchOptions", problem);
  if (m.points.empty()) ThrowError("", "MatchPpf", "empty model");
  using namespace ppf_internal;
  PpfResult result;
  auto t0 = Clock::now();
  const PointCloud scene = NormalAwareDownsample(scene_in, opt.scene_sampling_rel * m.diameter, m.options.normal_cluster_deg);
  result.scene_points = scene.size();
  auto t1 = Clock::now();
  result.timing.sampling_ms = Ms(t0, t1);
  if (scene.size() < 3) return result;

  const KdTree3 tree(scene.points);
  const int n_alpha = m.options.alpha_bins;
  const float alpha_step = static_cast<float>(2 * M_PI / n_alpha);
  const size_t n_model = m.points.size();
  std::vector<float> acc(n_model * n_alpha);
  std::vector<uint32_t> flags(m.KeyCount(), 0);
  std::vector<uint32_t> touched;
  const float radius = static_cast<float>(opt.pair_radius_rel * m.diameter);
  const float filter_d = static_cast<float>(m.options.pair_filter_distance_rel * m.diameter);
  const float filter_a = static_cast<float>(m.options.pair_filter_deg * M_PI / 180.0);
  const int stride = std::max(1, static_cast<int>(std::lround(1.0 / opt.reference_fraction)));
  std::vector<Candidate> candidates;
  uint32_t cells[16];
  constexpr uint32_t kPointMask = (1u << PpfModel::kPointBits) - 1;
  // Level difference d in [0, 256) stands for alpha = d * 2 pi / 256 in [0, 2 pi): its accumulator bin.
  uint8_t level_to_bin[PpfModel::kAlphaLevels];
  for (int d = 0; d < PpfModel::kAlphaLevels; ++d) {
    level_to_bin[d] = static_cast<uint8_t>(std::min(n_alpha - 1, d * n_alpha / PpfModel::kAlphaLevels));
  }
  for (size_t r = 0; r < scene.size(); r += stride) {
    ++result.reference_points;
    const Eigen::Vector3f& sr = scene.points[r];
    const Eigen::Vector3f& nr = scene.normals[r];
    const Eigen::Matrix3f R_s = AlignToX(nr);
    std::fill(acc.begin(), acc.end(), 0.0f);
    for (uint32_t k : touched) flags[k] = 0;
    touched.clear();
    for (const Neighbour& nb : tree.Radius(sr, radius)) {
      if (static_cast<size_t>(nb.index) == r) continue;
      const Eigen::Vector3f& si = scene.points[nb.index];
      const Eigen::Vector4f f = Feature(sr, nr, si, scene.normals[nb.index]);
      if (f[0] >= m.step * (m.distance_bins - 1)) continue;
      if (f[0] < filter_d && f[3] < filter_a) continue;  // short, coplanar: not in the model either
      ++result.pairs;
      const float alpha_s = Alpha(R_s, sr, si);
      const int alpha_s_bin = std::min(n_alpha - 1, static_cast<int>((alpha_s + M_PI) / alpha_step));
      const uint8_t alpha_s_level = static_cast<uint8_t>(
          std::min(PpfModel::kAlphaLevels - 1, static_cast<int>((alpha_s + M_PI) / (2 * M_PI) * PpfModel::kAlphaLevels)));
      const int nc = VoteCells(m, f, opt.spread_votes, cells);
      for (int c = 0; c < nc; ++c) {
        const uint32_t key = cells[c];
        // Hinterstoisser's flag array: one vote per (cell, alpha_s bin) and reference point.
        const uint32_t bit = 1u << alpha_s_bin;
        if (flags[key] & bit) continue;
        if (!flags[key]) touched.push_back(key);
        flags[key] |= bit;
        result.votes += m.offsets[key + 1] - m.offsets[key];
        // R_x(alpha) maps the model pair onto the scene pair: alpha = alpha_s - alpha_m (mod 2 pi), in
        // 256 levels, then the accumulator bin of that level.
        const uint32_t* entry = m.entries.data();
        for (uint32_t e = m.offsets[key]; e < m.offsets[key + 1]; ++e) {
          const uint8_t level = static_cast<uint8_t>(alpha_s_level - (entry[e] >> PpfModel::kPointBits));
          acc[(entry[e] & kPointMask) * n_alpha + level_to_bin[level]] += 1.0f;
        }
      }
    }
    // The accumulator's peak, with the adjacent alpha bins summed in (noise spreads alpha too).
    float best = 0;
    size_t best_i = 0;
    int best_bin = 0;
    for (size_t i = 0; i < n_model; ++i) {
      const float* a = &acc[i * n_alpha];
      for (int j = 0; j < n_alpha; ++j) {
        const float v = a[j] + 0.5f * (a[(j + n_alpha - 1) % n_alpha] + a[(j + 1) % n_alpha]);
        if (v > best) {
          best = v;
          best_i = i;
          best_bin = j;
        }
      }
    }
    if (best <= 0) continue;
    // T_cam_obj = T_s_g^-1 R_x(alpha) T_m_g.
    const float alpha = (best_bin + 0.5f) * alpha_step;
    const Eigen::Matrix3f R_m = AlignToX(m.normals[best_i]);
    Eigen::Affine3f T_m_g = Eigen::Affine3f::Identity();
    T_m_g.linear() = R_m;
    T_m_g.translation() = -R_m * m.points[best_i];
    Eigen::Affine3f T_s_g = Eigen::Affine3f::Identity();
    T_s_g.linear() = R_s;
    T_s_g.translation() = -R_s * sr;
    const Eigen::Affine3f T = T_s_g.inverse() * Eigen::AngleAxisf(alpha, Eigen::Vector3f::UnitX()) * T_m_g;
    candidates.push_back({MakePose(T.linear().cast<double>(), T.translation().cast<double>()), best});
  }
  auto t2 = Clock::now();
  result.timing.voting_ms = Ms(t1, t2);

  // Greedy pose clustering by votes (Drost 2010; thresholds relative to the cluster's best pose, Vidal).
  std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.votes > b.votes; });
  struct ClusterAcc {
    Pose best;
    double votes;
  };
  std::vector<ClusterAcc> clusters;
  const double t_th = opt.cluster_translation_rel * m.diameter, r_th = opt.cluster_rotation_deg * M_PI / 180.0;
  for (const Candidate& c : candidates) {
    bool joined = false;
    for (ClusterAcc& cl : clusters) {
      if ((cl.best.translation() - c.T.translation()).norm() < t_th &&
          RotationAngleBetween(cl.best.linear(), c.T.linear()) < r_th) {
        cl.votes += c.votes;
        joined = true;
        break;
      }
    }
    if (!joined) clusters.push_back({c.T, c.votes});
  }
  std::stable_sort(clusters.begin(), clusters.end(), [](const ClusterAcc& a, const ClusterAcc& b) { return a.votes > b.votes; });
  if (static_cast<int>(clusters.size()) > opt.max_hypotheses) clusters.resize(opt.max_hypotheses);
  auto t3 = Clock::now();
  result.timing.clustering_ms = Ms(t2, t3);

  // Refinement and verification against the scene voxel-averaged at a fine step (keeps ICP's cost
  // independent of the camera resolution).
  const PointCloud full = NormalAwareDownsample(scene_in, opt.icp_scene_sampling_rel * m.diameter, m.options.normal_cluster_deg);
  const KdTree3 full_tree(full.points);
  for (const ClusterAcc& cl : clusters) {
    PoseHypothesis h;
    h.votes = cl.votes;
    h.T_cam_obj = full.HasNormals() && opt.icp_iterations > 0
                      ? RefinePointToPlane(m, full, cl.best, opt.icp_iterations, opt.icp_max_distance_rel * m.diameter,
                                           &h.icp_rms_mm)
                      : cl.best;
    h.score = Verify(m, full_tree, h.T_cam_obj, opt.verify_distance_rel * m.diameter);
    result.poses.push_back(h);
  }
  // Best first: the verification score in steps of half a percent (it saturates on clean data), then the
  // lower ICP residual.
  auto bucket = [](double score) { return static_cast<int>(std::floor(score / 0.005)); };
  std::stable_sort(result.poses.begin(), result.poses.end(), [&](const PoseHypothesis& a, const PoseHypothesis& b) {
    if (bucket(a.score) != bucket(b.score)) return bucket(a.score) > bucket(b.score);
    return a.icp_rms_mm < b.icp_rms_mm;
  });
  result.timing.refinement_ms = Ms(t3, Clock::now());
  return result;
}

}  // namespace dlppf
