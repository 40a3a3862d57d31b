// Meshes shared by the simulator tests.
#ifndef DLPPF_TESTS_SIM_TEST_MESHES_H_
#define DLPPF_TESTS_SIM_TEST_MESHES_H_

#include "src/core/mesh.h"

namespace dlppf {
namespace testing_util {

// A square of side 2 * half in the z = 0 plane, facing +z.
inline TriangleMesh Quad(float half) {
  TriangleMesh m;
  m.vertices = {{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  m.normals.assign(4, Eigen::Vector3f::UnitZ());
  return m;
}

}  // namespace testing_util
}  // namespace dlppf

#endif  // DLPPF_TESTS_SIM_TEST_MESHES_H_
