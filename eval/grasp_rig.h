// The grasp trials' simulated rig and their seeds, shared by the trials (grasp_trials.cc) and the
// detector's pile views (grasp_pile_views.cc); internal to the grasp_trials library.
#ifndef DLPPF_EVAL_GRASP_RIG_H_
#define DLPPF_EVAL_GRASP_RIG_H_

#include <cstdint>
#include <vector>

#include "eval/grasp_trials.h"
#include "datasets/bop.h"
#include "src/core/image.h"
#include "src/core/pose.h"
#include "src/grasp/gripper.h"
#include "src/grasp/physics.h"
#include "src/grasp/suction.h"
#include "src/rig/interfaces.h"
#include "src/rig/sim_rig.h"

namespace dlppf {

// One seed per (what, object, trial): piles, cameras, light and robot noise are independent draws.
uint64_t TrialSeed(uint64_t seed, int what, int obj, int trial);


// The pile of trial t of `obj`: `size` objects, the target's class first, then the other `objects` in turn.
std::vector<int> TrialPile(const std::vector<int>& objects, int obj, int size);

// The simulated rig of the trials: the standard layout (table, turntable, clutter, cameras) with a bin
// on the disc, the pile's objects placed where Bullet left them, and boxes for drawing the gripper.
class GraspRig {
 public:
  explicit GraspRig(const GraspTrialsOptions& o);

  SimWorld& world() { return world_; }
  const RigLayout& layout() const { return layout_; }
  const SupportGeometry& support() const { return support_; }
  const GripperGeometry& gripper() const { return gripper_; }
  const SuctionCupGeometry& cup() const { return cup_; }
  const RigCalibration& calibration() const { return calibration_; }
  SimRobot& robot() { return robot_; }
  SimStereoCamera& top() { return top_; }
  SimStereoCamera& hand() { return hand_; }

  // Puts the pile's objects into the rendered world.
  void Place(const std::vector<int>& ids, const std::vector<Pose>& T_base_obj) {
    world_.RemoveObjects();
    for (size_t k = 0; k < ids.size(); ++k) world_.AddObject(ids[k], T_base_obj[k], false, static_cast<int>(k));
  }
  void HideGripper() {
    for (int i : gripper_instances_) world_.scene().SetInstanceEnabled(i, false);
    for (int i : suction_instances_) world_.scene().SetInstanceEnabled(i, false);
  }
  // Moves the rendered objects and the tool to the physics world's state (for a picture; HideGripper
  // before the next capture).
  void Sync(const PhysicsWorld& physics, bool with_tool, GripperKind kind);

 private:
  RigLayout layout_;
  SimWorld world_;
  SimRobot robot_;
  SimStereoCamera top_, hand_;
  SupportGeometry support_;
  GripperGeometry gripper_;
  SuctionCupGeometry cup_;
  RigCalibration calibration_;
  std::vector<int> gripper_instances_, suction_instances_;
};


// The pile settled by Bullet in `physics` and placed in the rig's rendered world; then the top view,
// its sensor noise and light drawn from `camera_seed` and `light_seed`.
PileResult DropAndPlace(GraspRig* rig, PhysicsWorld* physics, const std::vector<int>& pile, uint64_t pile_seed);
RgbdFrame CaptureTop(GraspRig* rig, uint64_t camera_seed, uint64_t light_seed);

// Each placed object's GT in the top view, in gt_index order: its pose in the camera, gt_info and masks by
// calc_gt_info.py's visibility rule (delta 15 mm) on the view's depth. The oracle boxes and the pile
// views' annotations both come from it.
struct PlacedGt {
  int obj_id = 0, gt_index = 0;
  Pose T_cam_obj;
  GtInfo info;
  MaskImage mask, mask_visib;
};
std::vector<PlacedGt> PlacedObjectsGt(GraspRig* rig, const RgbdFrame& top);

}  // namespace dlppf

#endif  // DLPPF_EVAL_GRASP_RIG_H_
