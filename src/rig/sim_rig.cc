#include "src/rig/sim_rig.h"

#include <cmath>

#include "src/core/depth_filter.h"
#include "src/core/error.h"
#include "src/sim/set_pieces.h"
#include "src/sim/stereo_sgbm.h"

namespace dlppf {

std::string RigLayout::Check() const {
  if (!(turntable_radius_mm > 0 && turntable_height_mm > 0)) return "turntable size must be positive";
  if (!(table_size_mm.minCoeff() > 0)) return "table size must be positive";
  if (clutter_objects < 0 || clutter_objects > 50) return "clutter_objects must be in [0, 50]";
  if (!(table_checker_mm > 0) || table_color.minCoeff() < 0 || table_color.maxCoeff() > 1 || table_color2.minCoeff() < 0 ||
      table_color2.maxCoeff() > 1)
    return "table colours must be in [0, 1] and the checker size positive";
  return "";
}

RigCalibration NominalCalibration(const RigLayout& layout) {
  RigCalibration c;
  c.T_base_cam_top = layout.T_base_cam_top;
  c.T_flange_cam_hand = layout.T_flange_cam_hand;
  c.T_base_table = layout.T_base_table;
  c.support_z_mm = layout.T_base_table.translation().z();
  c.source = "nominal";
  return c;
}

std::string SimNoiseOptions::Check() const {
  if (!(robot_translation_sigma_mm >= 0 && robot_rotation_sigma_deg >= 0 && turntable_sigma_deg >= 0))
    return "noise sigmas must be non-negative";
  if (!std::isfinite(turntable_offset_deg)) return "turntable_offset_deg must be finite";
  return "";
}

SimWorld::SimWorld(const RigLayout& layout, double mesh_cell_mm, const std::string& object_set)
    : layout_(layout), mesh_cell_mm_(mesh_cell_mm), object_set_(&ObjectSet::Get(object_set)) {
  const std::string problem = layout.Check();
  if (!problem.empty()) ThrowError("", "RigLayout", problem);
  // Table: a light wooden two-tone checker (texture for RGB), top face at z = 0.
  Material wood;
  wood.kind = Material::Kind::kChecker;
  wood.color = layout.table_color;
  wood.color2 = layout.table_color2;
  wood.checker_mm = layout.table_checker_mm;
  const Eigen::Vector3d half = 0.5 * layout.table_size_mm;
  const int table = scene_.AddMesh(BoxMesh(half), wood);
  scene_.AddInstance(table, MakePose(Eigen::Matrix3d::Identity(), layout.table_center_mm - Eigen::Vector3d(0, 0, half.z())), -1);
  // Turntable disc: dark grey, with its top face at the table frame's origin.
  Material disc;
  disc.kind = Material::Kind::kUniform;
  disc.color = {0.25, 0.25, 0.27};
  const int disc_mesh = scene_.AddMesh(CylinderMesh(layout.turntable_radius_mm, layout.turntable_height_mm), disc);
  disc_instance_ = scene_.AddInstance(
      disc_mesh, layout.T_base_table * MakePose(Eigen::Matrix3d::Identity(), {0, 0, -layout.turntable_height_mm}), -1);
  // Background clutter: boxes and cylinders on the table, outside the turntable, fixed per seed.
  std::mt19937_64 rng(layout.clutter_seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const Eigen::Vector3d c = layout.T_base_table.translation();
  for (int i = 0; i < layout.clutter_objects; ++i) {
    const double a = 2 * M_PI * (i + 0.3 * uni(rng)) / std::max(1, layout.clutter_objects);
    const double r = layout.turntable_radius_mm + 120 + 250 * uni(rng);
    const Eigen::Vector3d size(60 + 120 * uni(rng), 60 + 120 * uni(rng), 40 + 160 * uni(rng));
    Material m;
    m.kind = Material::Kind::kUniform;
    m.color = Eigen::Vector3d(0.2 + 0.7 * uni(rng), 0.2 + 0.7 * uni(rng), 0.2 + 0.7 * uni(rng));
    const bool cylinder = uni(rng) < 0.4;
    const double yaw = 2 * M_PI * uni(rng);
    const Eigen::Vector3d p(c.x() + r * std::cos(a), c.y() + r * std::sin(a), 0.0);
    if (cylinder) {
      const int h = scene_.AddMesh(CylinderMesh(0.5 * size.x(), size.z(), 48), m);
      scene_.AddInstance(h, MakePose(Eigen::Matrix3d::Identity(), p), -1);
    } else {
      const int h = scene_.AddMesh(BoxMesh(0.5 * size), m);
      scene_.AddInstance(h, MakePose(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                     p + Eigen::Vector3d(0, 0, 0.5 * size.z())), -1);
    }
  }
  scene_.Commit();
}

const ObjectModel& SimWorld::Model(int obj_id) const { return object_set_->Model(obj_id, mesh_cell_mm_); }

int SimWorld::AddObject(int obj_id, const Pose& T_placement, bool on_turntable, int gt_index) {
  const ObjectModel& model = Model(obj_id);
  auto h = mesh_handles_.find(obj_id);
  if (h == mesh_handles_.end()) h = mesh_handles_.emplace(obj_id, scene_.AddMesh(model.mesh)).first;
  PlacedObject o{obj_id, -1, gt_index, T_placement, on_turntable};
  o.instance = scene_.AddInstance(h->second, T_base_obj(o), gt_index);
  objects_.push_back(o);
  return o.instance;
}

void SimWorld::RemoveObjects() {
  for (const PlacedObject& o : objects_) scene_.SetInstanceEnabled(o.instance, false);
  objects_.clear();
}

Pose SimWorld::T_base_table_rotated() const {
  return layout_.T_base_table * MakePose(Eigen::AngleAxisd(angle_, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                         Eigen::Vector3d::Zero());
}

Pose SimWorld::T_base_obj(const PlacedObject& o) const {
  return o.on_turntable ? T_base_table_rotated() * o.T_placement : o.T_placement;
}

void SimWorld::SetTurntableAngle(double angle_rad) {
  angle_ = angle_rad;
  scene_.SetInstancePose(disc_instance_, T_base_table_rotated() *
                                             MakePose(Eigen::Matrix3d::Identity(), {0, 0, -layout_.turntable_height_mm}));
  for (const PlacedObject& o : objects_) scene_.SetInstancePose(o.instance, T_base_obj(o));
  scene_.Commit();
}

SimRobot::SimRobot(const SimNoiseOptions& noise, uint64_t seed) : noise_(noise), rng_(seed) {
  const std::string problem = noise.Check();
  if (!problem.empty()) ThrowError("", "SimNoiseOptions", problem);
}

void SimRobot::MoveTo(const Pose& T_base_flange) {
  std::normal_distribution<double> g(0.0, 1.0);
  const double rs = noise_.robot_rotation_sigma_deg * M_PI / 180.0;
  const Eigen::Vector3d dr(rs * g(rng_), rs * g(rng_), rs * g(rng_));
  const double ts = noise_.robot_translation_sigma_mm;
  const Eigen::Vector3d dt(ts * g(rng_), ts * g(rng_), ts * g(rng_));
  commanded_ = T_base_flange;
  // Repeatability error applied in the flange frame.
  actual_ = T_base_flange * MakePose(AxisAngleToRotation(dr), dt);
}

SimTurntable::SimTurntable(SimWorld* world, const SimNoiseOptions& noise, uint64_t seed)
    : world_(world), noise_(noise), rng_(seed) {
  const std::string problem = noise.Check();
  if (!problem.empty()) ThrowError("", "SimNoiseOptions", problem);
}

void SimTurntable::RotateTo(double angle_rad) {
  std::normal_distribution<double> g(0.0, 1.0);
  reading_ = angle_rad;
  const double err = (noise_.turntable_offset_deg + noise_.turntable_sigma_deg * g(rng_)) * M_PI / 180.0;
  world_->SetTurntableAngle(angle_rad + err);
}

SimStereoCamera::SimStereoCamera(std::string name, const SimWorld* world, StereoDepthModel model, int rgb_scale,
                                 std::function<Pose()> pose)
    : name_(std::move(name)), world_(world), model_(std::move(model)), rgb_scale_(rgb_scale), pose_(std::move(pose)) {
  const std::string problem = model_.Check();
  if (!problem.empty()) ThrowError("", "camera " + name_, problem);
  if (rgb_scale_ < 1 || rgb_scale_ > 8) ThrowError("", "camera " + name_, "rgb_scale must be in [1, 8]");
}

RgbdFrame SimStereoCamera::Capture() {
  const Pose T_base_cam = pose_();
  RgbdFrame f;
  f.K = RgbIntrinsics();
  RenderOptions colour;
  colour.light = light_;
  const RenderedFrame rgb = Render(world_->scene(), f.K, T_base_cam, colour);
  f.rgb = rgb.rgb;
  SensorDepth measured;
  if (use_sgbm_) {
    measured = SimulateStereoSgbm(world_->scene(), model_, T_base_cam, seed_).depth;
  } else {
    RenderOptions geometry;
    geometry.render_rgb = false;
    const RenderedFrame ideal = Render(world_->scene(), model_.intrinsics, T_base_cam, geometry);
    measured = ApplyStereoModel(ideal, world_->scene(), model_, seed_);
  }
  // Depth on the grid the sensor delivers it (after the SDK's decimation, if any), never copied onto the
  // colour grid: DepthOnColorGrid aligns it where one K per image is needed (BOP files, GT masks).
  f.depth = DecimateDepth(measured.depth, model_.decimation);
  f.K_depth = model_.OutputIntrinsics();
  f.disparity = measured.disparity;
  f.K_disparity = model_.intrinsics;
  f.baseline_mm = model_.baseline_mm;
  f.timestamp_s = clock_s_;
  clock_s_ += 1.0 / 15.0;
  return f;
}

}  // namespace dlppf
