#include "src/sim/set_pieces.h"

#include <cmath>

namespace dlppf {
namespace {

// Appends a flat quad a-b-c-d (counter-clockwise seen from outside).
void Quad(TriangleMesh* m, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
          const Eigen::Vector3d& d) {
  const Eigen::Vector3f n = (b - a).cross(c - a).normalized().cast<float>();
  const int i = static_cast<int>(m->vertices.size());
  for (const Eigen::Vector3d* p : {&a, &b, &c, &d}) {
    m->vertices.push_back(p->cast<float>());
    m->normals.push_back(n);
  }
  m->faces.emplace_back(i, i + 1, i + 2);
  m->faces.emplace_back(i, i + 2, i + 3);
}

}  // namespace

TriangleMesh BoxMesh(const Eigen::Vector3d& h) {
  TriangleMesh m;
  auto P = [&](int sx, int sy, int sz) { return Eigen::Vector3d(sx * h.x(), sy * h.y(), sz * h.z()); };
  Quad(&m, P(-1, -1, 1), P(1, -1, 1), P(1, 1, 1), P(-1, 1, 1));      // +z
  Quad(&m, P(-1, -1, -1), P(-1, 1, -1), P(1, 1, -1), P(1, -1, -1));  // -z
  Quad(&m, P(1, -1, -1), P(1, 1, -1), P(1, 1, 1), P(1, -1, 1));      // +x
  Quad(&m, P(-1, -1, -1), P(-1, -1, 1), P(-1, 1, 1), P(-1, 1, -1));  // -x
  Quad(&m, P(-1, 1, -1), P(-1, 1, 1), P(1, 1, 1), P(1, 1, -1));      // +y
  Quad(&m, P(-1, -1, -1), P(1, -1, -1), P(1, -1, 1), P(-1, -1, 1));  // -y
  return m;
}

TriangleMesh CylinderMesh(double r, double height, int segments) {
  TriangleMesh m;
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
  // Caps: a centre vertex and a ring each.
  for (int cap = 0; cap < 2; ++cap) {
    const double z = cap ? height : 0.0;
    const Eigen::Vector3f n = cap ? up : Eigen::Vector3f(-up);
    const int centre = static_cast<int>(m.vertices.size());
    m.vertices.emplace_back(0.0f, 0.0f, static_cast<float>(z));
    m.normals.push_back(n);
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * M_PI * k / segments;
      m.vertices.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)),
                              static_cast<float>(z));
      m.normals.push_back(n);
    }
    for (int k = 0; k < segments; ++k) {
      const int a = centre + 1 + k, b = centre + 1 + (k + 1) % segments;
      if (cap) m.faces.emplace_back(centre, a, b);
      else m.faces.emplace_back(centre, b, a);
    }
  }
  // Side: smooth normals around.
  const int base = static_cast<int>(m.vertices.size());
  for (int k = 0; k < segments; ++k) {
    const double a = 2 * M_PI * k / segments;
    const Eigen::Vector3f n(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0.0f);
    for (double z : {0.0, height}) {
      m.vertices.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)),
                              static_cast<float>(z));
      m.normals.push_back(n);
    }
  }
  for (int k = 0; k < segments; ++k) {
    const int a0 = base + 2 * k, a1 = a0 + 1, b0 = base + 2 * ((k + 1) % segments), b1 = b0 + 1;
    m.faces.emplace_back(a0, b0, b1);
    m.faces.emplace_back(a0, b1, a1);
  }
  return m;
}

}  // namespace dlppf
