#include "datasets/objects/import.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <tuple>

#include "datasets/model_info.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/kdtree.h"
#include "src/core/mesh_io.h"
#include "src/core/ply.h"

namespace dlppf {
namespace fs = std::filesystem;

namespace {

Eigen::Matrix3d Rotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

// The closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// The mesh's triangles split until no edge exceeds `max_edge` (midpoints shared along split edges).
std::vector<Eigen::Vector3i> SplitLongEdges(std::vector<Eigen::Vector3f>* v, std::vector<Eigen::Vector3i> todo,
                                            float max_edge) {
  std::map<std::pair<int, int>, int> midpoint;
  auto mid = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    const auto it = midpoint.find(key);
    if (it != midpoint.end()) return it->second;
    v->push_back(0.5f * ((*v)[a] + (*v)[b]));
    return midpoint[key] = static_cast<int>(v->size()) - 1;
  };
  std::vector<Eigen::Vector3i> done;
  const size_t cap = 4000000;
  while (!todo.empty()) {
    const Eigen::Vector3i f = todo.back();
    todo.pop_back();
    const std::vector<Eigen::Vector3f>& p = *v;
    const float e = std::max({(p[f[0]] - p[f[1]]).norm(), (p[f[1]] - p[f[2]]).norm(), (p[f[2]] - p[f[0]]).norm()});
    if (e <= max_edge) {
      done.push_back(f);
      continue;
    }
    if (todo.size() + done.size() > cap)
      ThrowError("", "mesh", "splitting its triangles to " + std::to_string(max_edge) + " mm gives over 4 million: choose a coarser spacing");
    const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
    todo.emplace_back(f[0], ab, ca);
    todo.emplace_back(ab, f[1], bc);
    todo.emplace_back(ca, bc, f[2]);
    todo.emplace_back(ab, bc, ca);
  }
  return done;
}

// Whether R about c maps the surface onto itself: every sample's image within the tolerance of the
// surface (exact point-to-triangle distances), a maximum as BOP's MSSD takes it, so that a feature
// larger than the tolerance that tells the poses apart (a flap, an embossing) breaks the symmetry.
struct SymmetryTest {
  std::vector<Eigen::Vector3f> samples, vertices;
  std::vector<Eigen::Vector3i> faces;  // split to edges <= max_edge
  std::unique_ptr<KdTree3> centroids;
  Eigen::Vector3d centre;
  double tolerance = 0.0, max_edge = 0.0;
  bool Holds(const Eigen::Matrix3d& R) const {
    for (const Eigen::Vector3f& s : samples) {
      const Eigen::Vector3d p = R * (s.cast<double>() - centre) + centre;
      bool near = false;
      // A point within the tolerance of a triangle is within tolerance + its longest edge of its centroid.
      for (const Neighbour& nb : centroids->Radius(p.cast<float>(), static_cast<float>(tolerance + max_edge), false)) {
        const Eigen::Vector3i& f = faces[nb.index];
        const Eigen::Vector3d q = ClosestOnTriangle(p, vertices[f[0]].cast<double>(), vertices[f[1]].cast<double>(),
                                                    vertices[f[2]].cast<double>());
        if ((q - p).norm() <= tolerance) {
          near = true;
          break;
        }
      }
      if (!near) return false;
    }
    return true;
  }
};

bool SameRotation(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return (a - b).norm() < 1e-6; }

}  // namespace

