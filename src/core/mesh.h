// Triangle meshes (the object models of BOP datasets) and the geometry computed from them.
#ifndef DLPPF_SRC_CORE_MESH_H_
#define DLPPF_SRC_CORE_MESH_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "src/core/point_cloud.h"
#include "src/core/pose.h"

namespace dlppf {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;                 // mm, model frame
  std::vector<Eigen::Vector3f> normals;                  // per vertex, unit, or empty
  std::vector<std::array<uint8_t, 3>> colors;            // per vertex RGB, or empty
  std::vector<Eigen::Vector2f> texcoords;                // per vertex (texture_u, texture_v), or empty
  std::vector<Eigen::Vector3i> faces;                    // counter-clockwise seen from outside
  std::string texture_file;                              // PLY "comment TextureFile NAME", or empty

  bool HasNormals() const { return !normals.empty(); }
  bool HasColors() const { return !colors.empty(); }
  bool HasTexcoords() const { return !texcoords.empty(); }
  // Empty string if consistent (attribute arrays sized like `vertices`, face indices in range, finite
  // coordinates), else what is wrong.
  std::string Check() const;
};

struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  Eigen::Vector3d Size() const { return max - min; }
  Eigen::Vector3d Center() const { return 0.5 * (min + max); }
};

// Axis-aligned bounding box of the points (as models_info's min_* and size_*).
Aabb ComputeAabb(const std::vector<Eigen::Vector3f>& points);

// Exact diameter: the largest distance between any two points (bop_toolkit's calc_pts_diameter), in
// O(n log n + pairs visited): points sorted by distance from the box centre, pairs (i, j) skipped as
// soon as r_i + r_j cannot beat the best distance found.
double ComputeDiameter(const std::vector<Eigen::Vector3f>& points);

double SurfaceArea(const TriangleMesh& mesh);
// Enclosed volume (mm^3) by the divergence theorem; positive for outward-oriented closed meshes.
double SignedVolume(const TriangleMesh& mesh);

// Area-weighted vertex normals from the faces (overwrites mesh.normals).
void ComputeVertexNormals(TriangleMesh* mesh);

// `count` points uniformly distributed over the surface (triangle chosen with probability proportional
// to its area, then a uniform barycentric sample), with the face normal of each sample's triangle.
// Deterministic for a given `seed`.
PointCloud SampleSurfaceUniform(const TriangleMesh& mesh, size_t count, uint64_t seed);

struct WatertightReport {
  bool watertight = false;      // closed, edge-manifold and consistently oriented
  int boundary_edges = 0;       // edges used by one face
  int non_manifold_edges = 0;   // edges used by more than two faces
  int misoriented_edges = 0;    // edges used twice in the same direction
  int degenerate_faces = 0;     // faces with a repeated vertex index
  int euler_characteristic = 0; // V - E + F (2 - 2 genus per closed component)
};

// Topological check on vertex indices (meshes whose duplicated vertices should be welded must be
// welded first, see WeldVertices).
WatertightReport CheckWatertight(const TriangleMesh& mesh);

// Merges vertices at identical positions (attributes of the first occurrence are kept).
TriangleMesh WeldVertices(const TriangleMesh& mesh);

// Applies T_a_b to a mesh given in frame b (vertices and normals).
TriangleMesh TransformMesh(const TriangleMesh& mesh_b, const Pose& T_a_b);

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_MESH_H_
