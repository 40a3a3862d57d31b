// The simulated rig as one object: world, robot, turntable and both cameras wired together the way the
// turntable protocol wires them, behind the Robot / Turntable / Camera interfaces. The pipeline's server,
// its tests and the distance sweep drive it like the hardware.
#ifndef DLPPF_SRC_RIG_SIM_SESSION_H_
#define DLPPF_SRC_RIG_SIM_SESSION_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "src/rig/sim_rig.h"

namespace dlppf {

struct SimRigOptions {
  RigLayout layout;
  SimNoiseOptions noise;
  D435Mode hand_mode = D435Mode::k320x240;        // the paper's depth resolution
  RcVisardMode top_mode = RcVisardMode::k640x480;
  uint64_t seed = 1;        // every capture, move and turn draws its noise from this
  double mesh_cell_mm = 2.0;
  std::string object_set = "paper";  // the objects the world holds (ObjectSet::Get)
  // A camera's depth from a rendered IR pair + SGBM (src/sim/stereo_sgbm.h) instead of the analytic model.
  bool sgbm_top = false, sgbm_hand = false;
  double max_range_mm = 0.0;  // > 0: both cameras drop depth beyond it (what the output format can store)
  std::string Check() const;
};

class SimulatedRig {
 public:
  explicit SimulatedRig(const SimRigOptions& options);
  ~SimulatedRig();
  SimulatedRig(const SimulatedRig&) = delete;
  SimulatedRig& operator=(const SimulatedRig&) = delete;

  // The turntable protocol's scene (PlaceTurntableScene): target `obj` at the disc's centre with
  // `occluders` others, the turntable turned to `angle_deg`. Returns the objects by gt index.
  std::vector<SimWorld::PlacedObject> SetTurntableScene(int obj, int occluders, double angle_deg,
                                                        double placement_sigma_mm = 0.0,
                                                        double placement_sigma_deg = 0.0);

  Robot& robot();
  Turntable& turntable();
  Camera& top_camera();   // rc_visard: 1280x960 colour + 640x480 disparity (the default mode)
  Camera& hand_camera();  // D435 on the flange
  SimWorld& world();
  const SimWorld& world() const;
  // The simulated parts themselves, for drivers that seed every capture, move and turn
  // (ProtocolRig); the interfaces above draw their seeds from `seed` and a capture count.
  const SimRobot& sim_robot() const;
  SimRobot& sim_robot();
  SimTurntable& sim_turntable();
  SimStereoCamera& sim_top();
  SimStereoCamera& sim_hand();
  // The true pose of the placed object with gt index `gt_index` (T_base_obj).
  Pose TrueT_base_obj(int gt_index) const;
  const SimRigOptions& options() const { return options_; }

 private:
  struct Impl;
  SimRigOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_RIG_SIM_SESSION_H_