DetectedSymmetries DetectSymmetries(const TriangleMesh& mesh, double tolerance_mm, uint64_t seed) {
  if (!(tolerance_mm > 0)) ThrowError("", "symmetry tolerance", "must be positive");
  // Queries: surface samples; the reference: the mesh itself, its triangles split to edges of at most
  // twice the tolerance (so that few lie within reach of a query), found by their centroids.
  const PointCloud cloud = SampleSurfaceUniform(mesh, 3000, seed);
  SymmetryTest test;
  test.samples = cloud.points;
  test.tolerance = tolerance_mm;
  test.max_edge = std::max(2.0 * tolerance_mm, 0.5);
  test.vertices = mesh.vertices;
  test.faces = SplitLongEdges(&test.vertices, mesh.faces, static_cast<float>(test.max_edge));
  std::vector<Eigen::Vector3f> centroids;
  for (const Eigen::Vector3i& f : test.faces)
    centroids.push_back((test.vertices[f[0]] + test.vertices[f[1]] + test.vertices[f[2]]) / 3.0f);
  test.centroids = std::make_unique<KdTree3>(centroids);
  // The surface's centroid and second moment, exactly (per triangle: its area times its centroid, and
  // A / 12 (s s^T + a a^T + b b^T + d d^T) with s = a + b + d): every symmetry fixes the centroid and
  // maps the moment's principal axes onto each other.
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  double area = 0.0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>(), b = mesh.vertices[f[1]].cast<double>(),
                          d = mesh.vertices[f[2]].cast<double>();
    const double w = 0.5 * (b - a).cross(d - a).norm();
    const Eigen::Vector3d s = a + b + d;
    c += w * s / 3.0;
    second += w / 12.0 * (s * s.transpose() + a * a.transpose() + b * b.transpose() + d * d.transpose());
    area += w;
  }
  if (!(area > 0)) ThrowError("", "mesh", "has no surface area");
  c /= area;
  test.centre = c;
  const Eigen::Matrix3d cov = second / area - c * c.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Matrix3d axes = eig.eigenvectors();
  DetectedSymmetries out;
  std::vector<Eigen::Matrix3d> rotations;
  auto add = [&](const Eigen::Matrix3d& R) {
    if (SameRotation(R, Eigen::Matrix3d::Identity())) return;
    for (const Eigen::Matrix3d& r : rotations)
      if (SameRotation(r, R)) return;
    rotations.push_back(R);
  };
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d a = axes.col(i);
    const Eigen::Vector3d u = axes.col((i + 1) % 3);
    // Continuous: three angles with no common period hold.
    if (test.Holds(Rotation(a, 2 * M_PI * 0.11)) && test.Holds(Rotation(a, 2 * M_PI * 0.27)) &&
        test.Holds(Rotation(a, 2 * M_PI * 0.43))) {
      ContinuousSymmetry s;
      s.axis = a.z() < 0 ? Eigen::Vector3d(-a) : a;
      s.offset = c;
      out.continuous.push_back(s);
      for (int j = 0; j < 12; ++j) {  // end-to-end flips
        const Eigen::Vector3d f = Rotation(a, M_PI * j / 12) * u;
        if (test.Holds(Rotation(f, M_PI))) add(Rotation(f, M_PI));
      }
      continue;
    }
    for (int order = 6; order >= 2; --order) {
      if (!test.Holds(Rotation(a, 2 * M_PI / order))) continue;
      for (int k = 1; k < order; ++k) add(Rotation(a, 2 * M_PI * k / order));
      // About an n >= 3 axis the principal axes across it are arbitrary: a flip is searched at every
      // half degree, and the n - 1 others follow from the first found (pi / n apart).
      if (order >= 3)
        for (int j = 0; j < 360; ++j) {
          const Eigen::Vector3d f = Rotation(a, M_PI * j / 360) * u;
          if (!test.Holds(Rotation(f, M_PI))) continue;
          for (int k = 0; k < order; ++k) add(Rotation(Rotation(a, M_PI * k / order) * f, M_PI));
          break;
        }
      break;
    }
  }
  // Closed under composition (a continuous symmetry's discrete companions are its flips only).
  if (out.continuous.empty()) {
    for (size_t grown = 1; grown && rotations.size() < 60;) {
      grown = 0;
      const std::vector<Eigen::Matrix3d> now = rotations;
      for (const Eigen::Matrix3d& a : now)
        for (const Eigen::Matrix3d& b : now) {
          const size_t before = rotations.size();
          add(a * b);
          grown += rotations.size() - before;
        }
    }
  }
  for (const Eigen::Matrix3d& R : rotations) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = R;
    T.topRightCorner<3, 1>() = c - R * c;
    out.discrete.push_back(T);
  }
  return out;
}

TriangleMesh ResampleForEval(const TriangleMesh& mesh, double spacing) {
  if (!(spacing > 0)) ThrowError("", "eval spacing", "must be positive");
  std::vector<Eigen::Vector3f> v = mesh.vertices;
  const float s = static_cast<float>(spacing);
  const std::vector<Eigen::Vector3i> done = SplitLongEdges(&v, mesh.faces, s);
  // One vertex per grid cell of the spacing (their mean), faces remapped, degenerate ones dropped.
  std::map<std::tuple<long, long, long>, int> cell_of;
  std::vector<Eigen::Vector3d> sum;
  std::vector<int> count, id(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    const auto key = std::make_tuple(std::lround(std::floor(v[i].x() / s)), std::lround(std::floor(v[i].y() / s)),
                                     std::lround(std::floor(v[i].z() / s)));
    const auto [it, added] = cell_of.emplace(key, static_cast<int>(sum.size()));
    if (added) sum.emplace_back(Eigen::Vector3d::Zero()), count.push_back(0);
    sum[it->second] += v[i].cast<double>();
    ++count[it->second];
    id[i] = it->second;
  }
  TriangleMesh out;
  for (size_t k = 0; k < sum.size(); ++k) out.vertices.push_back((sum[k] / count[k]).cast<float>());
  for (const Eigen::Vector3i& f : done) {
    const Eigen::Vector3i g(id[f[0]], id[f[1]], id[f[2]]);
    if (g[0] != g[1] && g[1] != g[2] && g[0] != g[2]) out.faces.push_back(g);
  }
  return out;
}

