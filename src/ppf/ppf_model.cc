// PPF model building, normal-aware sampling and the model file.
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <unordered_map>
#include <tuple>

#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/ppf/ppf.h"
#include "src/ppf/ppf_common.h"

namespace dlppf {

std::string PpfModelOptions::Check() const {
  if (!(sampling_rel > 0.005 && sampling_rel <= 0.5)) return "sampling_rel must be in (0.005, 0.5]";
  if (angle_bins < 4 || angle_bins > 64) return "angle_bins must be in [4, 64]";
  if (alpha_bins < 4 || alpha_bins > 32) return "alpha_bins must be in [4, 32] (one bit each in the flag array)";
  if (!(normal_cluster_deg > 0 && normal_cluster_deg < 180)) return "normal_cluster_deg must be in (0, 180)";
  if (surface_samples < 100) return "surface_samples must be >= 100";
  if (!(pair_filter_distance_rel >= 0 && pair_filter_distance_rel < 1)) return "pair_filter_distance_rel must be in [0, 1)";
  if (!(pair_filter_deg >= 0 && pair_filter_deg < 90)) return "pair_filter_deg must be in [0, 90)";
  if (max_key_entries < 0) return "max_key_entries must be >= 0 (0: no limit)";
  if (!(flat_radius_rel >= 0 && flat_radius_rel <= 10)) return "flat_radius_rel must be in [0, 10] (0: off)";
  if (!(flat_deg > 0 && flat_deg < 90)) return "flat_deg must be in (0, 90)";
  return "";
}

PointCloud NormalAwareDownsample(const PointCloud& cloud, double voxel, double cluster_deg) {
  if (!(voxel > 0)) ThrowError("", "NormalAwareDownsample", "voxel must be positive");
  if (!cloud.HasNormals()) ThrowError("", "NormalAwareDownsample", "the cloud needs normals");
  const float cos_th = static_cast<float>(std::cos(cluster_deg * M_PI / 180.0));
  struct Cluster {
    Eigen::Vector3f sum_p = Eigen::Vector3f::Zero();
    Eigen::Vector3f sum_n = Eigen::Vector3f::Zero();
    Eigen::Vector3f first_n;
    int count = 0;
  };
  // Voxel keys pack (x, y, z) biased to unsigned 21-bit fields, so that sorting the keys orders the
  // voxels lexicographically: the output order (and so the model) does not depend on hashing.
  std::unordered_map<uint64_t, std::vector<Cluster>> voxels;
  voxels.reserve(cloud.size() / 4 + 16);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    const Eigen::Vector3f& n = cloud.normals[i];
    if (!p.allFinite() || !n.allFinite() || n.norm() < 0.5f) continue;
    auto field = [&](float c) {
      return static_cast<uint64_t>(std::clamp<int64_t>(static_cast<int64_t>(std::floor(c / voxel)) + (1 << 20), 0, (1 << 21) - 1));
    };
    const uint64_t key = (field(p.x()) << 42) | (field(p.y()) << 21) | field(p.z());
    std::vector<Cluster>& cs = voxels[key];
    Cluster* target = nullptr;
    for (Cluster& c : cs) {
      if (c.first_n.dot(n) >= cos_th) {
        target = &c;
        break;
      }
    }
    if (!target) {
      cs.emplace_back();
      target = &cs.back();
      target->first_n = n;
    }
    target->sum_p += p;
    target->sum_n += n;
    ++target->count;
  }
  PointCloud out;
  std::vector<uint64_t> keys;
  keys.reserve(voxels.size());
  for (const auto& kv : voxels) keys.push_back(kv.first);
  std::sort(keys.begin(), keys.end());
  for (uint64_t key : keys) {
    for (const Cluster& c : voxels.at(key)) {
      const float len = c.sum_n.norm();
      if (len < 1e-6f) continue;
      out.points.push_back(c.sum_p / static_cast<float>(c.count));
      out.normals.push_back(c.sum_n / len);
    }
  }
  return out;
}

