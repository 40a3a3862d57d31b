#include "src/grasp/gripper.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "datasets/objects/shapes.h"
#include "src/core/error.h"
#include "src/core/mesh.h"

namespace dlppf {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The object's extent along `axis` through `center`: vertices within `radius` of that line, projected.
// Returns the extent and moves `center` to its midpoint (the grasp is centred on the material).
double WidthAcross(const TriangleMesh& mesh, const Eigen::Vector3d& axis, double radius, Eigen::Vector3d* center) {
  double lo = 1e9, hi = -1e9;
  for (const Eigen::Vector3f& vf : mesh.vertices) {
    const Eigen::Vector3d d = vf.cast<double>() - *center;
    const double s = d.dot(axis);
    if ((d - s * axis).norm() > radius) continue;
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  if (hi < lo) return 0.0;
  *center += 0.5 * (lo + hi) * axis;
  return hi - lo;
}

// True if any of the points (grip frame) lies inside a box inflated by `margin`.
bool AnyInside(const std::vector<Eigen::Vector3d>& pts_grip, const std::vector<GripperBox>& boxes, double margin) {
  for (const GripperBox& b : boxes) {
    const Pose T_box_grip = b.T_grip_box.inverse();
    const Eigen::Vector3d h = b.half_mm.array() + margin;
    for (const Eigen::Vector3d& p : pts_grip) {
      const Eigen::Vector3d q = T_box_grip * p;
      if (std::abs(q.x()) < h.x() && std::abs(q.y()) < h.y() && std::abs(q.z()) < h.z()) return true;
    }
  }
  return false;
}

// The gripper runs into the object: along the approach (offsets back along -z, in the grip frame) at
// the planned opening, or at the grasp while the fingers close down to just outside the grasp width.
bool HitsItself(const std::vector<Eigen::Vector3d>& pts_grip, const GripperGeometry& g, double opening, double width,
                const GraspPlanOptions& o) {
  const int n = std::max(1, int(std::ceil(o.pregrasp_mm / o.path_step_mm)));
  for (int i = 0; i <= n; ++i) {
    std::vector<GripperBox> boxes = GripperBoxes(g, opening);
    for (GripperBox& b : boxes) b.T_grip_box.translation().z() -= o.pregrasp_mm * double(i) / n;
    if (AnyInside(pts_grip, boxes, o.self_clearance_mm)) return true;
  }
  // The pads stop 1 mm (plus the clearance) short of the object's extent on either side.
  const double last = width + 2.0 * (o.self_clearance_mm + 1.0);
  for (double w = opening; w > last; w -= 2.0)
    if (AnyInside(pts_grip, GripperBoxes(g, w), o.self_clearance_mm)) return true;
  return AnyInside(pts_grip, GripperBoxes(g, last), o.self_clearance_mm);
}

}  // namespace

std::string GripperGeometry::Check() const {
  if (!(stroke_mm > 0 && stroke_mm <= 300)) return "stroke_mm must be in (0, 300]";
  if (!(pad_width_mm > 0 && pad_length_mm > 0 && finger_width_mm >= pad_width_mm)) return "pad and finger sizes must be positive, finger_width >= pad_width";
  if (!(finger_thickness_mm > 0 && finger_length_mm >= pad_length_mm)) return "finger_length_mm must be >= pad_length_mm, thickness > 0";
  if (!(housing_mm.minCoeff() > 0)) return "housing_mm must be positive";
  if (!(grip_force_n > 0 && grip_force_n <= 1000)) return "grip_force_n must be in (0, 1000]";
  if (!(finger_speed_mm_s > 0)) return "finger_speed_mm_s must be positive";
  if (!(clearance_mm >= 0)) return "clearance_mm must be >= 0";
  return "";
}

std::vector<GripperBox> GripperBoxes(const GripperGeometry& g, double opening_mm) {
  std::vector<GripperBox> boxes;
  // The fingers: from the fingertip (z = +pad/2, deepest) back to the knuckles.
  const double z_tip = 0.5 * g.pad_length_mm, z_knuckle = z_tip - g.finger_length_mm;
  for (int side : {-1, 1}) {
    GripperBox b;
    b.part = side < 0 ? "finger_left" : "finger_right";
    b.half_mm = Eigen::Vector3d(0.5 * g.finger_thickness_mm, 0.5 * g.finger_width_mm, 0.5 * g.finger_length_mm);
    b.T_grip_box = MakePose(Eigen::Matrix3d::Identity(),
                            Eigen::Vector3d(side * (0.5 * opening_mm + b.half_mm.x()), 0.0, 0.5 * (z_tip + z_knuckle)));
    boxes.push_back(b);
  }
  GripperBox h;
  h.part = "housing";
  h.half_mm = 0.5 * g.housing_mm;
  h.T_grip_box = MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, z_knuckle - h.half_mm.z()));
  boxes.push_back(h);
  return boxes;
}

