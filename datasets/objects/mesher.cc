#include "datasets/objects/mesher.h"

#include <array>
#include <cmath>
#include <unordered_map>

#include "src/core/error.h"

namespace dlppf {

std::string MesherOptions::Check() const {
  if (!(cell_size > 0.0) || !std::isfinite(cell_size)) return "cell_size must be positive";
  return "";
}

TriangleMesh MeshSdf(const sdf::Node& field, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                     const MesherOptions& opt) {
  const std::string err = opt.Check();
  if (!err.empty()) ThrowError("", "MesherOptions", err);
  const double h = opt.cell_size;
  const Eigen::Vector3i n = ((hi - lo) / h).array().ceil().cast<int>() + 1;
  const long long total = static_cast<long long>(n.x()) * n.y() * n.z();
  if (n.minCoeff() < 2 || total > (1LL << 26)) ThrowError("", "MeshSdf", "grid too small or too large");
  auto index = [&](int x, int y, int z) { return (static_cast<long long>(z) * n.y() + y) * n.x() + x; };
  auto pos = [&](int x, int y, int z) { return Eigen::Vector3d(lo.x() + x * h, lo.y() + y * h, lo.z() + z * h); };

  // Field values on the grid; exact zeros are nudged outside so no vertex sits on a grid point.
  std::vector<float> value(static_cast<size_t>(total));
  for (int z = 0; z < n.z(); ++z) {
    for (int y = 0; y < n.y(); ++y) {
      for (int x = 0; x < n.x(); ++x) {
        double d = field.Eval(pos(x, y, z)).d;
        if (d == 0.0) d = 1e-9;
        const bool boundary = x == 0 || y == 0 || z == 0 || x == n.x() - 1 || y == n.y() - 1 || z == n.z() - 1;
        if (boundary && d < 0) ThrowError("", "MeshSdf", "the surface reaches the grid boundary; enlarge the bounds");
        value[index(x, y, z)] = static_cast<float>(d);
      }
    }
  }

  TriangleMesh mesh;
  std::unordered_map<uint64_t, int> edge_vertex;  // grid edge key (min, max) -> vertex id
  edge_vertex.reserve(1 << 16);
  // The vertex where the field crosses zero on the grid edge between points ia and ib.
  auto vertex_on_edge = [&](long long ia, long long ib, const Eigen::Vector3d& pa, const Eigen::Vector3d& pb) {
    const uint64_t key = ia < ib ? (static_cast<uint64_t>(ia) << 32) | static_cast<uint64_t>(ib)
                                 : (static_cast<uint64_t>(ib) << 32) | static_cast<uint64_t>(ia);
    auto it = edge_vertex.find(key);
    if (it != edge_vertex.end()) return it->second;
    const double va = value[ia], vb = value[ib];
    const double t = va / (va - vb);
    const Eigen::Vector3d p = pa + t * (pb - pa);
    const int id = static_cast<int>(mesh.vertices.size());
    mesh.vertices.push_back(p.cast<float>());
    edge_vertex.emplace(key, id);
    return id;
  };
  // Cube corner c (bits x, y, z) -> offset; the six tetrahedra of the Kuhn split share corners 0 and 7.
  static const int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                  {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
  for (int z = 0; z + 1 < n.z(); ++z) {
    for (int y = 0; y + 1 < n.y(); ++y) {
      for (int x = 0; x + 1 < n.x(); ++x) {
        long long ids[8];
        Eigen::Vector3d ps[8];
        int inside = 0;
        for (int c = 0; c < 8; ++c) {
          const int cx = x + (c & 1), cy = y + ((c >> 1) & 1), cz = z + ((c >> 2) & 1);
          ids[c] = index(cx, cy, cz);
          ps[c] = pos(cx, cy, cz);
          inside += value[ids[c]] < 0;
        }
        if (inside == 0 || inside == 8) continue;
        for (const auto& tet : kTets) {
          int in[4], out[4], ni = 0, no = 0;
          for (int k = 0; k < 4; ++k) {
            if (value[ids[tet[k]]] < 0) in[ni++] = tet[k];
            else out[no++] = tet[k];
          }
          if (ni == 0 || no == 0) continue;
          // Orientation from the tetrahedron's exact grid geometry (never from the interpolated
          // vertices, which can be nearly degenerate): the surface normal points from the inside
          // corners to the outside ones.
          auto det = [&](int a, int b, int c, int o) {
            return (ps[a] - ps[o]).dot((ps[b] - ps[o]).cross(ps[c] - ps[o]));
          };
          auto emit = [&](int a, int b, int c, bool flip) {
            if (flip) std::swap(b, c);
            mesh.faces.emplace_back(a, b, c);
          };
          auto ev = [&](int a, int b) { return vertex_on_edge(ids[a], ids[b], ps[a], ps[b]); };
          if (ni == 1 || no == 1) {
            // Triangle on the edges lone -> others[k]; outward is away from an inside lone corner and
            // towards an outside one: n . (p0 - lone) has the sign of det(o0 - l, o1 - l, o2 - l).
            const int lone = ni == 1 ? in[0] : out[0];
            const int* others = ni == 1 ? out : in;
            const double d = det(others[0], others[1], others[2], lone);
            emit(ev(lone, others[0]), ev(lone, others[1]), ev(lone, others[2]), ni == 1 ? d < 0 : d > 0);
          } else {
            // Quad on the edges in0-out0, in0-out1, in1-out1, in1-out0 (a cycle), split in two; this
            // order faces outwards when det(in1 - in0, out0 - in0, out1 - in0) > 0.
            const int q0 = ev(in[0], out[0]), q1 = ev(in[0], out[1]), q2 = ev(in[1], out[1]), q3 = ev(in[1], out[0]);
            const bool flip = det(in[1], out[0], out[1], in[0]) < 0;
            emit(q0, q1, q2, flip);
            emit(q0, q2, q3, flip);
          }
        }
      }
    }
  }
  // Normals from the field's gradient, colours from the nearest part.
  mesh.normals.resize(mesh.vertices.size());
  mesh.colors.resize(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p = mesh.vertices[i].cast<double>();
    mesh.normals[i] = sdf::Normal(field, p, 0.25 * h).cast<float>();
    const Eigen::Vector3d c = field.Eval(p).color.cwiseMax(0.0).cwiseMin(1.0) * 255.0;
    mesh.colors[i] = {static_cast<uint8_t>(std::lround(c.x())), static_cast<uint8_t>(std::lround(c.y())),
                      static_cast<uint8_t>(std::lround(c.z()))};
  }
  return mesh;
}

}  // namespace dlppf