PointCloud ThinFlatRegions(const PointCloud& cloud, double radius, double max_deg) {
  if (!(radius > 0)) ThrowError("", "ThinFlatRegions", "radius must be positive");
  if (!cloud.HasNormals()) ThrowError("", "ThinFlatRegions", "the cloud needs normals");
  const float cos_th = static_cast<float>(std::cos(max_deg * M_PI / 180.0));
  const float r2 = static_cast<float>(radius * radius);
  // Kept points in a hash grid of cell `radius`: a query looks at the 27 cells around its own.
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
  auto cell = [&](const Eigen::Vector3f& p, int dx, int dy, int dz) {
    const int64_t x = static_cast<int64_t>(std::floor(p.x() / radius)) + dx;
    const int64_t y = static_cast<int64_t>(std::floor(p.y() / radius)) + dy;
    const int64_t z = static_cast<int64_t>(std::floor(p.z() / radius)) + dz;
    return (static_cast<uint64_t>(x & 0x1fffff) << 42) | (static_cast<uint64_t>(y & 0x1fffff) << 21) |
           static_cast<uint64_t>(z & 0x1fffff);
  };
  PointCloud out;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    const Eigen::Vector3f& n = cloud.normals[i];
    bool described = false;
    for (int dx = -1; dx <= 1 && !described; ++dx)
      for (int dy = -1; dy <= 1 && !described; ++dy)
        for (int dz = -1; dz <= 1 && !described; ++dz) {
          const auto it = grid.find(cell(p, dx, dy, dz));
          if (it == grid.end()) continue;
          for (uint32_t k : it->second) {
            if ((out.points[k] - p).squaredNorm() <= r2 && out.normals[k].dot(n) >= cos_th) {
              described = true;
              break;
            }
          }
        }
    if (described) continue;
    grid[cell(p, 0, 0, 0)].push_back(static_cast<uint32_t>(out.points.size()));
    out.points.push_back(p);
    out.normals.push_back(n);
  }
  return out;
}

std::vector<Pose> FindNearSymmetries(const std::vector<Eigen::Vector3f>& points, double diameter) {
  std::vector<Pose> out;
  if (points.size() < 10 || !(diameter > 0)) return out;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : points) c += p.cast<double>();
  c /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3d d = p.cast<double>() - c;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pca(cov);
  const KdTree3 tree(points);
  const float within = static_cast<float>(PpfModel::kNearSymmetryDistanceRel * diameter);
  // Every 4th point aligns the turned model onto itself; all of them count the support.
  std::vector<Eigen::Vector3d> sub;
  for (size_t i = 0; i < points.size(); i += 4) sub.push_back(points[i].cast<double>());
  for (int axis = 2; axis >= 0; --axis) {  // longest axis first
    const Eigen::Vector3d a = pca.eigenvectors().col(axis).normalized();
    Pose S = Pose::Identity();
    S.linear() = Eigen::AngleAxisd(M_PI, a).toRotationMatrix();
    S.translation() = c - S.linear() * c;
    // The tell-tales move the centroid and tilt the principal axes off the turn that maps the rest of
    // the surface onto itself (the hole puncher's lip and hinge block): a point-to-point ICP of the
    // turned points onto the model finds that turn, with a pairing distance that shrinks from 10 % to
    // the support distance.
    for (int it = 0; it < 15; ++it) {
      const double d = std::max<double>(within, 0.1 * diameter * (1.0 - it / 8.0));
      Eigen::Matrix3Xd from(3, sub.size()), to(3, sub.size());
      int n = 0;
      for (const Eigen::Vector3d& p : sub) {
        const Eigen::Vector3d q = S * p;
        const Neighbour nb = tree.NearestWithin(q.cast<float>(), static_cast<float>(d));
        if (nb.index < 0) continue;
        from.col(n) = q;
        to.col(n) = points[nb.index].cast<double>();
        ++n;
      }
      if (n < 10) break;
      const Eigen::Matrix4d U = Eigen::umeyama(from.leftCols(n), to.leftCols(n), false);
      S = Pose(U) * S;
    }
    size_t supported = 0;
    for (const Eigen::Vector3f& p : points) supported += tree.NearestWithin((S * p.cast<double>()).cast<float>(), within).index >= 0;
    // A turn the ICP took back to the identity (or near it) is no symmetry.
    if (Eigen::AngleAxisd(S.linear()).angle() < M_PI / 2) continue;
    if (supported >= PpfModel::kNearSymmetrySupport * points.size()) out.push_back(S);
  }
  return out;
}

