#include "src/core/mesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <unordered_map>

namespace dlppf {

std::string TriangleMesh::Check() const {
  std::ostringstream err;
  const size_t n = vertices.size();
  if (!normals.empty() && normals.size() != n) err << "normals: " << normals.size() << " for " << n << " vertices";
  else if (!colors.empty() && colors.size() != n) err << "colors: " << colors.size() << " for " << n << " vertices";
  else if (!texcoords.empty() && texcoords.size() != n) err << "texcoords: " << texcoords.size() << " for " << n << " vertices";
  if (!err.str().empty()) return err.str();
  for (size_t i = 0; i < n; ++i) {
    if (!vertices[i].allFinite()) {
      err << "vertex " << i << " has a non-finite coordinate";
      return err.str();
    }
  }
  for (size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (faces[f][k] < 0 || static_cast<size_t>(faces[f][k]) >= n) {
        err << "face " << f << " refers to vertex " << faces[f][k] << ", expected 0.." << n - 1;
        return err.str();
      }
    }
  }
  return "";
}

Aabb ComputeAabb(const std::vector<Eigen::Vector3f>& points) {
  Aabb box;
  if (points.empty()) return box;
  box.min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  box.max = -box.min;
  for (const Eigen::Vector3f& p : points) {
    box.min = box.min.cwiseMin(p.cast<double>());
    box.max = box.max.cwiseMax(p.cast<double>());
  }
  return box;
}

double ComputeDiameter(const std::vector<Eigen::Vector3f>& points) {
  if (points.size() < 2) return 0.0;
  const Eigen::Vector3d c = ComputeAabb(points).Center();
  std::vector<std::pair<double, Eigen::Vector3d>> pts;
  pts.reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3d q = p.cast<double>();
    pts.emplace_back((q - c).norm(), q);
  }
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  double best2 = 0.0, best = 0.0;
  for (size_t i = 1; i < pts.size(); ++i) {
    if (pts[i].first + pts[0].first <= best) break;  // no partner can reach `best` any more
    for (size_t j = 0; j < i; ++j) {
      if (pts[i].first + pts[j].first <= best) break;
      const double d2 = (pts[i].second - pts[j].second).squaredNorm();
      if (d2 > best2) {
        best2 = d2;
        best = std::sqrt(d2);
      }
    }
  }
  return best;
}

namespace {
Eigen::Vector3d FaceCross(const TriangleMesh& m, const Eigen::Vector3i& f) {
  const Eigen::Vector3d a = m.vertices[f[0]].cast<double>();
  return (m.vertices[f[1]].cast<double>() - a).cross(m.vertices[f[2]].cast<double>() - a);
}
}  // namespace

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0.0;
  for (const Eigen::Vector3i& f : mesh.faces) area += 0.5 * FaceCross(mesh, f).norm();
  return area;
}

double SignedVolume(const TriangleMesh& mesh) {
  double v = 0.0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    v += mesh.vertices[f[0]].cast<double>().dot(
        mesh.vertices[f[1]].cast<double>().cross(mesh.vertices[f[2]].cast<double>()));
  }
  return v / 6.0;
}

void ComputeVertexNormals(TriangleMesh* mesh) {
  std::vector<Eigen::Vector3d> acc(mesh->vertices.size(), Eigen::Vector3d::Zero());
  for (const Eigen::Vector3i& f : mesh->faces) {
    const Eigen::Vector3d n = FaceCross(*mesh, f);  // length = 2 * area: area weighting
    for (int k = 0; k < 3; ++k) acc[f[k]] += n;
  }
  mesh->normals.resize(mesh->vertices.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    const double len = acc[i].norm();
    mesh->normals[i] = len > 0 ? Eigen::Vector3f((acc[i] / len).cast<float>()) : Eigen::Vector3f::UnitZ();
  }
}

