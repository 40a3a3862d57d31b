#include "src/rig/protocol_rig.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "datasets/visibility.h"
#include "src/core/error.h"
#include "src/core/seed.h"
#include "src/rig/collect.h"
#include "src/sim/renderer.h"

namespace dlppf {

uint64_t ProtocolSeed(uint64_t seed, RigStream what, int obj, int step, int rep, uint64_t view) {
  return SeedOf(seed, {static_cast<uint64_t>(what), static_cast<uint64_t>(obj + 1000), static_cast<uint64_t>(step + 1000),
                       static_cast<uint64_t>(rep + 1000), view});
}

std::vector<int> ProtocolOccluders(uint64_t seed, int obj, int count, const std::string& object_set) {
  std::vector<int> others;
  for (int id : ObjectSet::Get(object_set).Ids())
    if (id != obj) others.push_back(id);
  std::mt19937_64 rng(ProtocolSeed(seed, RigStream::kOccluders, obj));
  std::shuffle(others.begin(), others.end(), rng);
  others.resize(std::min<size_t>(others.size(), static_cast<size_t>(std::max(0, count))));
  return others;
}

std::vector<SimWorld::PlacedObject> PlaceTurntableScene(SimWorld* world_ptr, int obj, const std::vector<int>& occluders,
                                                        uint64_t seed, double placement_sigma_mm, double placement_sigma_deg) {
  SimWorld& world = *world_ptr;
  world.RemoveObjects();
  const CatalogueEntry& entry = world.object_set().Lookup(obj);
  const double disc_r = world.layout().turntable_radius_mm;
  // The target stands upright at the turntable's centre (its box bottom on the disc), as well as the
  // person placing it manages.
  const Pose T_table_target_nominal = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0.5 * entry.size_mm.z()});
  std::mt19937_64 noise_rng(ProtocolSeed(seed, RigStream::kPlacementNoise, obj));
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double yaw = placement_sigma_deg * M_PI / 180.0 * gauss(noise_rng);
  const double dx = placement_sigma_mm * gauss(noise_rng), dy = placement_sigma_mm * gauss(noise_rng);
  world.AddObject(obj, T_table_target_nominal * MakePose(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(), {dx, dy, 0}),
                  true, 0);
  const double r_target = 0.5 * std::hypot(entry.size_mm.x(), entry.size_mm.y());
  std::mt19937_64 place_rng(ProtocolSeed(seed, RigStream::kPlacement, obj));
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (size_t k = 0; k < occluders.size(); ++k) {
    const int occ = occluders[k];
    const CatalogueEntry& oe = world.object_set().Lookup(occ);
    const double r_occ = 0.5 * std::hypot(oe.size_mm.x(), oe.size_mm.y());
    // Towards the far camera (the robot side, -x) and spread around it, just clear of the target.
    const double a = M_PI + (k - 0.5 * (occluders.size() - 1)) * 1.1 + 0.3 * (uni(place_rng) - 0.5);
    const double r = r_target + r_occ + 10.0;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(2 * M_PI * uni(place_rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const bool on_disc = r + r_occ <= disc_r + 0.25 * r_occ;
    if (on_disc) {
      world.AddObject(occ, MakePose(R, {r * std::cos(a), r * std::sin(a), 0.5 * oe.size_mm.z()}), true, static_cast<int>(k) + 1);
    } else {  // on the table, beside the turntable
      const Eigen::Vector3d c = world.layout().T_base_table.translation();
      const double rr = disc_r + r_occ + 10.0;
      world.AddObject(occ, MakePose(R, {c.x() + rr * std::cos(a), c.y() + rr * std::sin(a), 0.5 * oe.size_mm.z()}),
                      false, static_cast<int>(k) + 1);
    }
  }
  std::vector<SimWorld::PlacedObject> placed = world.objects();
  std::sort(placed.begin(), placed.end(), [](const auto& a, const auto& b) { return a.gt_index < b.gt_index; });
  return placed;
}

LightOptions RandomizedLight(uint64_t seed) {
  LightOptions light;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  light.position_world += Eigen::Vector3d(400 * u(rng), 400 * u(rng), 300 * u(rng));
  light.ambient = 0.3 + 0.1 * u(rng);
  light.diffuse = 0.75 + 0.15 * u(rng);
  return light;
}

std::vector<PlacedGt> PlacedObjectsGt(const SimWorld& world, const RgbdFrame& frame, const Pose& T_base_cam,
                                      double delta_mm, int threads) {
  const Pose T_cam_base = T_base_cam.inverse();
  // The amodal masks are rendered on BOP's 3x canvas (objects partly out of view keep their full mask).
  const PinholeIntrinsics big = BigCanvasIntrinsics(frame.K);
  const DepthImage depth = DepthOnColorGrid(frame);
  std::vector<SimWorld::PlacedObject> objs = world.objects();
  std::sort(objs.begin(), objs.end(), [](const auto& a, const auto& b) { return a.gt_index < b.gt_index; });
  std::vector<PlacedGt> out;
  for (const SimWorld::PlacedObject& ob : objs) {
    PlacedGt g;
    g.obj_id = ob.obj_id;
    g.gt_index = ob.gt_index;
    // The instance's pose in the rendered scene: the truth also for objects moved after placing them
    // (the grasp trials' physics).
    g.T_cam_obj = T_cam_base * world.scene().InstancePose(ob.instance);
    const ObjectModel& model = world.Model(ob.obj_id);
    const auto window = ProjectedWindow(model.info.min, model.info.min + model.info.size, g.T_cam_obj, big);
    const DepthImage depth_big = RenderInstanceDepth(world.scene(), ob.instance, big, T_base_cam, window, threads);
    g.info = ComputeGtInfo(depth, depth_big, frame.K, delta_mm, &g.mask, &g.mask_visib);
    out.push_back(std::move(g));
  }
  return out;
}

std::string ProtocolRigOptions::Check() const {
  if (std::string e = rig.Check(); !e.empty()) return e;
  if (occluders < 0 || occluders > 4) return "occluders must be in [0, 4]";
  if (!(placement_sigma_mm >= 0) || !(placement_sigma_deg >= 0)) return "placement noise must be >= 0";
  if (!(std::isfinite(step_deg) && step_deg > 0 && step_deg <= 360)) return "step_deg must be in (0, 360]";
  if (!(far_view_tilt_deg >= 0 && far_view_tilt_deg < 80)) return "far_view_tilt_deg must be in [0, 80)";
  if (!(close_distance_mm >= 0)) return "close_distance_mm must be >= 0";
  return "";
}

namespace {
const ProtocolRigOptions& Checked(const ProtocolRigOptions& o) {
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "protocol rig", e);
  return o;
}
}  // namespace

