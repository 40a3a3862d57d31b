// The simulated rig: a table with a turntable and background clutter, an object set's objects, a
// robot with an eye-in-hand D435 and a fixed top-view rc_visard 65, all rendered by src/sim.
//
// World frame = robot base frame (`base`): z up, the table top at z = 0. Frames follow the architecture:
// base, flange, cam_hand (D435 depth/left imager), cam_top (rc_visard left camera), table (turntable
// axis frame: origin on the disc's top face at the axis, z along the axis), obj.
#ifndef DLPPF_SRC_RIG_SIM_RIG_H_
#define DLPPF_SRC_RIG_SIM_RIG_H_

#include <algorithm>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "calibration/rig_calibration.h"
#include "datasets/objects/catalogue.h"
#include "datasets/objects/object_set.h"
#include "src/rig/interfaces.h"
#include "src/sim/render_scene.h"
#include "src/sim/renderer.h"
#include "src/sim/sensors.h"

namespace dlppf {

// The rig's true geometry. Defaults: a turntable 600 mm in front of the robot, the top camera 1.1 m
// above it, the D435 60 mm off the flange axis (hand-eye).
struct RigLayout {
  Pose T_base_table = MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(600, 0, 20));
  double turntable_radius_mm = 200.0;
  double turntable_height_mm = 20.0;
  Eigen::Vector3d table_size_mm = Eigen::Vector3d(1800, 1400, 40);
  Eigen::Vector3d table_center_mm = Eigen::Vector3d(600, 0, 0);  // of the top face
  Pose T_base_cam_top = LookAt({600, 0, 1100}, {600, 0, 0}, {-1, 0, 0});
  Pose T_flange_cam_hand = MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 60, 40));
  int clutter_objects = 6;        // boxes and cylinders on the table around the turntable
  uint64_t clutter_seed = 7;
  // The table top's two-tone checker (RGB in [0, 1], square size): varied for domain randomisation.
  Eigen::Vector3d table_color = Eigen::Vector3d(0.72, 0.60, 0.45);
  Eigen::Vector3d table_color2 = Eigen::Vector3d(0.66, 0.54, 0.40);
  double table_checker_mm = 60.0;
  std::string Check() const;
};

// The layout's own geometry as the rig's calibration ("nominal": no calibration error; the support
// plane on the disc's top face).
RigCalibration NominalCalibration(const RigLayout& layout);

struct SimNoiseOptions {
  double robot_translation_sigma_mm = 0.02;  // repeatability, per axis
  double robot_rotation_sigma_deg = 0.01;    // per axis
  double turntable_offset_deg = 0.35;        // encoder zero offset (true = reading + offset)
  double turntable_sigma_deg = 0.02;         // positioning noise per rotation
  std::string Check() const;
};

// The scene of the rig. Objects are placed on the turntable disc (they turn with it) or elsewhere.
class SimWorld {
 public:
  // Objects come from `object_set` ("paper": the procedural catalogue meshed at mesh_cell_mm; "lmo":
  // LM-O's scans).
  explicit SimWorld(const RigLayout& layout = {}, double mesh_cell_mm = 2.0, const std::string& object_set = "paper");

  const RigLayout& layout() const { return layout_; }
  RenderScene& scene() { return scene_; }
  const RenderScene& scene() const { return scene_; }

  const ObjectSet& object_set() const { return *object_set_; }
  // Adds object `obj_id` of the set (mesh built once per id) with a BOP gt index as its label. Its pose
  // is T_table_obj on the disc (follows the turntable) when `on_turntable`, else T_base_obj.
  int AddObject(int obj_id, const Pose& T_placement, bool on_turntable, int gt_index);
  void RemoveObjects();  // removes (disables) every catalogue object
  struct PlacedObject {
    int obj_id;
    int instance;
    int gt_index;
    Pose T_placement;
    bool on_turntable;
  };
  const std::vector<PlacedObject>& objects() const { return objects_; }
  const ObjectModel& Model(int obj_id) const;

  // Sets the true turntable angle; objects on the disc move with it.
  void SetTurntableAngle(double angle_rad);
  double turntable_angle() const { return angle_; }
  Pose T_base_table_rotated() const;  // T_base_table * Rz(angle)
  Pose T_base_obj(const PlacedObject& o) const;

 private:
  RigLayout layout_;
  double mesh_cell_mm_;
  const ObjectSet* object_set_;
  RenderScene scene_;
  std::map<int, int> mesh_handles_;
  std::vector<PlacedObject> objects_;
  std::vector<int> free_instances_;
  int disc_instance_ = -1;
  double angle_ = 0.0;
};

class SimRobot : public Robot {
 public:
  SimRobot(const SimNoiseOptions& noise, uint64_t seed);
  void MoveTo(const Pose& T_base_flange) override;
  Pose CurrentPose() const override { return commanded_; }  // what the controller reports
  const Pose& TruePose() const { return actual_; }          // where the flange really is
  void Reseed(uint64_t seed) { rng_.seed(seed); }

 private:
  SimNoiseOptions noise_;
  std::mt19937_64 rng_;
  Pose commanded_ = Pose::Identity();
  Pose actual_ = Pose::Identity();
};

class SimTurntable : public Turntable {
 public:
  SimTurntable(SimWorld* world, const SimNoiseOptions& noise, uint64_t seed);
  void RotateTo(double angle_rad) override;
  double Angle() const override { return reading_; }
  void Reseed(uint64_t seed) { rng_.seed(seed); }

 private:
  SimWorld* world_;
  SimNoiseOptions noise_;
  std::mt19937_64 rng_;
  double reading_ = 0.0;
};

// A stereo RGB-D camera in the simulated world. The colour image is rendered from the depth camera's
// optical centre at `rgb_scale` times the resolution of the depth the application receives (registered to
// it). Depth stays on the grid the sensor delivers (K_depth): the D435's decimated 320x240 beside 640x480
// colour, the rc_visard's 640x480 beside 1280x960.
class SimStereoCamera : public Camera {
 public:
  // `pose` returns the camera's true pose T_base_cam at capture time.
  SimStereoCamera(std::string name, const SimWorld* world, StereoDepthModel depth_model, int rgb_scale,
                  std::function<Pose()> pose);
  RgbdFrame Capture() override;
  std::string Name() const override { return name_; }

  void SetSeed(uint64_t seed) { seed_ = seed; }
  // false (default): the analytic disparity-domain model; true: an IR pair with a random-dot projector
  // matched by OpenCV SGBM (src/sim/stereo_sgbm.h).
  void SetUseSgbm(bool use) { use_sgbm_ = use; }
  // Lowers the depth model's maximum range (e.g. to what the output format can store).
  void ClampMaxRange(double max_z_mm) { model_.max_z_mm = std::min(model_.max_z_mm, max_z_mm); }
  void SetLight(const LightOptions& light) { light_ = light; }
  const StereoDepthModel& depth_model() const { return model_; }
  PinholeIntrinsics RgbIntrinsics() const { return model_.RegisteredRgb(rgb_scale_); }
  Pose CurrentPose() const { return pose_(); }

 private:
  std::string name_;
  const SimWorld* world_;
  StereoDepthModel model_;
  int rgb_scale_;
  std::function<Pose()> pose_;
  uint64_t seed_ = 0;
  bool use_sgbm_ = false;
  LightOptions light_;
  double clock_s_ = 0.0;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_RIG_SIM_RIG_H_
