#include "eval/grasp_rig.h"

#include "src/core/seed.h"
#include "src/rig/protocol_rig.h"
#include "src/sim/set_pieces.h"

namespace dlppf {

// One seed per (what, object, trial): piles, cameras, light and robot noise are independent draws.
uint64_t TrialSeed(uint64_t seed, int what, int obj, int trial) {
  return SeedOf(seed, {0x67726173ULL, static_cast<uint64_t>(what), static_cast<uint64_t>(obj), static_cast<uint64_t>(trial)});
}

std::vector<int> TrialPile(const std::vector<int>& objects, int obj, int size) {
  std::vector<int> others, pile;
  for (int id : objects)
    if (id != obj) others.push_back(id);
  for (int k = 0; k < size; ++k) pile.push_back(others.empty() || k % 2 == 0 ? obj : others[(k / 2) % others.size()]);
  return pile;
}

namespace {
SimRigOptions GraspSimOptions(const GraspTrialsOptions& o) {
  SimRigOptions r;
  r.object_set = o.object_set;
  r.seed = o.seed;
  return r;
}
}  // namespace

GraspRig::GraspRig(const GraspTrialsOptions& o) : sim_(GraspSimOptions(o)) {
  support_.disc_center_mm = layout().T_base_table.translation();
  support_.disc_center_mm.z() = 0.0;
  support_.table_z_mm = 0.0;
  support_.disc_radius_mm = layout().turntable_radius_mm;
  support_.disc_height_mm = layout().turntable_height_mm;
  support_.bin = o.bin;
  Material bin_material;
  bin_material.kind = Material::Kind::kUniform;
  bin_material.color = Eigen::Vector3d(0.30, 0.42, 0.58);
  for (const SupportGeometry::Box& b : support_.BinBoxes()) {
    const int mesh = world().scene().AddMesh(BoxMesh(b.half_mm), bin_material);
    world().scene().AddInstance(mesh, b.T_base_box, -1);
  }
  Material gripper_material;
  gripper_material.kind = Material::Kind::kUniform;
  gripper_material.color = Eigen::Vector3d(0.15, 0.15, 0.17);
  for (const GripperBox& b : GripperBoxes(gripper_, 40.0)) {
    const int mesh = world().scene().AddMesh(BoxMesh(b.half_mm), gripper_material);
    gripper_instances_.push_back(world().scene().AddInstance(mesh, Pose::Identity(), -1));
    world().scene().SetInstanceEnabled(gripper_instances_.back(), false);
  }
  // The suction tool: the cup and the tube as cylinders (CylinderMesh runs from z = 0 up), the body.
  for (const GripperBox& b : SuctionToolParts(cup_)) {
    const int mesh = world().scene().AddMesh(b.cylinder ? CylinderMesh(b.half_mm.x(), 2.0 * b.half_mm.z(), 32) : BoxMesh(b.half_mm),
                                            gripper_material);
    suction_instances_.push_back(world().scene().AddInstance(mesh, Pose::Identity(), -1));
    world().scene().SetInstanceEnabled(suction_instances_.back(), false);
  }
  calibration_ = NominalCalibration(layout());
  calibration_.support_z_mm = support_.FloorZ();  // the piles lie on the floor, not on a turntable
}

std::vector<PlacedGt> GraspRig::TopViewGt(const RgbdFrame& top) const {
  return PlacedObjectsGt(sim_.world(), top, layout().T_base_cam_top, 15.0, 1);
}

void GraspRig::Sync(const PhysicsWorld& physics, bool with_tool, GripperKind kind) {
  HideGripper();
  const std::vector<SimWorld::PlacedObject>& placed = world().objects();
  for (size_t k = 0; k < placed.size(); ++k) world().scene().SetInstancePose(placed[k].instance, physics.ObjectPose(k));
  if (!with_tool) return;
  if (kind == GripperKind::kSuction) {
    const std::vector<GripperBox> parts = SuctionToolParts(cup_);
    for (size_t b = 0; b < suction_instances_.size(); ++b) {
      const Pose T_base_part = (b == 0 ? physics.SuctionCupPose() : physics.GripperPose()) * parts[b].T_grip_box;
      const Pose T_part_mesh = MakePose(Eigen::Matrix3d::Identity(), {0, 0, parts[b].cylinder ? -parts[b].half_mm.z() : 0.0});
      world().scene().SetInstanceEnabled(suction_instances_[b], true);
      world().scene().SetInstancePose(suction_instances_[b], T_base_part * T_part_mesh);
    }
    return;
  }
  const std::vector<GripperBox> boxes = GripperBoxes(gripper_, 40.0);
  for (size_t b = 0; b < gripper_instances_.size(); ++b) {
    world().scene().SetInstanceEnabled(gripper_instances_[b], true);
    const Pose T = b < 2 ? physics.FingerPose(b == 0 ? -1 : 1) : physics.GripperPose() * boxes[b].T_grip_box;
    world().scene().SetInstancePose(gripper_instances_[b], T);
  }
}

PileResult DropAndPlace(GraspRig* rig, PhysicsWorld* physics, const std::vector<int>& pile, uint64_t pile_seed) {
  PileOptions o;
  o.obj_ids = pile;
  o.seed = pile_seed;
  std::vector<const TriangleMesh*> meshes;
  for (int id : pile) meshes.push_back(&rig->world().Model(id).mesh);
  const PileResult settled = DropPile(physics, o, meshes);
  rig->Place(settled.obj_ids, settled.T_base_obj);
  return settled;
}

RgbdFrame CaptureTop(GraspRig* rig, uint64_t camera_seed, uint64_t light_seed) {
  rig->top().SetSeed(camera_seed);
  rig->top().SetLight(RandomizedLight(light_seed));
  return rig->top().Capture();
}

}  // namespace dlppf
