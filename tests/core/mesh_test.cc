#include "src/core/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace dlppf {
namespace {

// Axis-aligned cube [-a, a]^3, 8 vertices, 12 triangles, counter-clockwise seen from outside.
TriangleMesh Cube(float a) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? a : -a, i & 2 ? a : -a, i & 4 ? a : -a);
  // Quads (outward CCW), each split along its first diagonal.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6},   // z = -a, z = +a
                           {0, 1, 5, 4}, {2, 6, 7, 3},   // y = -a, y = +a
                           {0, 4, 6, 2}, {1, 3, 7, 5}};  // x = -a, x = +a
  for (const auto& q : quads) {
    m.faces.emplace_back(q[0], q[1], q[2]);
    m.faces.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

// Regular octahedron with vertices at +-e_i.
TriangleMesh Octahedron() {
  TriangleMesh m;
  m.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int sx : {0, 1})
    for (int sy : {2, 3})
      for (int sz : {4, 5}) {
        Eigen::Vector3i f(sx, sy, sz);
        const Eigen::Vector3f a = m.vertices[sx], b = m.vertices[sy], c = m.vertices[sz];
        if ((b - a).cross(c - a).dot(a + b + c) < 0) std::swap(f[1], f[2]);  // outward
        m.faces.push_back(f);
      }
  return m;
}

double BruteForceDiameter(const std::vector<Eigen::Vector3f>& pts) {
  double best = 0.0;
  for (size_t i = 0; i < pts.size(); ++i)
    for (size_t j = i + 1; j < pts.size(); ++j)
      best = std::max(best, (pts[i].cast<double>() - pts[j].cast<double>()).norm());
  return best;
}

TEST(MeshTest, CubeAreaVolumeAndTopology) {
  const TriangleMesh cube = Cube(5.0f);
  EXPECT_EQ(cube.Check(), "");
  EXPECT_NEAR(SurfaceArea(cube), 6 * 10.0 * 10.0, 1e-9);
  EXPECT_NEAR(SignedVolume(cube), 1000.0, 1e-9);
  const WatertightReport r = CheckWatertight(cube);
  EXPECT_TRUE(r.watertight);
  EXPECT_EQ(r.boundary_edges, 0);
  EXPECT_EQ(r.non_manifold_edges, 0);
  EXPECT_EQ(r.misoriented_edges, 0);
  EXPECT_EQ(r.degenerate_faces, 0);
  EXPECT_EQ(r.euler_characteristic, 2);  // 8 - 18 + 12
}

TEST(MeshTest, VolumeIsTranslationInvariantAndSignedByOrientation) {
  TriangleMesh cube = Cube(2.0f);
  const Pose T =
      MakePose(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(),
               Eigen::Vector3d(100, -50, 30));
  EXPECT_NEAR(SignedVolume(TransformMesh(cube, T)), 64.0, 1e-3);
  EXPECT_NEAR(SurfaceArea(TransformMesh(cube, T)), 96.0, 1e-3);
  for (Eigen::Vector3i& f : cube.faces) std::swap(f[1], f[2]);
  EXPECT_NEAR(SignedVolume(cube), -64.0, 1e-9);
  EXPECT_TRUE(CheckWatertight(cube).watertight);  // consistently (inward) oriented is still closed
}

TEST(MeshTest, OpenCubeIsNotWatertight) {
  // Without one triangle: its three edges are now used once.
  TriangleMesh one = Cube(1.0f);
  one.faces.pop_back();
  WatertightReport r = CheckWatertight(one);
  EXPECT_FALSE(r.watertight);
  EXPECT_EQ(r.boundary_edges, 3);
  EXPECT_EQ(r.euler_characteristic, 8 - 18 + 11);
  // Without a whole square side (two triangles): the shared diagonal disappears, the 4 sides
  // remain.
  TriangleMesh side = Cube(1.0f);
  side.faces.resize(10);
  r = CheckWatertight(side);
  EXPECT_FALSE(r.watertight);
  EXPECT_EQ(r.boundary_edges, 4);
  EXPECT_EQ(r.euler_characteristic, 8 - 17 + 10);  // a disc: 1
}