bool HasGraspDefinitions(int obj_id) { return obj_id == 3 || obj_id == kBananaId; }

std::vector<GraspDefinition> GraspDefinitions(const ObjectModel& model) {
  const int id = model.entry.obj_id;
  Require(HasGraspDefinitions(id), "", "obj_id",
          "no grasps are defined for object " + std::to_string(id) + " (" + model.entry.name + "), only duck and banana");
  std::vector<GraspDefinition> out;
  auto add = [&](const std::string& name, const Eigen::Vector3d& center_design, const Eigen::Vector3d& axis_design) {
    GraspDefinition d;
    d.name = name;
    d.center_obj = model.FromDesign(center_design);
    // A direction maps with the inverse transpose of the scaling (it is a normal of the cut).
    d.closing_obj = axis_design.cwiseQuotient(model.design_scale).normalized();
    d.width_mm = WidthAcross(model.mesh, d.closing_obj, 10.0, &d.center_obj);
    if (d.width_mm > 0) out.push_back(d);
  };
  if (id == 3) {
    // Duck (shapes.cc): the head sphere at (20, 0, 66), r 22, across y, the TCP 4 mm above its centre (the
    // planner tilts the approach where the fingertips would land on the back); the body ellipsoid centred at
    // (-5, 0, 28), across its height (z) between the flat bottom and the back.
    add("head_y", {20, 0, 70}, Eigen::Vector3d::UnitY());
    add("body_z", {-5, 0, 29}, Eigen::Vector3d::UnitZ());
  } else {
    // Banana: across the tube at 20 to 80 % of its length, in the arc's plane (along its normal) and
    // across it (y). Off-centre grasps keep the housing clear of a banana that lies tilted on the pile.
    for (double f : {0.5, 0.35, 0.65, 0.2, 0.8}) {
      const Eigen::Vector3d p = BananaArc(f), t = (BananaArc(f + 0.01) - BananaArc(f - 0.01)).normalized();
      const Eigen::Vector3d n = Eigen::Vector3d::UnitY().cross(t).normalized();
      const std::string at = std::to_string(int(std::lround(100 * f)));
      add("tube_n_" + at, p, n);
      add("tube_y_" + at, p, Eigen::Vector3d::UnitY());
    }
  }
  return out;
}

std::vector<GraspDefinition> GeometricGraspDefinitions(const ObjectModel& model, double stroke_mm) {
  const PointCloud sample = SampleSurfaceUniform(model.mesh, 20000, static_cast<uint64_t>(model.entry.obj_id));
  TriangleMesh points;
  points.vertices = sample.points;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : sample.points) c += p.cast<double>();
  c /= static_cast<double>(sample.points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3f& p : sample.points) cov += (p.cast<double>() - c) * (p.cast<double>() - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d longest = eig.eigenvectors().col(2);
  double lo = 1e9, hi = -1e9;
  for (const Eigen::Vector3f& p : sample.points) {
    lo = std::min(lo, (p.cast<double>() - c).dot(longest));
    hi = std::max(hi, (p.cast<double>() - c).dot(longest));
  }
  std::vector<GraspDefinition> out;
  for (double f : {0.5, 0.3, 0.7}) {
    for (int axis = 0; axis < 2; ++axis) {
      GraspDefinition d;
      d.closing_obj = eig.eigenvectors().col(axis);
      d.center_obj = c + (lo + f * (hi - lo)) * longest;
      d.width_mm = WidthAcross(points, d.closing_obj, 3.0, &d.center_obj);
      d.name = std::string(axis == 0 ? "across_minor_" : "across_middle_") + std::to_string(int(std::lround(100 * f)));
      if (d.width_mm > 2.0 && d.width_mm < stroke_mm - 5.0) out.push_back(d);
    }
  }
  return out;
}

std::string GraspPlanOptions::Check() const {
  if (!(approach_step_deg > 0 && approach_step_deg <= 90)) return "approach_step_deg must be in (0, 90]";
  if (!(max_tilt_deg >= 0 && max_tilt_deg <= 90)) return "max_tilt_deg must be in [0, 90]";
  if (!(support_clearance_mm >= 0)) return "support_clearance_mm must be >= 0";
  if (!(pregrasp_mm > 0)) return "pregrasp_mm must be positive";
  if (!(self_clearance_mm >= 0)) return "self_clearance_mm must be >= 0";
  if (!(path_step_mm > 0)) return "path_step_mm must be positive";
  return "";
}

