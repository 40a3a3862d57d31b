#include "eval/grasp_rig.h"

#include <algorithm>

#include "datasets/visibility.h"
#include "src/core/seed.h"
#include "src/sim/renderer.h"
#include "src/rig/protocol.h"
#include "src/sim/set_pieces.h"

namespace dlppf {

// One seed per (what, object, trial): piles, cameras, light and robot noise are independent draws.
uint64_t TrialSeed(uint64_t seed, int what, int obj, int trial) {
  return MixSeed(MixSeed(MixSeed(MixSeed(seed, 0x67726173ULL), what), obj), trial);
}

std::vector<int> TrialPile(const std::vector<int>& objects, int obj, int size) {
  std::vector<int> others, pile;
  for (int id : objects)
    if (id != obj) others.push_back(id);
  for (int k = 0; k < size; ++k) pile.push_back(others.empty() || k % 2 == 0 ? obj : others[(k / 2) % others.size()]);
  return pile;
}

GraspRig::GraspRig(const GraspTrialsOptions& o)
    : world_(layout_, 2.0, o.object_set),
      robot_(SimNoiseOptions(), o.seed),
      top_("top", &world_, RcVisardDepth(RcVisardMode::k640x480), 2, [this]() { return layout_.T_base_cam_top; }),
      hand_("hand", &world_, D435Depth(D435Mode::k320x240), 2,
            [this]() { return robot_.TruePose() * layout_.T_flange_cam_hand; }) {
  support_.disc_center_mm = layout_.T_base_table.translation();
  support_.disc_center_mm.z() = 0.0;
  support_.table_z_mm = 0.0;
  support_.disc_radius_mm = layout_.turntable_radius_mm;
  support_.disc_height_mm = layout_.turntable_height_mm;
  support_.bin = o.bin;
  Material bin_material;
  bin_material.kind = Material::Kind::kUniform;
  bin_material.color = Eigen::Vector3d(0.30, 0.42, 0.58);
  for (const SupportGeometry::Box& b : support_.BinBoxes()) {
    const int mesh = world_.scene().AddMesh(BoxMesh(b.half_mm), bin_material);
    world_.scene().AddInstance(mesh, b.T_base_box, -1);
  }
  Material gripper_material;
  gripper_material.kind = Material::Kind::kUniform;
  gripper_material.color = Eigen::Vector3d(0.15, 0.15, 0.17);
  for (const GripperBox& b : GripperBoxes(gripper_, 40.0)) {
    const int mesh = world_.scene().AddMesh(BoxMesh(b.half_mm), gripper_material);
    gripper_instances_.push_back(world_.scene().AddInstance(mesh, Pose::Identity(), -1));
    world_.scene().SetInstanceEnabled(gripper_instances_.back(), false);
  }
  // The suction tool: the cup and the tube as cylinders (CylinderMesh runs from z = 0 up), the body.
  for (const GripperBox& b : SuctionToolParts(cup_)) {
    const int mesh = world_.scene().AddMesh(b.cylinder ? CylinderMesh(b.half_mm.x(), 2.0 * b.half_mm.z(), 32) : BoxMesh(b.half_mm),
                                            gripper_material);
    suction_instances_.push_back(world_.scene().AddInstance(mesh, Pose::Identity(), -1));
    world_.scene().SetInstanceEnabled(suction_instances_.back(), false);
  }
  calibration_ = NominalCalibration(layout_);
  calibration_.support_z_mm = support_.FloorZ();  // the piles lie on the floor, not on a turntable
}

void GraspRig::Sync(const PhysicsWorld& physics, bool with_tool, GripperKind kind) {
  HideGripper();
  const std::vector<SimWorld::PlacedObject>& placed = world_.objects();
  for (size_t k = 0; k < placed.size(); ++k) world_.scene().SetInstancePose(placed[k].instance, physics.ObjectPose(k));
  if (!with_tool) return;
  if (kind == GripperKind::kSuction) {
    const std::vector<GripperBox> parts = SuctionToolParts(cup_);
    for (size_t b = 0; b < suction_instances_.size(); ++b) {
      const Pose T_base_part = (b == 0 ? physics.SuctionCupPose() : physics.GripperPose()) * parts[b].T_grip_box;
      const Pose T_part_mesh = MakePose(Eigen::Matrix3d::Identity(), {0, 0, parts[b].cylinder ? -parts[b].half_mm.z() : 0.0});
      world_.scene().SetInstanceEnabled(suction_instances_[b], true);
      world_.scene().SetInstancePose(suction_instances_[b], T_base_part * T_part_mesh);
    }
    return;
  }
  const std::vector<GripperBox> boxes = GripperBoxes(gripper_, 40.0);
  for (size_t b = 0; b < gripper_instances_.size(); ++b) {
    world_.scene().SetInstanceEnabled(gripper_instances_[b], true);
    const Pose T = b < 2 ? physics.FingerPose(b == 0 ? -1 : 1) : physics.GripperPose() * boxes[b].T_grip_box;
    world_.scene().SetInstancePose(gripper_instances_[b], T);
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

std::vector<PlacedGt> PlacedObjectsGt(GraspRig* rig, const RgbdFrame& top) {
  const Pose T_top_base = rig->layout().T_base_cam_top.inverse();
  const PinholeIntrinsics big = BigCanvasIntrinsics(top.K);
  const DepthImage depth = DepthOnColorGrid(top);
  std::vector<SimWorld::PlacedObject> objs = rig->world().objects();
  std::sort(objs.begin(), objs.end(), [](const auto& a, const auto& b) { return a.gt_index < b.gt_index; });
  std::vector<PlacedGt> out;
  for (const SimWorld::PlacedObject& ob : objs) {
    PlacedGt g;
    g.obj_id = ob.obj_id;
    g.gt_index = ob.gt_index;
    g.T_cam_obj = T_top_base * rig->world().scene().InstancePose(ob.instance);
    const ObjectModel& model = rig->world().Model(ob.obj_id);
    const auto window = ProjectedWindow(model.info.min, model.info.min + model.info.size, g.T_cam_obj, big);
    const DepthImage depth_big =
        RenderInstanceDepth(rig->world().scene(), ob.instance, big, rig->layout().T_base_cam_top, window, 1);
    g.info = ComputeGtInfo(depth, depth_big, top.K, 15.0, &g.mask, &g.mask_visib);
    out.push_back(std::move(g));
  }
  return out;
}

}  // namespace dlppf