PointCloud SampleSurfaceUniform(const TriangleMesh& mesh, size_t count, uint64_t seed) {
  PointCloud cloud;
  if (mesh.faces.empty() || count == 0) return cloud;
  std::vector<double> cumulative(mesh.faces.size());
  double total = 0.0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    total += 0.5 * FaceCross(mesh, mesh.faces[f]).norm();
    cumulative[f] = total;
  }
  if (!(total > 0.0)) return cloud;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  cloud.points.reserve(count);
  cloud.normals.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    const double r = uni(rng) * total;
    size_t f = std::lower_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin();
    f = std::min(f, mesh.faces.size() - 1);
    // Uniform point in a triangle: sqrt-warped barycentric coordinates (Osada et al. 2002).
    const double s = std::sqrt(uni(rng)), t = uni(rng);
    const Eigen::Vector3i& fc = mesh.faces[f];
    const Eigen::Vector3d a = mesh.vertices[fc[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[fc[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[fc[2]].cast<double>();
    cloud.points.push_back(((1 - s) * a + s * (1 - t) * b + s * t * c).cast<float>());
    cloud.normals.push_back(FaceCross(mesh, fc).normalized().cast<float>());
  }
  return cloud;
}

WatertightReport CheckWatertight(const TriangleMesh& mesh) {
  WatertightReport r;
  // Directed edge counts keyed by (min, max) with the count of each direction.
  std::unordered_map<uint64_t, std::pair<int, int>> edges;
  edges.reserve(mesh.faces.size() * 2);
  for (const Eigen::Vector3i& f : mesh.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) {
      ++r.degenerate_faces;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = f[k], b = f[(k + 1) % 3];
      const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      auto& e = edges[key];
      (a < b ? e.first : e.second)++;
    }
  }
  for (const auto& kv : edges) {
    const int uses = kv.second.first + kv.second.second;
    if (uses == 1) ++r.boundary_edges;
    else if (uses > 2) ++r.non_manifold_edges;
    else if (kv.second.first != 1) ++r.misoriented_edges;
  }
  std::vector<char> used(mesh.vertices.size(), 0);
  for (const Eigen::Vector3i& f : mesh.faces) used[f[0]] = used[f[1]] = used[f[2]] = 1;
  const int v = static_cast<int>(std::count(used.begin(), used.end(), 1));
  r.euler_characteristic = v - static_cast<int>(edges.size()) + static_cast<int>(mesh.faces.size());
  r.watertight = !mesh.faces.empty() && r.boundary_edges == 0 && r.non_manifold_edges == 0 &&
                 r.misoriented_edges == 0 && r.degenerate_faces == 0;
  return r;
}

TriangleMesh WeldVertices(const TriangleMesh& mesh) {
  TriangleMesh out;
  out.texture_file = mesh.texture_file;
  std::map<std::array<float, 3>, int> index;
  std::vector<int> remap(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3f& p = mesh.vertices[i];
    auto [it, inserted] = index.emplace(std::array<float, 3>{p.x(), p.y(), p.z()},
                                        static_cast<int>(out.vertices.size()));
    if (inserted) {
      out.vertices.push_back(p);
      if (mesh.HasNormals()) out.normals.push_back(mesh.normals[i]);
      if (mesh.HasColors()) out.colors.push_back(mesh.colors[i]);
      if (mesh.HasTexcoords()) out.texcoords.push_back(mesh.texcoords[i]);
    }
    remap[i] = it->second;
  }
  out.faces.reserve(mesh.faces.size());
  for (const Eigen::Vector3i& f : mesh.faces) out.faces.emplace_back(remap[f[0]], remap[f[1]], remap[f[2]]);
  return out;
}

TriangleMesh TransformMesh(const TriangleMesh& mesh, const Pose& T_a_b) {
  TriangleMesh out = mesh;
  const Eigen::Matrix3f R = T_a_b.linear().cast<float>();
  const Eigen::Vector3f t = T_a_b.translation().cast<float>();
  for (Eigen::Vector3f& p : out.vertices) p = R * p + t;
  for (Eigen::Vector3f& n : out.normals) n = R * n;
  return out;
}

}  // namespace dlppf
