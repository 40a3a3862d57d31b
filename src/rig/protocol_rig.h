// The turntable protocol's rig (Le et al., Section 4.2) on top of the simulated hardware (SimulatedRig):
// the protocol's scene (a target at the disc's centre, occluders beside it), its views (the top camera;
// the eye-in-hand camera's far, close and moved views), the one seed scheme of every random draw, and the
// ground truth of a capture (poses, masks, gt_info). Dataset collection (protocol.cc) and the distance
// sweep's worker rig (eval/sweep_rig.cc) drive it; the grasp trials (eval/grasp_rig.cc), the calibration
// simulation, the server and `collect --sim` drive the SimulatedRig below it, with the same seeds and GT.
#ifndef DLPPF_SRC_RIG_PROTOCOL_RIG_H_
#define DLPPF_SRC_RIG_PROTOCOL_RIG_H_

#include <cstdint>
#include <string>
#include <vector>

#include "datasets/bop.h"
#include "src/core/image.h"
#include "src/core/pose.h"
#include "src/rig/sim_rig.h"
#include "src/rig/sim_session.h"

namespace dlppf {

// What a seed is drawn for: one stream per random process of the rig.
enum class RigStream : uint64_t {
  kOccluders = 1,       // which objects stand beside the target
  kPlacement = 2,       // where the occluders stand
  kTurntable = 3,       // the turntable's positioning noise at a step
  kTopCamera = 4,       // the top camera's sensor noise
  kRobot = 5,           // the robot's repeatability error on a move
  kTopLight = 6,        // the top view's light
  kHandCamera = 7,      // the eye-in-hand camera's sensor noise
  kHandLight = 8,       // the eye-in-hand view's light
  kModelSample = 9,     // the model points of a placement calibration
  kPlacementNoise = 10  // how far off the person placing the target puts it
};

// The seed of one draw of the turntable protocol: stream `what` of sample (object, step, repeat) seen
// from `view` (0: the top camera or no view; an eye-in-hand view's own key otherwise). SeedOf over the
// run's seed, the stream and the ids (+1000, so that id 0 is not the mixer's zero).
uint64_t ProtocolSeed(uint64_t seed, RigStream what, int obj, int step = 0, int rep = 0, uint64_t view = 0);

// The protocol's occluders of target `obj`: `count` other ids of the object set, chosen per seed.
std::vector<int> ProtocolOccluders(uint64_t seed, int obj, int count, const std::string& object_set = "paper");

// The protocol's turntable scene (replacing the world's catalogue objects): target `obj` upright at the
// disc's centre, off by the placement noise, as gt index 0, and `occluders` (gt 1, 2, ...) just clear of
// it towards the robot side, on the disc where they fit, else on the table. Deterministic per seed.
// Returns the placed objects by gt index.
std::vector<SimWorld::PlacedObject> PlaceTurntableScene(SimWorld* world, int obj, const std::vector<int>& occluders,
                                                        uint64_t seed, double placement_sigma_mm,
                                                        double placement_sigma_deg);

// The protocol's light for one capture: the default light moved by up to 400 / 400 / 300 mm and its
// ambient and diffuse terms varied, drawn from `seed` (domain randomisation of the colour images).
LightOptions RandomizedLight(uint64_t seed);

// One placed object's ground truth in a view, by calc_gt_info.py's visibility rule on the view's depth
// (registered to colour): its pose in the camera, gt_info, amodal and visible masks.
struct PlacedGt {
  int obj_id = 0, gt_index = 0;
  Pose T_cam_obj;
  GtInfo info;
  MaskImage mask, mask_visib;
};
// Every object placed in `world`, in gt_index order, in `frame` taken from T_base_cam; `delta_mm` is the
// visibility tolerance, `threads` the renderer's (0: all cores).
std::vector<PlacedGt> PlacedObjectsGt(const SimWorld& world, const RgbdFrame& frame, const Pose& T_base_cam,
                                      double delta_mm, int threads = 0);

struct ProtocolRigOptions {
  SimRigOptions rig;                 // the hardware: layout, noise, sensor modes, object set; `rig.seed` seeds all
  int occluders = 0;                 // other objects of the set beside the target
  double placement_sigma_mm = 0.0;   // the placing person's error on x, y ...
  double placement_sigma_deg = 0.0;  // ... and about the axis
  double step_deg = 30.0;            // the turntable's step
  // Far views (distance > close_distance_mm) look at the target from a fixed viewpoint tilted by this
  // angle from the vertical, towards the robot; close ones look straight down.
  double far_view_tilt_deg = 35.0;
  double close_distance_mm = 400.0;
  bool randomize_light = true;
  std::string Check() const;
};

// The protocol on the simulated rig. A sample is (object, step, repeat); every draw of a sample takes its
// seed from ProtocolSeed, so samples can be captured in any order and on any number of rigs.
class ProtocolRig {
 public:
  explicit ProtocolRig(const ProtocolRigOptions& options);

  // The scene of target `obj` (placed when the object changes) with the turntable at step `step` (turned,
  // with the step's seed, when the sample's step changes). Returns the placed objects by gt index.
  const std::vector<SimWorld::PlacedObject>& SetSample(int obj, int step);
  const std::vector<SimWorld::PlacedObject>& placed() const { return placed_; }

  // The views' aim (Le et al., Fig. 19): the disc's axis at the object's nominal height, where it was
  // meant to stand (not where it stands: the rig aims as a lab's would, without the truth).
  Eigen::Vector3d NominalTop(int obj) const;
  // The eye-in-hand camera's pose (T_base_cam) of the protocol's view at `distance_mm`: tilted beyond
  // close_distance_mm, straight down otherwise (ProtocolHandView).
  Pose HandView(int obj, double distance_mm) const;
  Pose FarView(int obj, double distance_mm) const;    // tilted at any distance
  Pose CloseView(int obj, double distance_mm) const;  // straight down at any distance

  // The top view of repeat `rep` of the current sample: sensor noise and light from its seeds.
  RgbdFrame CaptureTop(int rep);
  // Moves the flange to `T_base_flange` with the robot's noise and seeds the eye-in-hand camera for view
  // `view` of repeat `rep`: the one place that does it, so that a re-rendered view is the same capture.
  void MoveHand(int rep, uint64_t view, const Pose& T_base_flange);
  RgbdFrame CaptureHand(int rep, uint64_t view, const Pose& T_base_flange);

  // ProtocolSeed of the current sample.
  uint64_t Seed(RigStream what, int rep = 0, uint64_t view = 0) const;

  SimulatedRig& sim() { return sim_; }
  SimWorld& world() { return sim_.world(); }
  SimRobot& robot() { return sim_.sim_robot(); }
  SimTurntable& turntable() { return sim_.sim_turntable(); }
  SimStereoCamera& top() { return sim_.sim_top(); }
  SimStereoCamera& hand() { return sim_.sim_hand(); }
  const ProtocolRigOptions& options() const { return options_; }
  int obj() const { return obj_; }
  int step() const { return step_; }

 private:
  ProtocolRigOptions options_;
  SimulatedRig sim_;
  std::vector<SimWorld::PlacedObject> placed_;
  int obj_ = -1, step_ = -1;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_RIG_PROTOCOL_RIG_H_