TEST(MeshTest, WatertightDetectsFlipsDuplicatesAndDegenerates) {
  TriangleMesh flipped = Cube(1.0f);
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);
  WatertightReport r = CheckWatertight(flipped);
  EXPECT_FALSE(r.watertight);
  EXPECT_EQ(r.misoriented_edges, 3);
  EXPECT_EQ(r.boundary_edges, 0);

  TriangleMesh duplicated = Cube(1.0f);
  duplicated.faces.push_back(duplicated.faces[0]);
  r = CheckWatertight(duplicated);
  EXPECT_FALSE(r.watertight);
  EXPECT_EQ(r.non_manifold_edges, 3);

  TriangleMesh degenerate = Cube(1.0f);
  degenerate.faces.emplace_back(0, 0, 1);
  r = CheckWatertight(degenerate);
  EXPECT_FALSE(r.watertight);
  EXPECT_EQ(r.degenerate_faces, 1);

  EXPECT_FALSE(CheckWatertight(TriangleMesh()).watertight);
}

TEST(MeshTest, WeldVerticesClosesAFaceSoup) {
  // The cube with every triangle owning its own three vertices (as many PLY exporters write it).
  const TriangleMesh cube = Cube(3.0f);
  TriangleMesh soup;
  for (const Eigen::Vector3i& f : cube.faces) {
    const int base = static_cast<int>(soup.vertices.size());
    for (int k = 0; k < 3; ++k) {
      soup.vertices.push_back(cube.vertices[f[k]]);
      soup.colors.push_back({{static_cast<uint8_t>(f[k]), 0, 0}});
    }
    soup.faces.emplace_back(base, base + 1, base + 2);
  }
  EXPECT_EQ(CheckWatertight(soup).boundary_edges, 36);
  const TriangleMesh welded = WeldVertices(soup);
  EXPECT_EQ(welded.vertices.size(), 8u);
  EXPECT_EQ(welded.colors.size(), 8u);
  EXPECT_EQ(welded.faces.size(), 12u);
  EXPECT_EQ(welded.Check(), "");
  EXPECT_TRUE(CheckWatertight(welded).watertight);
  EXPECT_NEAR(SignedVolume(welded), 216.0, 1e-6);
  // Attributes of the first occurrence follow the vertex.
  for (size_t i = 0; i < welded.vertices.size(); ++i) {
    const int original = welded.colors[i][0];
    EXPECT_EQ(welded.vertices[i], cube.vertices[original]);
  }
}

TEST(MeshTest, VertexNormalsOfOctahedronPointAlongAxes) {
  TriangleMesh m = Octahedron();
  ASSERT_TRUE(CheckWatertight(m).watertight);
  EXPECT_NEAR(SignedVolume(m), 4.0 / 3.0, 1e-6);
  EXPECT_NEAR(SurfaceArea(m), 4.0 * std::sqrt(3.0), 1e-6);
  ComputeVertexNormals(&m);
  ASSERT_EQ(m.normals.size(), m.vertices.size());
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    EXPECT_LT((m.normals[i] - m.vertices[i]).norm(), 1e-6f)
        << i;  // unit vertex = its outward normal
  }
}

TEST(MeshTest, AabbAndCenter) {
  const std::vector<Eigen::Vector3f> pts = {{1, -2, 3}, {-4, 5, 0.5f}, {2, 0, -6}};
  const Aabb box = ComputeAabb(pts);
  EXPECT_EQ(box.min, Eigen::Vector3d(-4, -2, -6));
  EXPECT_EQ(box.max, Eigen::Vector3d(2, 5, 3));
  EXPECT_EQ(box.Size(), Eigen::Vector3d(6, 7, 9));
  EXPECT_EQ(box.Center(), Eigen::Vector3d(-1, 1.5, -1.5));
  const Aabb empty = ComputeAabb({});
  EXPECT_EQ(empty.Size(), Eigen::Vector3d::Zero());
}

TEST(MeshTest, DiameterEqualsBruteForce) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 8; ++trial) {
    std::normal_distribution<float> g(0.0f, 1.0f);
    std::uniform_real_distribution<float> scale(1.0f, 100.0f);
    const Eigen::Vector3f s(scale(rng), scale(rng), scale(rng));
    std::vector<Eigen::Vector3f> pts;
    const int n = 300 + 100 * trial;
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3f p(g(rng), g(rng), g(rng));
      if (trial % 2) p.normalize();  // many near-ties on an ellipsoid
      pts.push_back(p.cwiseProduct(s) + Eigen::Vector3f(500, -20, 3));
    }
    EXPECT_NEAR(ComputeDiameter(pts), BruteForceDiameter(pts), 1e-9) << "trial " << trial;
  }
}

