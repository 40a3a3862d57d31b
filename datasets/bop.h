// The BOP data model (Hodan et al., "BOP: Benchmark for 6D Object Pose Estimation", ECCV 2018; format of
// bop_toolkit's docs/bop_datasets_format.md) and readers/writers for its JSON files.
//
// Readers return plain structs and throw dlppf::Error naming the file and field at fault; writers are
// atomic (temp file + rename) and produce the bytes bop_toolkit's inout.save_json would write.
// Units: mm. Poses: cam_R_m2c / cam_t_m2c is T_cam_obj (model -> camera).
#ifndef DLPPF_DATASETS_BOP_H_
#define DLPPF_DATASETS_BOP_H_

#include <Eigen/Core>
#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "src/core/camera.h"
#include "src/core/pose.h"

namespace dlppf {

// camera.json at the dataset root: the nominal sensor.
struct CameraInfo {
  PinholeIntrinsics intrinsics;
  std::optional<double> depth_scale;  // raw depth PNG value * depth_scale = mm
  // dlppf's key (bop_toolkit ignores it): the depth PNGs are colour-registered by rs2::align from a depth
  // stream decimated by this factor, so pixel (f u, f v) is measurement (u, v) of the decimated grid
  // (SubsampleAlignedDepth, src/core/depth_filter.h). Absent: depth measured on the colour grid.
  std::optional<int> depth_decimation;
};

// One entry of scene_camera.json.
struct SceneCamera {
  Eigen::Matrix3d cam_K = Eigen::Matrix3d::Identity();
  double depth_scale = 1.0;
  std::optional<Eigen::Matrix3d> cam_R_w2c;  // world -> camera rotation (T_cam_world)
  std::optional<Eigen::Vector3d> cam_t_w2c;  // mm
  std::optional<int> view_level;

  // T_cam_world if cam_R_w2c and cam_t_w2c are present.
  std::optional<Pose> T_cam_world() const;
};

// One annotated instance of scene_gt.json.
struct GtInstance {
  int obj_id = 0;
  Eigen::Matrix3d cam_R_m2c = Eigen::Matrix3d::Identity();
  Eigen::Vector3d cam_t_m2c = Eigen::Vector3d::Zero();  // mm

  Pose T_cam_obj() const { return MakePose(cam_R_m2c, cam_t_m2c); }
  static GtInstance FromPose(int obj_id, const Pose& T_cam_obj);
};

// One entry of scene_gt_info.json (aligned with scene_gt), as computed by calc_gt_info.py.
struct GtInfo {
  int px_count_all = 0;
  int px_count_valid = 0;
  int px_count_visib = 0;
  double visib_fract = 0.0;
  std::array<int, 4> bbox_obj{-1, -1, -1, -1};    // [x, y, w, h] (w = x_max - x_min, no +1)
  std::array<int, 4> bbox_visib{-1, -1, -1, -1};
};

struct ContinuousSymmetry {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // a point on the axis, mm
};

// One entry of models_info.json.
struct ModelInfo {
  double diameter = 0.0;                          // max distance between two vertices, mm
  Eigen::Vector3d min = Eigen::Vector3d::Zero();  // min_x, min_y, min_z
  Eigen::Vector3d size = Eigen::Vector3d::Zero(); // size_x, size_y, size_z
  std::vector<Eigen::Matrix4d> symmetries_discrete;
  std::vector<ContinuousSymmetry> symmetries_continuous;
};

// One entry of test_targets_bop19.json.
struct TestTarget {
  int scene_id = 0;
  int im_id = 0;
  int obj_id = 0;
  int inst_count = 0;
};

// One entry of test_targets_bop24.json.
struct ImageTarget {
  int scene_id = 0;
  int im_id = 0;
};

using SceneCameras = std::map<int, SceneCamera>;              // keyed by im_id
using SceneGt = std::map<int, std::vector<GtInstance>>;       // keyed by im_id
using SceneGtInfo = std::map<int, std::vector<GtInfo>>;       // keyed by im_id
using ModelsInfo = std::map<int, ModelInfo>;                  // keyed by obj_id

CameraInfo ReadCameraInfo(const std::string& path);
void WriteCameraInfo(const std::string& path, const CameraInfo& camera);

SceneCameras ReadSceneCameras(const std::string& path);
void WriteSceneCameras(const std::string& path, const SceneCameras& cameras);

SceneGt ReadSceneGt(const std::string& path);
void WriteSceneGt(const std::string& path, const SceneGt& gt);

SceneGtInfo ReadSceneGtInfo(const std::string& path);
void WriteSceneGtInfo(const std::string& path, const SceneGtInfo& info);

ModelsInfo ReadModelsInfo(const std::string& path);
void WriteModelsInfo(const std::string& path, const ModelsInfo& info);

std::vector<TestTarget> ReadTestTargets(const std::string& path);
void WriteTestTargets(const std::string& path, const std::vector<TestTarget>& targets);
// BOP's default targets file, DATASET/test_targets_bop19.json, which bop_toolkit's scripts read unless
// given --targets_filename. A target is keyed by (scene_id, im_id, obj_id) alone, so one file serves
// every test split only when all of them have the same targets (sorted lists, inst_count included):
// then it is written and true returned; otherwise nothing is written (each split's own
// test_targets_bop19_<split>.json remains) and false returned.
bool WriteDefaultTestTargets(const std::string& dataset_dir, const std::vector<std::vector<TestTarget>>& per_split);
std::vector<ImageTarget> ReadImageTargets(const std::string& path);
void WriteImageTargets(const std::string& path, const std::vector<ImageTarget>& targets);

// Serialisers behind the writers (the exact bytes written).
std::string SerializeSceneCameras(const SceneCameras& cameras);
std::string SerializeSceneGt(const SceneGt& gt);
std::string SerializeSceneGtInfo(const SceneGtInfo& info);
std::string SerializeModelsInfo(const ModelsInfo& info);

// The symmetry set S_M of bop_toolkit's misc.get_symmetry_transformations: the identity and the
// discrete symmetries, each combined with the continuous ones discretised into
// n = ceil(pi / max_sym_disc_step) rotations of 2 pi / n (R = R_c R_d, t = R_c t_d + t_c).
std::vector<Pose> GetSymmetryTransformations(const ModelInfo& info, double max_sym_disc_step = 0.01);

// BOP19 targets from GT info: one target per (scene, image, object) with at least one instance of
// visib_fract >= min_visib_fract; inst_count = the number of such instances (enumerate_test_targets.py).
std::vector<TestTarget> EnumerateTestTargets(int scene_id, const SceneGt& gt, const SceneGtInfo& info,
                                             double min_visib_fract = 0.1);

}  // namespace dlppf

#endif  // DLPPF_DATASETS_BOP_H_
