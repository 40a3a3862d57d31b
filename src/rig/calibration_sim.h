// Calibration measurements from the simulated rig: what a lab records when it calibrates its turntable
// rig (Le et al., Section 4.2), with the simulator's true geometry kept alongside for the error report.
#ifndef DLPPF_SRC_RIG_CALIBRATION_SIM_H_
#define DLPPF_SRC_RIG_CALIBRATION_SIM_H_

#include <cstdint>
#include <string>
#include <vector>

#include "calibration/calibration.h"
#include "src/rig/sim_rig.h"

namespace dlppf {

struct CalibrationSimOptions {
  RigLayout layout;
  SimNoiseOptions noise;
  Eigen::Vector3d t_flange_tip = Eigen::Vector3d(1.5, -2.0, 185.0);  // true tool tip in the flange frame
  double touch_sigma_mm = 0.1;          // where the tip really rests, per touch
  int pivot_poses = 12;
  double pivot_tilt_deg = 35.0;         // flange tilts about random axes around "tool down"
  std::vector<Eigen::Vector3d> marks_table = {{150, 0, 0}, {-75, 129.9, 0}, {-75, -129.9, 0}};  // on the disc
  int turntable_steps = 12;             // readings 0, 30, ..., 330 degrees
  CharucoBoardSpec board;
  int hand_eye_views = 15;
  int top_camera_views = 15;
  double image_noise_sigma = 2.0;       // grey levels
  // On the table, printed side up: the board's z axis points into the table (OpenCV's board frame has
  // x right, y down as printed, so z points away from whoever looks at it).
  Pose T_base_board = MakePose(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix(), Eigen::Vector3d(320, 320, 0.5));
  Pose T_flange_board = MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-105, -75, 60));  // on the flange
  int placement_object = 2;             // catalogue id placed on the turntable
  double placement_sigma_mm = 3.0;      // how far the true placement is from the nominal (centre, upright)
  double placement_sigma_deg = 3.0;
  int placement_views = 12;
  uint64_t seed = 1;
  std::string Check() const;
};

// The true values behind the measurements (truth.json).
struct CalibrationTruth {
  Eigen::Vector3d t_flange_tip, p_base_pivot;
  Pose T_base_table;
  double encoder_offset_rad = 0.0;
  Pose T_flange_cam, T_base_cam_top, T_table_obj;
};

// Writes pivot.json, turntable.json, hand_eye.json (+ hand_eye/*.png), top_camera.json (+ top_camera/
// *.png), turntable_board.json (+ turntable_board/*.png: a board on the disc seen by the top camera), placement.json (+ placement/*.ply, models/obj_<id>.ply) and truth.json under `out_dir`
// (built in `out_dir`.partial, then renamed). Deterministic for a seed.
CalibrationTruth SimulateCalibration(const std::string& out_dir, const CalibrationSimOptions& options);
void WriteCalibrationTruth(const std::string& path, const CalibrationTruth& truth);
CalibrationTruth ReadCalibrationTruth(const std::string& path);

// Renders a planar board image (8-bit grey, `board_px_per_mm`) seen through K from T_cam_board, with
// 3 x 3 supersampling, a textured grey background, a brightness factor and Gaussian noise.
std::vector<uint8_t> RenderBoardView(const std::vector<uint8_t>& board_image, int board_w, int board_h,
                                     const Eigen::Matrix<double, 2, 3>& board_mm_to_px, const PinholeIntrinsics& K,
                                     const Pose& T_cam_board, double brightness, double noise_sigma, uint64_t seed);

}  // namespace dlppf

#endif  // DLPPF_SRC_RIG_CALIBRATION_SIM_H_