PpfModel BuildPpfModel(const TriangleMesh& mesh, const PpfModelOptions& opt) {
  const std::string problem = opt.Check();
  if (!problem.empty()) ThrowError("", "PpfModelOptions", problem);
  if (mesh.faces.empty()) ThrowError("", "BuildPpfModel", "the mesh has no faces");
  using namespace ppf_internal;
  PpfModel m;
  m.options = opt;
  m.diameter = ComputeDiameter(mesh.vertices);
  m.step = opt.sampling_rel * m.diameter;
  const PointCloud dense = SampleSurfaceUniform(mesh, opt.surface_samples, opt.seed);
  PointCloud sampled = NormalAwareDownsample(dense, m.step, opt.normal_cluster_deg);
  if (opt.flat_radius_rel > 0) sampled = ThinFlatRegions(sampled, opt.flat_radius_rel * m.step, opt.flat_deg);
  m.points = sampled.points;
  m.normals = sampled.normals;
  const PointCloud fine = NormalAwareDownsample(dense, m.step / 3.0, opt.normal_cluster_deg);
  m.refine_points = fine.points;
  m.refine_normals = fine.normals;
  m.near_symmetries = FindNearSymmetries(m.refine_points, m.diameter);
  m.distance_bins = static_cast<int>(std::ceil(m.diameter / m.step)) + 2;
  const int A = opt.angle_bins;
  const float angle_step = static_cast<float>(M_PI / A);
  auto key_of = [&](const Eigen::Vector4f& f) {
    const int qd = std::min(m.distance_bins - 1, static_cast<int>(f[0] / m.step));
    auto qa = [&](float a) { return std::min(A - 1, static_cast<int>(a / angle_step)); };
    return ((static_cast<uint32_t>(qd) * A + qa(f[1])) * A + qa(f[2])) * A + qa(f[3]);
  };
  // Two passes over all ordered pairs: count per key, then fill (CSR layout, deterministic order).
  const size_t n = m.points.size();
  std::vector<uint32_t> counts(m.KeyCount() + 1, 0);
  std::vector<Eigen::Matrix3f> R_g(n);
  for (size_t i = 0; i < n; ++i) R_g[i] = AlignToX(m.normals[i]);
  const float filter_d = static_cast<float>(opt.pair_filter_distance_rel * m.diameter);
  const float filter_a = static_cast<float>(opt.pair_filter_deg * M_PI / 180.0);
  auto kept = [&](const Eigen::Vector4f& f) { return !IsFilteredPair(f, filter_d, filter_a, opt.filter_coplanar_pairs); };
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const Eigen::Vector4f f = Feature(m.points[i], m.normals[i], m.points[j], m.normals[j]);
      if (kept(f)) ++counts[key_of(f) + 1];
    }
  m.offsets.assign(m.KeyCount() + 1, 0);
  for (size_t k = 0; k < m.KeyCount(); ++k) m.offsets[k + 1] = m.offsets[k] + counts[k + 1];
  if (n >= (1u << PpfModel::kPointBits)) ThrowError("", "BuildPpfModel", "too many model points");
  m.entries.resize(m.offsets.back());
  const double level_step = 2 * M_PI / PpfModel::kAlphaLevels;
  std::vector<uint32_t> fill(m.offsets.begin(), m.offsets.end() - 1);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const Eigen::Vector4f f = Feature(m.points[i], m.normals[i], m.points[j], m.normals[j]);
      if (!kept(f)) continue;
      const uint32_t k = key_of(f);
      const double alpha = Alpha(R_g[i], m.points[i], m.points[j]) + M_PI;  // [0, 2 pi]
      const uint32_t level = std::min<uint32_t>(PpfModel::kAlphaLevels - 1, static_cast<uint32_t>(alpha / level_step));
      m.entries[fill[k]] = static_cast<uint32_t>(i) | (level << PpfModel::kPointBits);
      ++fill[k];
    }
  }
  if (opt.max_key_entries > 0) {
    // Keep `max_key_entries` evenly spaced entries of each over-full key (the entries are ordered by
    // reference point, so the kept ones spread over the model), compacting the CSR arrays in place.
    const uint32_t cap = static_cast<uint32_t>(opt.max_key_entries);
    uint32_t write = 0;
    for (size_t k = 0; k < m.KeyCount(); ++k) {
      const uint32_t begin = m.offsets[k], count = m.offsets[k + 1] - begin;
      m.offsets[k] = write;
      if (count <= cap) {
        for (uint32_t e = 0; e < count; ++e) m.entries[write++] = m.entries[begin + e];
      } else {
        for (uint32_t e = 0; e < cap; ++e)
          m.entries[write++] = m.entries[begin + static_cast<uint32_t>(static_cast<uint64_t>(e) * count / cap)];
      }
    }
    m.offsets[m.KeyCount()] = write;
    m.entries.resize(write);
    m.entries.shrink_to_fit();
  }
  return m;
}

