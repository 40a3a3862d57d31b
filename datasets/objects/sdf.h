// Signed distance fields for procedural object models: primitives with a colour, combined by (smooth)
// union, subtraction and intersection (Quilez, "Distance functions"; smooth minimum of Quilez 2013).
// Negative inside. Distances are exact for the primitives and a bound after smooth blending, which is
// all marching tetrahedra needs (the zero level set is what matters).
#ifndef DLPPF_DATASETS_OBJECTS_SDF_H_
#define DLPPF_DATASETS_OBJECTS_SDF_H_

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "src/core/pose.h"

namespace dlppf {
namespace sdf {

struct Sample {
  double d = 0.0;                                  // signed distance, mm (negative inside)
  Eigen::Vector3d color = Eigen::Vector3d::Ones();  // linear RGB in [0, 1] of the nearest part
};

class Node {
 public:
  virtual ~Node() = default;
  virtual Sample Eval(const Eigen::Vector3d& p) const = 0;
};
using NodePtr = std::shared_ptr<const Node>;

using Color = Eigen::Vector3d;
Color Rgb(int r, int g, int b);

// ---- Primitives (object frame, mm) ----
NodePtr Sphere(const Eigen::Vector3d& c, double r, const Color& color);
NodePtr Ellipsoid(const Eigen::Vector3d& c, const Eigen::Vector3d& radii, const Color& color);
// Box with half extents `half` whose edges are rounded by `rounding` (the outer size stays 2 * half).
NodePtr RoundBox(const Eigen::Vector3d& c, const Eigen::Vector3d& half, double rounding, const Color& color);
NodePtr Capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r, const Color& color);
// Tapered capsule: spheres of radius ra at a and rb at b joined by their tangent cone.
NodePtr RoundCone(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ra, double rb, const Color& color);
// Cylinder of radius r between the centres a and b of its flat caps, edges rounded by `rounding`.
NodePtr Cylinder(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r, double rounding, const Color& color);
// Torus around `axis` through `c`: major radius R, tube radius r.
NodePtr Torus(const Eigen::Vector3d& c, const Eigen::Vector3d& axis, double R, double r, const Color& color);
// Convex or concave polygon (counter-clockwise (u, v) vertices) in the plane spanned by `u_axis` and
// `v_axis`, extruded by +-half_depth along their cross product through `origin`; all edges rounded by
// `rounding` (the outer outline is the polygon itself).
NodePtr Extrusion(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector3d& origin,
                  const Eigen::Vector3d& u_axis, const Eigen::Vector3d& v_axis, double half_depth,
                  double rounding, const Color& color);
// Half-space n.p <= offset (for cutting).
NodePtr HalfSpace(const Eigen::Vector3d& n, double offset);

// ---- Operations ----
// Smooth union with blend radius k (k = 0: plain min). Colours blend over the same band.
NodePtr Union(const std::vector<NodePtr>& parts, double k = 0.0);
// a minus b, with blend radius k. The cut surface keeps a's colour unless `cut_color` is given.
NodePtr Subtract(const NodePtr& a, const NodePtr& b, double k = 0.0);
NodePtr Intersect(const NodePtr& a, const NodePtr& b, double k = 0.0);
// A child placed by T_obj_child (the child's frame in the object frame).
NodePtr Transformed(const Pose& T_obj_child, const NodePtr& child);
// A surface pattern: inside the region where `mask` is negative, the colour becomes `color`
// (geometry unchanged); used for labels, stripes and printed marks.
NodePtr Paint(const NodePtr& base, const NodePtr& mask, const Color& color);

// Gradient by central differences (step h), normalised.
Eigen::Vector3d Normal(const Node& node, const Eigen::Vector3d& p, double h = 0.05);

}  // namespace sdf
}  // namespace dlppf

#endif  // DLPPF_DATASETS_OBJECTS_SDF_H_
