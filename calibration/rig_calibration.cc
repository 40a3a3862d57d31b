#include "calibration/rig_calibration.h"

#include <filesystem>

#include "calibration/io.h"
#include "src/core/error.h"

namespace dlppf {

namespace fs = std::filesystem;

RigCalibration RigCalibration::Load(const std::string& dir, unsigned required) {
  Require(fs::is_directory(dir), dir, "", "not a calibration folder (the output of `dlppf calibrate all`)");
  const fs::path d(dir);
  // A part is read when it is required (a missing file is then the reader's error, naming it) or present.
  auto wanted = [&](Part p, const char* file) { return (required & p) != 0 || fs::exists(d / file); };
  RigCalibration c;
  c.source = dir;
  if (wanted(kTopCamera, "top_camera_result.json")) {
    const std::string f = (d / "top_camera_result.json").string();
    c.T_base_cam_top = ReadTopCameraCalibration(f);
    c.top_camera_covariance = ReadCalibrationCovariance(f, "top-camera");
    c.parts |= kTopCamera;
  }
  if (wanted(kHandEye, "hand_eye_result.json")) {
    const std::string f = (d / "hand_eye_result.json").string();
    c.T_flange_cam_hand = ReadHandEyeCalibration(f);
    c.hand_eye_covariance = ReadCalibrationCovariance(f, "hand-eye");
    c.parts |= kHandEye;
  }
  if (wanted(kTurntable, "turntable_result.json")) {
    const std::string f = (d / "turntable_result.json").string();
    ReadTurntableCalibration(f, &c.T_base_table, &c.encoder_offset_rad);
    c.turntable_covariance = ReadCalibrationCovariance(f, "turntable");
    c.support_z_mm = c.T_base_table.translation().z();  // the table frame's origin is on the disc's top face
    c.parts |= kTurntable;
  }
  return c;
}

GtChainUncertainty RigCalibration::Chain(const Matrix6d& flange_covariance) const {
  GtChainUncertainty u;
  u.T_flange_cam = T_flange_cam_hand;
  u.hand_eye_covariance = hand_eye_covariance;
  u.T_base_cam_top = T_base_cam_top;
  u.top_camera_covariance = top_camera_covariance;
  u.T_base_table = T_base_table;
  u.encoder_offset_rad = encoder_offset_rad;
  u.turntable_covariance = turntable_covariance;
  u.flange_covariance = flange_covariance;
  return u;
}

}  // namespace dlppf
