// Simple closed meshes for the set of the simulated rig: the table, the turntable disc, background
// clutter. Outward-facing triangles, flat-shaded normals (vertices are duplicated per face).
#ifndef DLPPF_SRC_SIM_SET_PIECES_H_
#define DLPPF_SRC_SIM_SET_PIECES_H_

#include <Eigen/Core>

#include "src/core/mesh.h"

namespace dlppf {

// Axis-aligned box centred at the origin with the given half extents (mm).
TriangleMesh BoxMesh(const Eigen::Vector3d& half_extents);
// Cylinder around z from z = 0 to z = height, `segments` facets around.
TriangleMesh CylinderMesh(double radius, double height, int segments = 96);

}  // namespace dlppf

#endif  // DLPPF_SRC_SIM_SET_PIECES_H_
