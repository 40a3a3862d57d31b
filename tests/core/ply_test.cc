#include "src/core/ply.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <string>

#include "src/core/error.h"
#include "tests/core/test_util.h"

namespace dlppf {
namespace {

// A tetrahedron with every attribute the writer supports.
TriangleMesh FullMesh() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {10.5f, 0, 0}, {0, -20.25f, 0}, {0.1f, 0.2f, 1e-7f}};
  m.normals = {{0, 0, -1}, {1, 0, 0}, {0, -1, 0}, {0.57735f, 0.57735f, 0.57735f}};
  m.colors = {{{255, 0, 0}}, {{0, 255, 0}}, {{0, 0, 255}}, {{12, 34, 56}}};
  m.texcoords = {{0, 0}, {1, 0}, {0, 1}, {0.333333f, 0.9f}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  m.texture_file = "obj_000001.png";
  return m;
}

void ExpectSameMesh(const TriangleMesh& a, const TriangleMesh& b) {
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.texcoords, b.texcoords);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.texture_file, b.texture_file);
}

template <typename T>
void Put(std::string* out, T v, bool big_endian) {
  char buf[sizeof(T)];
  std::memcpy(buf, &v, sizeof(T));
  if (big_endian) std::reverse(buf, buf + sizeof(T));
  out->append(buf, sizeof(T));
}

class PlyRoundTripTest : public ::testing::TestWithParam<PlyFormat> {};

TEST_P(PlyRoundTripTest, AllAttributesSurviveExactly) {
  const TriangleMesh mesh = FullMesh();
  const std::string bytes = SerializePly(mesh, GetParam());
  ExpectSameMesh(ParsePly(bytes, "mem.ply"), mesh);
  // Through a file, too.
  const std::string path = testing_util::MakeTempDir() + "/sub/mesh.ply";
  WritePly(path, mesh, GetParam());
  ExpectSameMesh(ReadPly(path), mesh);
}

TEST_P(PlyRoundTripTest, GeometryOnlyAndPointCloud) {
  TriangleMesh mesh;
  mesh.vertices = {{1, 2, 3}, {-4, 5.5f, -6}, {7, 8, 9.125f}};
  mesh.faces = {{0, 1, 2}};
  ExpectSameMesh(ParsePly(SerializePly(mesh, GetParam()), "geometry.ply"), mesh);
  mesh.faces.clear();  // vertices only: no face element is written
  const std::string bytes = SerializePly(mesh, GetParam());
  EXPECT_EQ(bytes.find("element face"), std::string::npos);
  ExpectSameMesh(ParsePly(bytes, "cloud.ply"), mesh);
}

INSTANTIATE_TEST_SUITE_P(Formats, PlyRoundTripTest,
                         ::testing::Values(PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian,
                                           PlyFormat::kBinaryBigEndian));

TEST(PlyTest, HeaderLayoutIsBopToolkits) {
  const std::string bytes =
      SerializePly(FullMesh(), PlyFormat::kBinaryLittleEndian, "made by test");
  const std::string header =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "comment made by test\n"
      "comment TextureFile obj_000001.png\n"
      "element vertex 4\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property float texture_u\nproperty float texture_v\n"
      "element face 4\n"
      "property list uchar int vertex_indices\n"
      "end_header\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  // 4 vertices of 8 floats + 3 bytes, 4 faces of 1 + 3 * 4 bytes.
  EXPECT_EQ(bytes.size(), header.size() + 4 * (8 * 4 + 3) + 4 * 13);
}

TEST(PlyTest, AsciiBodyLayout) {
  TriangleMesh mesh;
  mesh.vertices = {{1, 2.5f, -3}, {0.1f, 0, 0}, {0, 0, 1}};
  mesh.colors = {{{1, 2, 3}}, {{4, 5, 6}}, {{7, 8, 9}}};
  mesh.faces = {{0, 1, 2}};
  const std::string bytes = SerializePly(mesh, PlyFormat::kAscii, "");
  const std::string body = bytes.substr(bytes.find("end_header\n") + 11);
  EXPECT_EQ(body, "1 2.5 -3 1 2 3\n0.100000001 0 0 4 5 6\n0 0 1 7 8 9\n3 0 1 2\n");
}

