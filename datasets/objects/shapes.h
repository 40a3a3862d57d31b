// Internal: the signed-distance designs of the nine catalogue objects (before scaling to Table 1).
#ifndef DLPPF_DATASETS_OBJECTS_SHAPES_H_
#define DLPPF_DATASETS_OBJECTS_SHAPES_H_

#include <Eigen/Core>

#include "datasets/objects/sdf.h"

namespace dlppf {

struct ShapeDesign {
  sdf::NodePtr field;
  Eigen::Vector3d lo, hi;  // bounds that contain the whole shape with a margin, mm
};

ShapeDesign DesignShape(int obj_id);

}  // namespace dlppf

#endif  // DLPPF_DATASETS_OBJECTS_SHAPES_H_
