#include "datasets/model_info.h"

namespace dlppf {

ModelInfo ComputeModelInfo(const TriangleMesh& mesh, const std::vector<Eigen::Matrix4d>& disc,
                           const std::vector<ContinuousSymmetry>& cont) {
  ModelInfo info;
  const Aabb box = ComputeAabb(mesh.vertices);
  info.min = box.min;
  info.size = box.Size();
  info.diameter = ComputeDiameter(mesh.vertices);
  info.symmetries_discrete = disc;
  info.symmetries_continuous = cont;
  return info;
}

}  // namespace dlppf
