#include "src/pipeline/move.h"

#include <cmath>
#include <sstream>

namespace dlppf {

bool WorkspaceBox::Contains(const Eigen::Vector3d& p) const {
  return (p.array() >= min_mm.array()).all() && (p.array() <= max_mm.array()).all();
}

std::string MoveOptions::Check() const {
  if (!(working_distance_mm > 0.0 && working_distance_mm < 5000.0)) return "working_distance_mm must be in (0, 5000)";
  if (!image_up_base.allFinite() || image_up_base.head<2>().norm() < 1e-6)
    return "image_up_base must be a finite direction with a horizontal component (the camera looks down)";
  if (!(workspace.min_mm.array() < workspace.max_mm.array()).all()) return "workspace min must be below max on every axis";
  return "";
}

MovePlan PlanOneStageMove(const Eigen::Vector3d& A_cam_top, const Pose& T_base_cam_top, const Pose& T_flange_cam_hand,
                          const MoveOptions& options) {
  MovePlan plan;
  if (const std::string e = options.Check(); !e.empty()) {
    plan.error = "move options: " + e;
    return plan;
  }
  if (!A_cam_top.allFinite()) {
    plan.error = "the target location is not finite";
    return plan;
  }
  plan.A_base = T_base_cam_top * A_cam_top;
  plan.working_distance_mm = options.working_distance_mm;
  const Eigen::Vector3d eye = plan.A_base + Eigen::Vector3d(0, 0, options.working_distance_mm);
  Eigen::Vector3d up = options.image_up_base;
  up.z() = 0.0;
  plan.T_base_cam_hand = LookAt(eye, plan.A_base, up.normalized());
  plan.T_base_flange = plan.T_base_cam_hand * T_flange_cam_hand.inverse();
  const Eigen::Vector3d f = plan.T_base_flange.translation();
  if (!options.workspace.Contains(f)) {
    std::ostringstream s;
    s << "the flange position (" << f.x() << ", " << f.y() << ", " << f.z() << ") mm lies outside the workspace box ["
      << options.workspace.min_mm.transpose() << "] .. [" << options.workspace.max_mm.transpose() << "]";
    plan.error = s.str();
    return plan;
  }
  plan.ok = true;
  return plan;
}

}  // namespace dlppf
