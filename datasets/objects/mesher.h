// Marching tetrahedra (Doi and Koide 1991) over a regular grid, on the Freudenthal/Kuhn split of each
// cube into six tetrahedra along its main diagonal. The split is consistent between neighbouring cubes
// and every surface vertex lies on a grid edge shared by all the tetrahedra around it, so the output is a
// closed, edge-manifold, consistently oriented triangle mesh whenever the field is positive on the grid
// boundary.
#ifndef DLPPF_DATASETS_OBJECTS_MESHER_H_
#define DLPPF_DATASETS_OBJECTS_MESHER_H_

#include <Eigen/Core>
#include <string>

#include "datasets/objects/sdf.h"
#include "src/core/mesh.h"

namespace dlppf {

struct MesherOptions {
  double cell_size = 2.0;  // grid spacing, mm
  std::string Check() const;
};

// Meshes the zero level set of `field` inside [lo, hi] (mm). Vertex normals are the field's gradient,
// colours its colour at each vertex. Throws dlppf::Error if the field is negative on the grid boundary
// (the surface would be cut open) or the grid is too large (> 64 M points).
TriangleMesh MeshSdf(const sdf::Node& field, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                     const MesherOptions& options);

}  // namespace dlppf

#endif  // DLPPF_DATASETS_OBJECTS_MESHER_H_
