#include "src/rig/sim_session.h"

#include "src/core/error.h"
#include "src/rig/protocol.h"

namespace dlppf {

namespace {

// A simulated camera whose noise seed changes with every capture (seed, capture count): repeated captures
// of a static scene differ as a real sensor's do, and the whole session is reproducible.
class SeededCamera : public Camera {
 public:
  SeededCamera(SimStereoCamera* camera, uint64_t seed) : camera_(camera), seed_(seed) {}
  RgbdFrame Capture() override {
    camera_->SetSeed(seed_ * 1000003ULL + count_++);
    return camera_->Capture();
  }
  std::string Name() const override { return camera_->Name(); }

 private:
  SimStereoCamera* camera_;
  uint64_t seed_;
  uint64_t count_ = 0;
};

}  // namespace

std::string SimRigOptions::Check() const {
  if (std::string e = layout.Check(); !e.empty()) return e;
  if (std::string e = noise.Check(); !e.empty()) return e;
  if (!(mesh_cell_mm >= 0.5 && mesh_cell_mm <= 10)) return "mesh_cell_mm must be in [0.5, 10]";
  return "";
}

struct SimulatedRig::Impl {
  Impl(const SimRigOptions& o)
      : world(o.layout, o.mesh_cell_mm),
        robot(o.noise, o.seed * 7 + 1),
        turntable(&world, o.noise, o.seed * 7 + 2),
        top("top", &world, RcVisardDepth(o.top_mode), 2, [layout = o.layout]() { return layout.T_base_cam_top; }),
        hand("hand", &world, D435Depth(o.hand_mode), 2,
             [this, T = o.layout.T_flange_cam_hand]() { return robot.TruePose() * T; }),
        top_seeded(&top, o.seed * 7 + 3),
        hand_seeded(&hand, o.seed * 7 + 4) {}
  SimWorld world;
  SimRobot robot;
  SimTurntable turntable;
  SimStereoCamera top, hand;
  SeededCamera top_seeded, hand_seeded;
  std::vector<SimWorld::PlacedObject> placed;
};

SimulatedRig::SimulatedRig(const SimRigOptions& options) : options_(options) {
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "simulated rig", e);
  impl_ = std::make_unique<Impl>(options_);
}

SimulatedRig::~SimulatedRig() = default;

std::vector<SimWorld::PlacedObject> SimulatedRig::SetTurntableScene(int obj, int occluders, double angle_deg,
                                                                    double placement_sigma_mm, double placement_sigma_deg) {
  Require(obj >= 1 && obj <= 9, "", "obj_id", "must be a catalogue id in 1..9, got " + std::to_string(obj));
  Require(occluders >= 0 && occluders <= 4, "", "occluders", "must be in [0, 4]");
  impl_->placed = PlaceTurntableScene(&impl_->world, obj, ProtocolOccluders(options_.seed, obj, occluders), options_.seed,
                                      placement_sigma_mm, placement_sigma_deg);
  impl_->turntable.RotateTo(angle_deg * M_PI / 180.0);
  return impl_->placed;
}

Robot& SimulatedRig::robot() { return impl_->robot; }
Turntable& SimulatedRig::turntable() { return impl_->turntable; }
Camera& SimulatedRig::top_camera() { return impl_->top_seeded; }
Camera& SimulatedRig::hand_camera() { return impl_->hand_seeded; }
SimWorld& SimulatedRig::world() { return impl_->world; }
const SimRobot& SimulatedRig::sim_robot() const { return impl_->robot; }

Pose SimulatedRig::TrueT_base_obj(int gt_index) const {
  for (const SimWorld::PlacedObject& o : impl_->placed)
    if (o.gt_index == gt_index) return impl_->world.T_base_obj(o);
  ThrowError("", "gt_index", "no placed object with gt index " + std::to_string(gt_index));
}

}  // namespace dlppf
