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

// The banana's centre line in design coordinates, f in [0, 1] from the blossom tip to the stem: an arc
// in the x-z plane, ends up. Used by the design and by its grasps (src/grasp).
Eigen::Vector3d BananaArc(double f);

}  // namespace dlppf

#endif  // DLPPF_DATASETS_OBJECTS_SHAPES_H_
