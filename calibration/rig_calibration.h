// The calibrated rig, one struct for every consumer: the pipeline (Steps 2 and 7: the top camera and the
// hand-eye), the sweep and the protocol (the GT chain of Fig. 14: the turntable too) and the recordings
// (the chain's covariances). Read once from the folder `dlppf calibrate all` writes; never the
// simulator's truth. Units: mm and rad; frames T_a_b (pose of b in a).
#ifndef DLPPF_CALIBRATION_RIG_CALIBRATION_H_
#define DLPPF_CALIBRATION_RIG_CALIBRATION_H_

#include <optional>
#include <string>

#include "calibration/calibration.h"

namespace dlppf {

struct RigCalibration {
  // The parts of a calibration folder, one result file each.
  enum Part : unsigned {
    kTopCamera = 1u,  // top_camera_result.json
    kHandEye = 2u,    // hand_eye_result.json
    kTurntable = 4u,  // turntable_result.json
    kAll = 7u,
  };

  Pose T_base_cam_top = Pose::Identity();     // the top camera in the robot base
  Pose T_flange_cam_hand = Pose::Identity();  // the hand-eye
  Pose T_base_table = Pose::Identity();       // the turntable's frame at reading 0 (origin on the disc's top face)
  double encoder_offset_rad = 0.0;            // true angle = reading + offset
  // The covariances (calibration.h's conventions); zero where a result file predates them or the
  // calibration is nominal.
  Matrix6d top_camera_covariance = Matrix6d::Zero();
  Matrix6d hand_eye_covariance = Matrix6d::Zero();
  Matrix6d turntable_covariance = Matrix6d::Zero();
  // The support plane the objects stand on (base frame z), for Step 6's support cut and the grasp's
  // clearance: the turntable's top face when the turntable part is read; set by hand otherwise.
  std::optional<double> support_z_mm;
  unsigned parts = 0;             // the Parts read from files
  std::string source = "nominal";  // "nominal" or the folder

  bool Has(Part p) const { return (parts & p) != 0; }

  // Reads the results in `dir`: every part in `required` (an error names the missing or malformed
  // file) and every other part whose file is there.
  static RigCalibration Load(const std::string& dir, unsigned required = kTopCamera | kHandEye);

  // The GT chain's calibrations and covariances (the placement left at identity), with the robot's
  // per-frame repeatability.
  GtChainUncertainty Chain(const Matrix6d& flange_covariance = Matrix6d::Zero()) const;
};

}  // namespace dlppf

#endif  // DLPPF_CALIBRATION_RIG_CALIBRATION_H_