TEST(MeshTest, DiameterEdgeCases) {
  EXPECT_EQ(ComputeDiameter({}), 0.0);
  EXPECT_EQ(ComputeDiameter({{1, 2, 3}}), 0.0);
  EXPECT_NEAR(ComputeDiameter({{0, 0, 0}, {3, 4, 0}}), 5.0, 1e-12);
  EXPECT_EQ(ComputeDiameter(std::vector<Eigen::Vector3f>(10, Eigen::Vector3f(7, 7, 7))), 0.0);
  EXPECT_NEAR(ComputeDiameter(Cube(1.0f).vertices), 2.0 * std::sqrt(3.0), 1e-6);  // space diagonal
  // The farthest pair need not involve the point farthest from the box centre.
  const std::vector<Eigen::Vector3f> tricky = {{0, 0, 0}, {10, 0, 0}, {5, 6, 0}, {5, -6.5f, 0}};
  EXPECT_NEAR(ComputeDiameter(tricky), BruteForceDiameter(tricky), 1e-9);
}

TEST(MeshTest, SampleSurfaceUniformIsDeterministicAndOnTheSurface) {
  const float a = 10.0f;
  const TriangleMesh cube = Cube(a);
  const PointCloud s1 = SampleSurfaceUniform(cube, 6000, 123);
  const PointCloud s2 = SampleSurfaceUniform(cube, 6000, 123);
  const PointCloud s3 = SampleSurfaceUniform(cube, 6000, 124);
  ASSERT_EQ(s1.size(), 6000u);
  ASSERT_EQ(s1.normals.size(), 6000u);
  EXPECT_EQ(s1.points, s2.points);
  EXPECT_EQ(s1.normals, s2.normals);
  EXPECT_NE(s1.points, s3.points);
  int per_side[6] = {0, 0, 0, 0, 0, 0};
  for (size_t i = 0; i < s1.size(); ++i) {
    const Eigen::Vector3f& p = s1.points[i];
    const Eigen::Vector3f& n = s1.normals[i];
    int axis;
    const float m = p.cwiseAbs().maxCoeff(&axis);
    ASSERT_NEAR(m, a, 1e-4f) << "point " << i << " is not on the cube's surface";
    EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);
    // The normal is the outward face normal of the side the point lies on.
    const float sign = p[axis] > 0 ? 1.0f : -1.0f;
    EXPECT_NEAR(n[axis], sign, 1e-5f) << i;
    per_side[2 * axis + (sign > 0)]++;
  }
  // Area-proportional: each side gets 1000 +- 5 sigma (sigma ~ 29).
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(per_side[k], 1000, 145) << "side " << k;
  // Uniform within a side: the mean of a coordinate along a side is ~0.
  double mean_x_on_top = 0.0;
  int top = 0;
  for (const Eigen::Vector3f& p : s1.points) {
    if (p.z() > a - 1e-4f) {
      mean_x_on_top += p.x();
      ++top;
    }
  }
  EXPECT_NEAR(mean_x_on_top / top, 0.0, 1.0);
}

TEST(MeshTest, SampleSurfaceOfEmptyMeshIsEmpty) {
  EXPECT_TRUE(SampleSurfaceUniform(TriangleMesh(), 100, 1).empty());
  EXPECT_TRUE(SampleSurfaceUniform(Cube(1.0f), 0, 1).empty());
}

TEST(MeshTest, CheckReportsInconsistencies) {
  TriangleMesh m = Cube(1.0f);
  m.normals.resize(3);
  EXPECT_NE(m.Check().find("normals"), std::string::npos);
  m = Cube(1.0f);
  m.faces.emplace_back(0, 1, 8);
  EXPECT_NE(m.Check().find("face 12"), std::string::npos) << m.Check();
  m = Cube(1.0f);
  m.vertices[2].y() = std::numeric_limits<float>::infinity();
  EXPECT_NE(m.Check().find("vertex 2"), std::string::npos) << m.Check();
  m = Cube(1.0f);
  m.texcoords.resize(9);
  EXPECT_NE(m.Check().find("texcoords"), std::string::npos);
}

TEST(MeshTest, TransformMeshRotatesNormals) {
  TriangleMesh m = Octahedron();
  ComputeVertexNormals(&m);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const TriangleMesh t = TransformMesh(m, MakePose(R, Eigen::Vector3d(0, 0, 10)));
  EXPECT_LT((t.vertices[0] - Eigen::Vector3f(0, 1, 10)).norm(), 1e-6f);
  EXPECT_LT((t.normals[0] - Eigen::Vector3f(0, 1, 0)).norm(), 1e-6f);
  EXPECT_EQ(t.faces, m.faces);
}

}  // namespace
}  // namespace dlppf
