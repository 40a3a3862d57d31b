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
#include "src/rig/protocol_rig.h"
#include "src/rig/sim_rig.h"
#include "src/rig/sim_session.h"

namespace dlppf {

// One seed per (what, object, trial): piles, cameras, light and robot noise are independent draws.
uint64_t TrialSeed(uint64_t seed, int what, int obj, int trial);


// The pile of trial t of `obj`: `size` objects, the target's class first, then the other `objects` in turn.
std::vector<int> TrialPile(const std::vector<int>& objects, int obj, int size);

// The simulated rig of the trials: the protocol's hardware (SimulatedRig: the standard layout's table,
// turntable, clutter, robot and cameras) with a bin on the disc, the pile's objects placed where Bullet
// left them, and boxes for drawing the gripper. The trials seed every capture and move themselves.
class GraspRig {
 public:
  explicit GraspRig(const GraspTrialsOptions& o);

  SimWorld& world() { return sim_.world(); }
  const RigLayout& layout() const { return sim_.options().layout; }
  const SupportGeometry& support() const { return support_; }
  const GripperGeometry& gripper() const { return gripper_; }
  const SuctionCupGeometry& cup() const { return cup_; }
  const RigCalibration& calibration() const { return calibration_; }
  SimRobot& robot() { return sim_.sim_robot(); }
  SimStereoCamera& top() { return sim_.sim_top(); }
  SimStereoCamera& hand() { return sim_.sim_hand(); }

  // Puts the pile's objects into the rendered world.
  void Place(const std::vector<int>& ids, const std::vector<Pose>& T_base_obj) {
    world().RemoveObjects();
    for (size_t k = 0; k < ids.size(); ++k) world().AddObject(ids[k], T_base_obj[k], false, static_cast<int>(k));
  }
  void HideGripper() {
    for (int i : gripper_instances_) world().scene().SetInstanceEnabled(i, false);
    for (int i : suction_instances_) world().scene().SetInstanceEnabled(i, false);
  }
  // Each placed object's GT in a top view `top` of this rig, in gt_index order (PlacedObjectsGt with
  // calc_gt_info.py's 15 mm visibility tolerance): the oracle boxes and the pile views' annotations.
  std::vector<PlacedGt> TopViewGt(const RgbdFrame& top) const;
  // Moves the rendered objects and the tool to the physics world's state (for a picture; HideGripper
  // before the next capture).
  void Sync(const PhysicsWorld& physics, bool with_tool, GripperKind kind);

 private:
  SimulatedRig sim_;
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

}  // namespace dlppf

#endif  // DLPPF_EVAL_GRASP_RIG_H_