ProtocolRig::ProtocolRig(const ProtocolRigOptions& options) : options_(Checked(options)), sim_(options.rig) {}

const std::vector<SimWorld::PlacedObject>& ProtocolRig::SetSample(int obj, int step) {
  const uint64_t seed = options_.rig.seed;
  if (obj != obj_) {
    placed_ = PlaceTurntableScene(&world(), obj, ProtocolOccluders(seed, obj, options_.occluders, options_.rig.object_set), seed,
                                  options_.placement_sigma_mm, options_.placement_sigma_deg);
    obj_ = obj;
    step_ = -1;
  }
  if (step != step_) {
    turntable().Reseed(ProtocolSeed(seed, RigStream::kTurntable, obj, step));
    turntable().RotateTo(step * options_.step_deg * M_PI / 180.0);
    step_ = step;
  }
  return placed_;
}

Eigen::Vector3d ProtocolRig::NominalTop(int obj) const {
  const Pose& T_base_table = options_.rig.layout.T_base_table;
  return T_base_table * Eigen::Vector3d(0, 0, sim_.world().object_set().Lookup(obj).size_mm.z());
}

Pose ProtocolRig::HandView(int obj, double distance_mm) const {
  const Eigen::Vector3d top = NominalTop(obj);
  return ProtocolHandView(top, top, distance_mm, options_.far_view_tilt_deg, options_.close_distance_mm);
}
Pose ProtocolRig::FarView(int obj, double distance_mm) const {
  const Eigen::Vector3d top = NominalTop(obj);
  return ProtocolHandView(top, top, distance_mm, options_.far_view_tilt_deg, 0.0);
}
Pose ProtocolRig::CloseView(int obj, double distance_mm) const {
  const Eigen::Vector3d top = NominalTop(obj);
  return ProtocolHandView(top, top, distance_mm, options_.far_view_tilt_deg, distance_mm);
}

uint64_t ProtocolRig::Seed(RigStream what, int rep, uint64_t view) const {
  return ProtocolSeed(options_.rig.seed, what, obj_, step_, rep, view);
}

RgbdFrame ProtocolRig::CaptureTop(int rep) {
  top().SetSeed(Seed(RigStream::kTopCamera, rep));
  top().SetLight(options_.randomize_light ? RandomizedLight(Seed(RigStream::kTopLight, rep)) : LightOptions());
  return top().Capture();
}

void ProtocolRig::MoveHand(int rep, uint64_t view, const Pose& T_base_flange) {
  robot().Reseed(Seed(RigStream::kRobot, rep, view));
  robot().MoveTo(T_base_flange);
  hand().SetSeed(Seed(RigStream::kHandCamera, rep, view));
  hand().SetLight(options_.randomize_light ? RandomizedLight(Seed(RigStream::kHandLight, rep, view)) : LightOptions());
}

RgbdFrame ProtocolRig::CaptureHand(int rep, uint64_t view, const Pose& T_base_flange) {
  MoveHand(rep, view, T_base_flange);
  return hand().Capture();
}

}  // namespace dlppf