TEST(PlyTest, PolygonsAreFanTriangulated) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 1.5 0\n-0.5 0.5 0\n"
      "4 0 1 2 3\n"
      "5 0 1 2 4 5\n";
  const TriangleMesh m = ParsePly(ply, "polygons.ply");
  ASSERT_EQ(m.faces.size(), 5u);
  EXPECT_EQ(m.faces[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(m.faces[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(m.faces[2], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(m.faces[3], Eigen::Vector3i(0, 2, 4));
  EXPECT_EQ(m.faces[4], Eigen::Vector3i(0, 4, 5));
  EXPECT_NEAR(SurfaceArea(m), 1.0 + 0.5 + 0.5 + 0.5, 1e-6);  // square + (tri + tri + tri)
}

TEST(PlyTest, UnknownElementsAndPropertiesAreSkipped) {
  const std::string ply =
      "ply\r\nformat ascii 1.0\r\ncomment hello\r\nobj_info scanner 3\r\n"
      "element vertex 3\r\nproperty double x\r\nproperty float confidence\r\nproperty double y\r\n"
      "property double z\r\nproperty uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
      "property uchar alpha\r\nproperty float s\r\nproperty float t\r\n"
      "element face 1\r\nproperty uchar flags\r\nproperty list uchar uint vertex_index\r\n"
      "property list uchar float texcoord\r\n"
      "element edge 2\r\nproperty int vertex1\r\nproperty int vertex2\r\n"
      "end_header\r\n"
      "1.5 0.9 2 3 10 20 30 255 0.25 0.75\r\n"
      "4 0.8 5 6 40 50 60 128 0.5 0.5\r\n"
      "7 0.7 8 9 70 80 90 0 1 0\r\n"
      "7 3 2 1 0 6 0 0 1 0 0 1\r\n"
      "0 1\r\n1 2\r\n";
  const TriangleMesh m = ParsePly(ply, "extras.ply");
  ASSERT_EQ(m.vertices.size(), 3u);
  EXPECT_EQ(m.vertices[0], Eigen::Vector3f(1.5f, 2, 3));
  EXPECT_EQ(m.vertices[2], Eigen::Vector3f(7, 8, 9));
  ASSERT_EQ(m.colors.size(), 3u);
  EXPECT_EQ(m.colors[1], (std::array<uint8_t, 3>{{40, 50, 60}}));
  ASSERT_EQ(m.texcoords.size(), 3u);  // s/t accepted as texture coordinates
  EXPECT_EQ(m.texcoords[0], Eigen::Vector2f(0.25f, 0.75f));
  EXPECT_FALSE(m.HasNormals());
  ASSERT_EQ(m.faces.size(), 1u);
  EXPECT_EQ(m.faces[0], Eigen::Vector3i(2, 1, 0));
}

TEST(PlyTest, ElementsWithoutPropertiesAreSkippedQuickly) {
  // Regression: a property-less element with a huge count used to be iterated item by item (a
  // hang).
  const std::string ply =
      "ply\nformat ascii 1.0\nelement junk 1000000000000000\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n1 2 3\n";
  const TriangleMesh m = ParsePly(ply, "junk.ply");
  ASSERT_EQ(m.vertices.size(), 1u);
  EXPECT_EQ(m.vertices[0], Eigen::Vector3f(1, 2, 3));
}

TEST(PlyTest, BinaryWithOtherScalarTypes) {
  for (bool big : {false, true}) {
    std::string ply =
        std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
        " 1.0\nelement vertex 3\nproperty double x\nproperty short y\nproperty int8 z\n"
        "property ushort quality\nelement face 1\nproperty list ushort int32 vertex_indices\n"
        "end_header\n";
    const double xs[3] = {1.25, -1e3, 0.5};
    const int16_t ys[3] = {-300, 2, 32000};
    const int8_t zs[3] = {-7, 0, 100};
    for (int i = 0; i < 3; ++i) {
      Put<double>(&ply, xs[i], big);
      Put<int16_t>(&ply, ys[i], big);
      Put<int8_t>(&ply, zs[i], big);
      Put<uint16_t>(&ply, 65535, big);
    }
    Put<uint16_t>(&ply, 3, big);
    for (int32_t idx : {2, 0, 1}) Put<int32_t>(&ply, idx, big);
    const TriangleMesh m = ParsePly(ply, big ? "be.ply" : "le.ply");
    ASSERT_EQ(m.vertices.size(), 3u) << big;
    EXPECT_EQ(m.vertices[0], Eigen::Vector3f(1.25f, -300, -7)) << big;
    EXPECT_EQ(m.vertices[1], Eigen::Vector3f(-1000, 2, 0)) << big;
    EXPECT_EQ(m.vertices[2], Eigen::Vector3f(0.5f, 32000, 100)) << big;
    ASSERT_EQ(m.faces.size(), 1u);
    EXPECT_EQ(m.faces[0], Eigen::Vector3i(2, 0, 1));
  }
}

TEST(PlyTest, BigEndianBytesAreReallyBigEndian) {
  TriangleMesh m;
  m.vertices = {{1.0f, 0, 0}};
  const std::string be = SerializePly(m, PlyFormat::kBinaryBigEndian, "");
  const std::string le = SerializePly(m, PlyFormat::kBinaryLittleEndian, "");
  const std::string be_body = be.substr(be.size() - 12), le_body = le.substr(le.size() - 12);
  // 1.0f = 0x3F800000.
  EXPECT_EQ(be_body.substr(0, 4), std::string("\x3f\x80\x00\x00", 4));
  EXPECT_EQ(le_body.substr(0, 4), std::string("\x00\x00\x80\x3f", 4));
}

// Found by fuzz_ply: colours are clamped to [0, 255] and a NaN colour reads as 0 (the cast was undefined).
TEST(PlyTest, OutOfRangeAndNanColoursAreClamped) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float red\nproperty float green\nproperty float blue\nend_header\n"
      "0 0 0 nan 300 -4\n1 0 0 1 2 3\n0 1 0 255 254.5 0\n";
  const TriangleMesh m = ParsePly(ply, "colours.ply");
  ASSERT_EQ(m.colors.size(), 3u);
  EXPECT_EQ(m.colors[0], (std::array<uint8_t, 3>{0, 255, 0}));
  EXPECT_EQ(m.colors[1], (std::array<uint8_t, 3>{1, 2, 3}));
  EXPECT_EQ(m.colors[2][0], 255);
}

TEST(PlyTest, WriterRejectsInconsistentMeshes) {
  TriangleMesh m = FullMesh();
  m.faces.emplace_back(0, 1, 4);
  EXPECT_THROW(SerializePly(m, PlyFormat::kAscii), Error);
  const std::string path = testing_util::MakeTempDir() + "/bad.ply";
  try {
    WritePly(path, m);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::ifstream(path).good());  // nothing written
}

}  // namespace
}  // namespace dlppf