// ---------------------------------------------------------------------------------------------------
// File format: "DLPPFMDL" magic, u32 version, then options, scalars and arrays (little-endian).

namespace {
constexpr char kMagic[8] = {'D', 'L', 'P', 'P', 'F', 'M', 'D', 'L'};
constexpr uint32_t kVersion = 4;  // 3: alpha_m in 256 levels; 4: coplanar pair filter, key cap

template <typename T>
void Put(std::string* out, const T& v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
void PutVector(std::string* out, const std::vector<T>& v) {
  Put<uint64_t>(out, v.size());
  out->append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& path) : b_(bytes), path_(path) {}
  template <typename T>
  T Get(const char* field) {
    if (pos_ + sizeof(T) > b_.size()) ThrowError(path_, field, "file truncated");
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <typename T>
  std::vector<T> GetVector(const char* field) {
    const uint64_t n = Get<uint64_t>(field);
    if (n > (b_.size() - pos_) / sizeof(T)) ThrowError(path_, field, "array longer than the file (corrupt or truncated)");
    std::vector<T> v(n);
    if (n > 0) std::memcpy(static_cast<void*>(v.data()), b_.data() + pos_, n * sizeof(T));  // data() may be null when empty
    pos_ += n * sizeof(T);
    return v;
  }
  bool AtEnd() const { return pos_ == b_.size(); }

 private:
  const std::string& b_;
  const std::string& path_;
  size_t pos_ = 0;
};
}  // namespace

void SavePpfModel(const std::string& path, const PpfModel& m) {
  std::string out(kMagic, 8);
  Put(&out, kVersion);
  Put(&out, m.options.sampling_rel);
  Put<int32_t>(&out, m.options.angle_bins);
  Put<int32_t>(&out, m.options.alpha_bins);
  Put(&out, m.options.normal_cluster_deg);
  Put<uint64_t>(&out, m.options.surface_samples);
  Put<uint64_t>(&out, m.options.seed);
  Put(&out, m.options.pair_filter_distance_rel);
  Put(&out, m.options.pair_filter_deg);
  Put<uint8_t>(&out, m.options.filter_coplanar_pairs ? 1 : 0);
  Put<int32_t>(&out, m.options.max_key_entries);
  Put(&out, m.options.flat_radius_rel);
  Put(&out, m.options.flat_deg);
  Put(&out, m.diameter);
  Put(&out, m.step);
  Put<int32_t>(&out, m.distance_bins);
  PutVector(&out, m.points);
  PutVector(&out, m.normals);
  PutVector(&out, m.refine_points);
  PutVector(&out, m.refine_normals);
  PutVector(&out, m.offsets);
  PutVector(&out, m.entries);
  WriteFileAtomic(path, out);
}

PpfModel LoadPpfModel(const std::string& path) {
  const std::string bytes = ReadFileToString(path);
  if (bytes.size() < 12 || std::memcmp(bytes.data(), kMagic, 8) != 0) ThrowError(path, "header", "not a dlppf PPF model file");
  Reader r(bytes, path);
  for (int i = 0; i < 8; ++i) r.Get<char>("magic");
  const uint32_t version = r.Get<uint32_t>("version");
  if (version != kVersion) {
    ThrowError(path, "version", "model file version " + std::to_string(version) + ", this dlppf reads version " +
                                    std::to_string(kVersion) + " (rebuild it with dlppf ppf train)");
  }
  PpfModel m;
  m.options.sampling_rel = r.Get<double>("sampling_rel");
  m.options.angle_bins = r.Get<int32_t>("angle_bins");
  m.options.alpha_bins = r.Get<int32_t>("alpha_bins");
  m.options.normal_cluster_deg = r.Get<double>("normal_cluster_deg");
  m.options.surface_samples = r.Get<uint64_t>("surface_samples");
  m.options.seed = r.Get<uint64_t>("seed");
  m.options.pair_filter_distance_rel = r.Get<double>("pair_filter_distance_rel");
  m.options.pair_filter_deg = r.Get<double>("pair_filter_deg");
  m.options.filter_coplanar_pairs = r.Get<uint8_t>("filter_coplanar_pairs") != 0;
  m.options.max_key_entries = r.Get<int32_t>("max_key_entries");
  m.options.flat_radius_rel = r.Get<double>("flat_radius_rel");
  m.options.flat_deg = r.Get<double>("flat_deg");
  const std::string problem = m.options.Check();
  if (!problem.empty()) ThrowError(path, "options", problem);
  m.diameter = r.Get<double>("diameter");
  m.step = r.Get<double>("step");
  m.distance_bins = r.Get<int32_t>("distance_bins");
  Require(std::isfinite(m.diameter) && m.diameter > 0 && std::isfinite(m.step) && m.step > 0 && m.distance_bins > 0 &&
              m.distance_bins < 10000, path, "scalars", "invalid diameter, step or distance bins");
  m.points = r.GetVector<Eigen::Vector3f>("points");
  m.normals = r.GetVector<Eigen::Vector3f>("normals");
  m.refine_points = r.GetVector<Eigen::Vector3f>("refine_points");
  m.refine_normals = r.GetVector<Eigen::Vector3f>("refine_normals");
  m.offsets = r.GetVector<uint32_t>("offsets");
  m.entries = r.GetVector<uint32_t>("entries");
  Require(r.AtEnd(), path, "body", "trailing bytes after the model (corrupt file)");
  Require(m.normals.size() == m.points.size() && m.refine_normals.size() == m.refine_points.size() &&
              !m.refine_points.empty() && m.offsets.size() == m.KeyCount() + 1 &&
              m.offsets.back() == m.entries.size(),
          path, "arrays", "inconsistent array sizes (corrupt file)");
  for (size_t k = 0; k + 1 < m.offsets.size(); ++k) {
    if (m.offsets[k] > m.offsets[k + 1]) ThrowError(path, "offsets", "not monotonic (corrupt file)");
  }
  for (uint32_t e = 0; e < m.entries.size(); ++e) {
    if (m.EntryPoint(e) >= m.points.size()) {
      ThrowError(path, "entries", "point index out of range (corrupt file)");
    }
  }
  m.near_symmetries = FindNearSymmetries(m.refine_points, m.diameter);
  return m;
}

}  // namespace dlppf
