// models_info.json entries computed from a mesh, as bop_toolkit's scripts/calc_model_info.py does.
#ifndef DLPPF_DATASETS_MODEL_INFO_H_
#define DLPPF_DATASETS_MODEL_INFO_H_

#include "datasets/bop.h"
#include "src/core/mesh.h"

namespace dlppf {

// diameter = max distance between two vertices; min_* / size_* = the vertices' axis-aligned box.
// Symmetries are not derived from geometry: pass them in (they are annotations).
ModelInfo ComputeModelInfo(const TriangleMesh& mesh,
                           const std::vector<Eigen::Matrix4d>& symmetries_discrete = {},
                           const std::vector<ContinuousSymmetry>& symmetries_continuous = {});

}  // namespace dlppf

#endif  // DLPPF_DATASETS_MODEL_INFO_H_