GraspPlan PlanGrasp(const std::vector<GraspDefinition>& grasps, const Pose& T_base_obj, double support_z_mm,
                    const GripperGeometry& gripper, const GraspPlanOptions& options,
                    const std::vector<Eigen::Vector3f>* model_points, const std::vector<Eigen::Vector3d>* obstacles_base) {
  if (const std::string e = gripper.Check(); !e.empty()) ThrowError("", "GripperGeometry", e);
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "GraspPlanOptions", e);
  GraspPlan out;
  out.error = "no grasp fits the stroke";
  // Every approach within the tilt limit whose fingertips clear the support, most vertical first.
  struct Candidate {
    double tilt;
    size_t def;
    double opening;
    Pose T_base_grip;
  };
  std::vector<Candidate> candidates;
  const Eigen::Matrix3d R = T_base_obj.linear();
  const int n = std::max(1, int(std::lround(360.0 / options.approach_step_deg)));
  for (size_t di = 0; di < grasps.size(); ++di) {
    const GraspDefinition& d = grasps[di];
    if (d.width_mm >= gripper.stroke_mm - 2.0) continue;
    out.error = "no approach within the tilt limit clears the support and the object";
    const double opening = std::min(gripper.stroke_mm, d.width_mm + 2.0 * gripper.clearance_mm);
    const Eigen::Vector3d x = (R * d.closing_obj).normalized();
    // Two unit vectors spanning the plane of approaches (perpendicular to the closing axis).
    const Eigen::Vector3d ref = std::abs(x.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d u = x.cross(ref).normalized(), v = x.cross(u).normalized();
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * M_PI * k / n;
      const Eigen::Vector3d z = (std::cos(a) * u + std::sin(a) * v).normalized();
      const double tilt = std::acos(std::clamp(-z.z(), -1.0, 1.0)) / kDeg;
      if (tilt > options.max_tilt_deg + 1e-9) continue;
      Eigen::Matrix3d R_base_grip;
      R_base_grip.col(0) = x;
      R_base_grip.col(1) = z.cross(x).normalized();
      R_base_grip.col(2) = z;
      Eigen::Vector3d tcp = T_base_obj * d.center_obj;
      // The lowest fingertip corner: the tip face is at grip z = +pad/2, the fingers' outer corners at
      // x = +-(opening/2 + thickness), y = +-width/2.
      double lowest = 1e9;
      for (int sx : {-1, 1})
        for (int sy : {-1, 1}) {
          const Eigen::Vector3d c(sx * (0.5 * opening + gripper.finger_thickness_mm), sy * 0.5 * gripper.finger_width_mm,
                                  0.5 * gripper.pad_length_mm);
          lowest = std::min(lowest, (R_base_grip * c + tcp).z());
        }
      const double need = support_z_mm + options.support_clearance_mm - lowest;
      if (need > 0) {
        // Back off along the approach (-z) until the tips clear the support, by at most half the pad.
        if (-z.z() < 1e-6) continue;
        const double back = need / -z.z();
        if (back > 0.5 * gripper.pad_length_mm) continue;
        tcp -= back * z;
      }
      candidates.push_back({tilt, di, opening, MakePose(R_base_grip, tcp)});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.tilt < b.tilt - 1e-9; });
  const Candidate* chosen = nullptr;
  for (const Candidate& c : candidates) {
    const Pose T_grip_base = c.T_base_grip.inverse();
    if (model_points) {
      const Pose T_grip_obj = T_grip_base * T_base_obj;
      std::vector<Eigen::Vector3d> pts;
      pts.reserve(model_points->size());
      for (const Eigen::Vector3f& p : *model_points) pts.push_back(T_grip_obj * p.cast<double>());
      if (HitsItself(pts, gripper, c.opening, grasps[c.def].width_mm, options)) continue;
    }
    if (!chosen) chosen = &c;  // the best grasp that clears the object itself
    if (!obstacles_base) break;
    // The observed clutter near the grasp, in the grip frame.
    std::vector<Eigen::Vector3d> pts;
    const double reach = options.pregrasp_mm + gripper.housing_mm.norm();
    for (const Eigen::Vector3d& p : *obstacles_base)
      if ((p - c.T_base_grip.translation()).norm() < reach) pts.push_back(T_grip_base * p);
    if (!HitsItself(pts, gripper, c.opening, grasps[c.def].width_mm, options)) {
      chosen = &c;
      out.clear_of_obstacles = true;
      break;
    }
  }
  if (!chosen) return out;
  const GraspDefinition& d = grasps[chosen->def];
  out.ok = true;
  out.error.clear();
  out.grasp = d.name;
  out.opening_mm = chosen->opening;
  out.tilt_deg = chosen->tilt;
  out.T_base_grip = chosen->T_base_grip;
  out.T_base_pregrasp = chosen->T_base_grip * MakePose(Eigen::Matrix3d::Identity(), {0, 0, -options.pregrasp_mm});
  out.clear_of_obstacles = out.clear_of_obstacles || obstacles_base == nullptr;
  return out;
}

}  // namespace dlppf
