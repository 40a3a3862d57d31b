#include "src/rig/sim_session.h"

#include <algorithm>

#include "src/core/error.h"
#include "src/rig/protocol_rig.h"

namespace dlppf {

namespace {

// A simulated camera whose noise seed changes with every capture (ProtocolSeed's view slot is the
// capture count): repeated captures of a static scene differ as a real sensor's do, and the whole session
// is reproducible.
class SeededCamera : public Camera {
 public:
  SeededCamera(SimStereoCamera* camera, uint64_t seed, RigStream stream) : camera_(camera), seed_(seed), stream_(stream) {}
  RgbdFrame Capture() override {
    camera_->SetSeed(ProtocolSeed(seed_, stream_, 0, 0, 0, count_++));
    return camera_->Capture();
  }
  std::string Name() const override { return camera_->Name(); }

 private:
  SimStereoCamera* camera_;
  uint64_t seed_;
  RigStream stream_;
  uint64_t count_ = 0;
};

}  // namespace

std::string SimRigOptions::Check() const {
  if (std::string e = layout.Check(); !e.empty()) return e;
  if (std::string e = noise.Check(); !e.empty()) return e;
  if (!(mesh_cell_mm >= 0.5 && mesh_cell_mm <= 10)) return "mesh_cell_mm must be in [0.5, 10]";
  if (!(max_range_mm >= 0)) return "max_range_mm must be >= 0 (0: the sensors' own)";
  try {
    ObjectSet::Get(object_set);
  } catch (const Error& e) {
    return std::string("object_set: ") + e.what();
  }
  return "";
}

struct SimulatedRig::Impl {
  Impl(const SimRigOptions& o)
      : world(o.layout, o.mesh_cell_mm, o.object_set),
        robot(o.noise, ProtocolSeed(o.seed, RigStream::kRobot, 0)),
        turntable(&world, o.noise, ProtocolSeed(o.seed, RigStream::kTurntable, 0)),
        top("top", &world, RcVisardDepth(o.top_mode), 2, [layout = o.layout]() { return layout.T_base_cam_top; }),
        hand("hand", &world, D435Depth(o.hand_mode), 2,
             [this, T = o.layout.T_flange_cam_hand]() { return robot.TruePose() * T; }),
        top_seeded(&top, o.seed, RigStream::kTopCamera),
        hand_seeded(&hand, o.seed, RigStream::kHandCamera) {
    for (SimStereoCamera* cam : {&top, &hand})
      if (o.max_range_mm > 0) cam->ClampMaxRange(o.max_range_mm);
    top.SetUseSgbm(o.sgbm_top);
    hand.SetUseSgbm(o.sgbm_hand);
  }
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
  const std::vector<int> ids = impl_->world.object_set().Ids();
  if (std::find(ids.begin(), ids.end(), obj) == ids.end()) {
    // The set's ids as a range when they are one (the paper set's 1..9), else listed.
    std::string valid = std::to_string(ids.front()) + ".." + std::to_string(ids.back());
    if (ids.back() - ids.front() + 1 != static_cast<int>(ids.size())) {
      valid.clear();
      for (int id : ids) valid += (valid.empty() ? "" : ", ") + std::to_string(id);
    }
    ThrowError("", "obj_id", "must be an id of the " + options_.object_set + " set (" + valid + "), got " + std::to_string(obj));
  }
  Require(occluders >= 0 && occluders <= 4, "", "occluders", "must be in [0, 4]");
  impl_->placed = PlaceTurntableScene(&impl_->world, obj, ProtocolOccluders(options_.seed, obj, occluders, options_.object_set), options_.seed,
                                      placement_sigma_mm, placement_sigma_deg);
  impl_->turntable.RotateTo(angle_deg * M_PI / 180.0);
  return impl_->placed;
}

Robot& SimulatedRig::robot() { return impl_->robot; }
Turntable& SimulatedRig::turntable() { return impl_->turntable; }
Camera& SimulatedRig::top_camera() { return impl_->top_seeded; }
Camera& SimulatedRig::hand_camera() { return impl_->hand_seeded; }
SimWorld& SimulatedRig::world() { return impl_->world; }
const SimWorld& SimulatedRig::world() const { return impl_->world; }
const SimRobot& SimulatedRig::sim_robot() const { return impl_->robot; }
SimRobot& SimulatedRig::sim_robot() { return impl_->robot; }
SimTurntable& SimulatedRig::sim_turntable() { return impl_->turntable; }
SimStereoCamera& SimulatedRig::sim_top() { return impl_->top; }
SimStereoCamera& SimulatedRig::sim_hand() { return impl_->hand; }

Pose SimulatedRig::TrueT_base_obj(int gt_index) const {
  for (const SimWorld::PlacedObject& o : impl_->placed)
    if (o.gt_index == gt_index) return impl_->world.T_base_obj(o);
  ThrowError("", "gt_index", "no placed object with gt index " + std::to_string(gt_index));
}

}  // namespace dlppf