std::string ImportOptions::Check() const {
  if (!(units_to_mm > 0 && std::isfinite(units_to_mm))) return "the mesh units are required (mm, cm, m or in)";
  if (!(symmetry_tolerance_mm >= 0 && std::isfinite(symmetry_tolerance_mm))) return "the symmetry tolerance must be >= 0 mm";
  if (!(eval_spacing_mm >= 0.1 && eval_spacing_mm <= 50)) return "the eval spacing must be in [0.1, 50] mm";
  return "";
}

ImportedObject ImportObject(const std::string& path, int obj_id, const ImportOptions& o) {
  if (const std::string e = o.Check(); !e.empty()) ThrowError(path, "import options", e);
  if (obj_id < 1 || obj_id > 999999) ThrowError(path, "obj_id", "must be in 1..999999");
  ImportedObject r;
  r.obj_id = obj_id;
  r.source = path;
  r.name = fs::path(path).stem().string();
  TriangleMesh m = ReadMesh(path);
  for (Eigen::Vector3f& p : m.vertices) p *= static_cast<float>(o.units_to_mm);
  m.normals.clear();
  m.colors.clear();
  m.texcoords.clear();
  m.texture_file.clear();
  // Long edges split (to 5 mm): a CAD mesh's large triangles have no vertices inside, and PPF's model
  // and the grasp widths read vertices. The surface is unchanged.
  m = WeldVertices(m);
  r.mesh.vertices = m.vertices;
  r.mesh.faces = SplitLongEdges(&r.mesh.vertices, m.faces, 5.0f);
  const Aabb box = ComputeAabb(r.mesh.vertices);
  const Eigen::Vector3d size = box.Size();
  if (!(size.minCoeff() > 0.5) || size.maxCoeff() > 5000)
    ThrowError(path, "size", "the mesh spans " + std::to_string(size.x()) + " x " + std::to_string(size.y()) + " x " +
                                 std::to_string(size.z()) + " mm: check --units (an object is 0.5 mm to 5 m)");
  const double diameter = ComputeDiameter(r.mesh.vertices);
  r.symmetry_tolerance_mm = o.symmetry_tolerance_mm > 0 ? o.symmetry_tolerance_mm : 0.01 * diameter;
  const DetectedSymmetries s = DetectSymmetries(r.mesh, r.symmetry_tolerance_mm, static_cast<uint64_t>(obj_id));
  r.info = ComputeModelInfo(r.mesh, s.discrete, s.continuous);
  r.eval_mesh = ResampleForEval(r.mesh, o.eval_spacing_mm);
  r.eval_info = ComputeModelInfo(r.eval_mesh, s.discrete, s.continuous);
  return r;
}

void WriteImportedObjects(const std::string& dir, const std::vector<ImportedObject>& objects, double units_to_mm) {
  if (fs::exists(dir)) ThrowError(dir, "--out", "exists already: choose a new folder");
  const std::string work = fs::path(dir).lexically_normal().string() + ".partial";
  std::error_code ec;
  fs::remove_all(work, ec);
  try {
    MakeDirectories(work + "/models");
    MakeDirectories(work + "/models_eval");
    ModelsInfo info, eval_info;
    nlohmann::json list = nlohmann::json::array();
    char name[32];
    for (const ImportedObject& o : objects) {
      std::snprintf(name, sizeof(name), "obj_%06d.ply", o.obj_id);
      WritePly(work + "/models/" + name, o.mesh);
      WritePly(work + "/models_eval/" + name, o.eval_mesh);
      info[o.obj_id] = o.info;
      eval_info[o.obj_id] = o.eval_info;
      list.push_back({{"obj_id", o.obj_id},
                      {"name", o.name},
                      {"source", o.source},
                      {"symmetry_tolerance_mm", o.symmetry_tolerance_mm},
                      {"symmetries_discrete", o.info.symmetries_discrete.size()},
                      {"symmetries_continuous", o.info.symmetries_continuous.size()}});
    }
    WriteModelsInfo(work + "/models/models_info.json", info);
    WriteModelsInfo(work + "/models_eval/models_info.json", eval_info);
    WriteFileAtomic(work + "/objects.json",
                    nlohmann::json({{"format", "dlppf-objects-1"},
                                    {"units_to_mm", units_to_mm},
                                    {"note", "symmetries detected from the geometry; edit models*/models_info.json to change them"},
                                    {"objects", list}})
                            .dump(1) +
                        "\n");
    fs::rename(work, dir);
  } catch (...) {
    fs::remove_all(work, ec);
    throw;
  }
}

}  // namespace dlppf
