// `dlppf objects import`: mesh readers (OBJ, STL binary and ASCII), symmetry detection against shapes
// whose symmetries are known exactly (a box, a square prism, a cylinder, a box with a bump, the
// catalogue's annotated objects) and the eval models' even resampling.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "datasets/objects/catalogue.h"
#include "datasets/objects/import.h"
#include "src/core/error.h"
#include "src/core/kdtree.h"
#include "src/core/mesh_io.h"

namespace dlppf {
namespace {

TriangleMesh Box(const Eigen::Vector3f& size, const Eigen::Vector3f& at = Eigen::Vector3f::Zero()) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back(at + Eigen::Vector3f((i & 1 ? 0.5f : -0.5f) * size.x(), (i & 2 ? 0.5f : -0.5f) * size.y(),
                                              (i & 4 ? 0.5f : -0.5f) * size.z()));
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.emplace_back(t[0], t[1], t[2]);
  return m;
}

TriangleMesh Append(TriangleMesh a, const TriangleMesh& b) {
  const int n = static_cast<int>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const Eigen::Vector3i& f : b.faces) a.faces.emplace_back(f[0] + n, f[1] + n, f[2] + n);
  return a;
}

TriangleMesh Cylinder(float r, float h, int sides) {
  TriangleMesh m;
  for (int k = 0; k < sides; ++k) {
    const float a = 2 * static_cast<float>(M_PI) * k / sides;
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), -h / 2);
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), h / 2);
  }
  m.vertices.emplace_back(0, 0, -h / 2);
  m.vertices.emplace_back(0, 0, h / 2);
  const int bottom = 2 * sides, top = bottom + 1;
  for (int k = 0; k < sides; ++k) {
    const int a = 2 * k, b = 2 * ((k + 1) % sides);
    m.faces.emplace_back(a, b, a + 1);
    m.faces.emplace_back(b, b + 1, a + 1);
    m.faces.emplace_back(bottom, b, a);
    m.faces.emplace_back(top, a + 1, b + 1);
  }
  return m;
}

TEST(MeshIoTest, ObjWithQuadsTexturesAndNegativeIndices) {
  const std::string obj =
      "# a unit square and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
      "f 1/1/1 2/1/1 3/1/1 4/1/1\nv 0 0 1\nf -1 1 2\n";
  const TriangleMesh m = ParseObj(obj, "sq.obj");
  EXPECT_EQ(m.vertices.size(), 5u);
  ASSERT_EQ(m.faces.size(), 3u);
  EXPECT_EQ(m.faces[2], Eigen::Vector3i(4, 0, 1));
  for (const char* bad : {"v 0 0\nf 1 2 3\n", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "v 0 0 0\nf 1 1\n", "v 0 0 0\n",
                          "v 0 nan 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"})
    EXPECT_THROW(ParseObj(bad, "bad.obj"), Error) << bad;
}

TEST(MeshIoTest, StlBinaryAndAsciiGiveTheSameIndexedMesh) {
  const TriangleMesh box = Box({10, 20, 30});
  std::string bin(80, ' ');
  const uint32_t n = static_cast<uint32_t>(box.faces.size());
  bin.append(reinterpret_cast<const char*>(&n), 4);
  std::string ascii = "solid box\n";
  for (const Eigen::Vector3i& f : box.faces) {
    const float normal[3] = {0, 0, 0};
    bin.append(reinterpret_cast<const char*>(normal), 12);
    ascii += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& p = box.vertices[f[k]];
      bin.append(reinterpret_cast<const char*>(p.data()), 12);
      ascii += "   vertex " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
    }
    bin.append(2, '\0');
    ascii += "  endloop\n endfacet\n";
  }
  ascii += "endsolid box\n";
  const TriangleMesh b = ParseStl(bin, "box.stl"), a = ParseStl(ascii, "box_ascii.stl");
  EXPECT_EQ(b.vertices.size(), 8u);
  EXPECT_EQ(b.faces.size(), 12u);
  EXPECT_EQ(a.vertices.size(), 8u);
  EXPECT_EQ(a.faces.size(), 12u);
  EXPECT_THROW(ParseStl(bin.substr(0, bin.size() - 7), "cut.stl"), Error);
  EXPECT_THROW(ParseStl("solid x\n vertex 0 0 0\n vertex 1 0 0\n", "short.stl"), Error);
  EXPECT_THROW(ReadMesh("model.step"), Error);
}

TEST(SymmetryDetectionTest, ShapesWithKnownSymmetries) {
  // A box of three different sides: the three half-turns about its axes, nothing continuous.
  DetectedSymmetries s = DetectSymmetries(Box({100, 60, 40}), 1.0);
  EXPECT_EQ(s.discrete.size(), 3u);
  EXPECT_TRUE(s.continuous.empty());
  for (const Eigen::Matrix4d& T : s.discrete) {
    EXPECT_NEAR((T.topLeftCorner<3, 3>().trace()), -1.0, 1e-6);  // a half turn
    EXPECT_LT((T.topRightCorner<3, 1>().norm()), 0.5);            // about the centre
  }
  // A square prism: D4, 7 rotations besides the identity.
  s = DetectSymmetries(Box({50, 50, 100}), 1.0);
  EXPECT_EQ(s.discrete.size(), 7u);
  EXPECT_TRUE(s.continuous.empty());
  // A cylinder: continuous about its axis (through its centre), the end-to-end flip discrete.
  s = DetectSymmetries(Cylinder(30, 80, 96), 1.0);
  ASSERT_EQ(s.continuous.size(), 1u);
  EXPECT_GT(std::abs(s.continuous[0].axis.z()), 0.999);
  EXPECT_LT(s.continuous[0].offset.norm(), 0.5);
  EXPECT_GE(s.discrete.size(), 1u);
  // A box with a bump on one face: nothing.
  s = DetectSymmetries(Append(Box({100, 60, 40}), Box({10, 10, 10}, {30, 10, 25})), 1.0);
  EXPECT_TRUE(s.discrete.empty());
  EXPECT_TRUE(s.continuous.empty());
}

// The catalogue's annotated symmetries are exact ones; its tell-tale features (flaps, an embossing,
// 1.5 mm and more) break the near ones at a tolerance finer than they are.
TEST(SymmetryDetectionTest, AgreesWithTheCataloguesAnnotations) {
  for (const CatalogueEntry& e : Catalogue()) {
    const ObjectModel m = BuildCatalogueObject(e.obj_id, 2.0);
    const DetectedSymmetries s = DetectSymmetries(m.mesh, 0.5);
    EXPECT_EQ(s.continuous.size(), e.symmetries_continuous.size()) << e.name;
    EXPECT_EQ(s.discrete.size(), e.symmetries_discrete.size()) << e.name;
  }
}

TEST(EvalResamplingTest, VerticesSpreadEvenlyOverTheSurface) {
  const TriangleMesh box = Box({100, 60, 40});
  const double spacing = 2.0;
  const TriangleMesh r = ResampleForEval(box, spacing);
  const double expected = SurfaceArea(box) / (spacing * spacing);
  EXPECT_GT(r.vertices.size(), 0.3 * expected);
  EXPECT_LT(r.vertices.size(), 3.0 * expected);
  const KdTree3 tree(r.vertices);
  const PointCloud samples = SampleSurfaceUniform(box, 5000, 3);
  for (const Eigen::Vector3f& p : samples.points) EXPECT_LT(std::sqrt(tree.Nearest(p).squared_distance), 2.0 * spacing);
  EXPECT_THROW(ResampleForEval(box, 0.0), Error);
}

}  // namespace
}  // namespace dlppf
