// Step 5 of Le et al. (Section 3.3): the one-stage move. From the target's 3D location A in the top
// camera, the calibrated top-camera-to-base and hand-eye transforms give the one flange pose that puts
// the eye-in-hand camera straight above the target, looking down, at the preset working distance from the
// target's highest point.
#ifndef DLPPF_SRC_PIPELINE_MOVE_H_
#define DLPPF_SRC_PIPELINE_MOVE_H_

#include <Eigen/Core>
#include <string>

#include "src/core/pose.h"

namespace dlppf {

// Where the flange may go: an axis-aligned box in the robot base frame (mm).
struct WorkspaceBox {
  Eigen::Vector3d min_mm = Eigen::Vector3d(-200, -900, 100);
  Eigen::Vector3d max_mm = Eigen::Vector3d(1200, 900, 1600);
  bool Contains(const Eigen::Vector3d& p) const;
};

struct MoveOptions {
  double working_distance_mm = 200.0;  // the paper's preset distance, camera to the target's highest point
  // The base direction that appears upwards in the eye-in-hand image (the camera's -y); the turntable
  // protocol's close views use the same, so the pipeline's captures look like the dataset's.
  Eigen::Vector3d image_up_base = Eigen::Vector3d(1, 0, 0);
  WorkspaceBox workspace;
  std::string Check() const;
};

struct MovePlan {
  bool ok = false;
  std::string error;                     // why not (outside the workspace), when !ok
  Eigen::Vector3d A_base = Eigen::Vector3d::Zero();  // the target's highest point, base frame
  Pose T_base_cam_hand = Pose::Identity();           // where the eye-in-hand camera is to be
  Pose T_base_flange = Pose::Identity();             // the commanded flange pose
  double working_distance_mm = 0.0;                  // camera to A_base
};

// A_cam_top: the location of Step 4 (top camera frame, mm). T_base_cam_top: the calibrated top camera;
// T_flange_cam_hand: the calibrated hand-eye transform.
MovePlan PlanOneStageMove(const Eigen::Vector3d& A_cam_top, const Pose& T_base_cam_top, const Pose& T_flange_cam_hand,
                          const MoveOptions& options);

}  // namespace dlppf

#endif  // DLPPF_SRC_PIPELINE_MOVE_H_
