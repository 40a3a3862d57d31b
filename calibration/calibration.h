// Ground-truth calibration of the turntable rig (Le et al., Section 4.2, Fig. 14) with Ceres: the tool
// tip (pivot), the turntable axis, centre and encoder offset (tool-tip touches), the eye-in-hand D435
// (hand-eye), the fixed top-view camera (camera-to-robot), the object's placement on the disc, and the
// GT chain from them. Each problem has a closed-form initialisation, a Ceres refinement (manifolds,
// robust loss), a covariance from ceres::Covariance scaled by the residual variance, and a degeneracy
// check on the Jacobian's conditioning. Units: mm and rad; frames T_a_b (pose of b in a).
// Formulations: ../shared/reference/bop-format-metrics-calibration-sensors.md, section 3.
#ifndef DLPPF_CALIBRATION_CALIBRATION_H_
#define DLPPF_CALIBRATION_CALIBRATION_H_

#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "src/core/camera.h"
#include "src/core/point_cloud.h"
#include "src/core/pose.h"

namespace dlppf {

// ---- Uncertainty. Every covariance below is of an error vector d (truth = estimate + d, to first order):
//   a pose T (hand-eye, top camera, placement, a GT pose): d = (omega, dt), R_true = Exp(omega) R and
//     t_true = t + dt (omega in rad about the axes of T's outer frame, dt in mm): PerturbPose;
//   the turntable: d = (dc, alpha, beta, doffset): centre_true = c + dc (mm), axis_true = the axis
//     turned by alpha about the table frame's x axis and beta about its y axis (rad), offset_true =
//     offset + doffset (rad): PerturbTurntable.
// Each solver's covariance comes from its own residuals, cluster-robust by view where a view's
// measurements share an error (ceres_util.h), plus what it inherits from the calibrations it builds on
// (the tool tip for the touches, the top camera for the board on the disc, the hand-eye and the turntable
// for the placement), propagated through the solver by PropagateCovariance or, for the placement, by
// implicit differentiation of its normal equations.
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
Pose PerturbPose(const Pose& T, const Vector6d& d);
Vector6d PoseDifference(const Pose& T_true, const Pose& T_est);  // the d with PerturbPose(T_est, d) = T_true
void PerturbTurntable(const Pose& T_base_table, double offset_rad, const Vector6d& d, Pose* T_base_table_out,
                      double* offset_out);
Vector6d TurntableDifference(const Pose& T_base_table_true, double offset_true, const Pose& T_base_table_est,
                             double offset_est);
// J C J^T for y = f(x0 + dx) - f(x0) around dx = 0 with covariance C, J by central differences of one
// standard deviation per input (a secant, so a solver's convergence tolerance does not pollute it);
// inputs with zero variance are skipped. `jacobian`, when given, receives J.
Eigen::MatrixXd PropagateCovariance(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                    const Eigen::MatrixXd& covariance, Eigen::MatrixXd* jacobian = nullptr);
// 1-sigma of a pose covariance: rotation (deg) and translation (mm) per axis.
Eigen::Vector3d SigmaRotationDeg(const Matrix6d& covariance);
Eigen::Vector3d SigmaTranslationMm(const Matrix6d& covariance);

// What every solver reports.
struct CalibrationStats {
  int observations = 0;            // measurements used (poses, touches or corners)
  double rms = 0.0;                // residual RMS at the solution, in `units`
  std::string units;
  double condition_number = 0.0;   // of the Jacobian at the solution (columns scaled to unit norm)
  std::string solver_summary;      // Ceres' brief report
};

// ---- TCP pivot: the tip rests on one point while the flange is reoriented.
struct PivotResult {
  Eigen::Vector3d t_flange_tip = Eigen::Vector3d::Zero();   // tip in the flange frame
  Eigen::Vector3d p_base_pivot = Eigen::Vector3d::Zero();   // the pivot point in the base frame
  Eigen::Vector3d linear_t_flange_tip = Eigen::Vector3d::Zero();  // closed-form (linear LS) solution
  Eigen::Vector3d sigma_tip_mm = Eigen::Vector3d::Zero();   // 1-sigma per axis
  Eigen::Vector3d sigma_pivot_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_tip = Eigen::Matrix3d::Zero();  // of t_flange_tip, mm^2
  CalibrationStats stats;
};
// R_i t + p_i = c for every flange pose T_base_flange_i = (R_i, p_i) (IGSIO pivot calibration):
// linear least squares [R_i -I][t; c] = -p_i, then Ceres with a Huber loss. Throws on fewer than 3
// poses or rotations about (nearly) one axis.
PivotResult CalibratePivot(const std::vector<Pose>& T_base_flange);

// ---- ChArUco board observations.
struct ChessboardCorners {
  std::vector<int> ids;                    // ChArUco corner ids
  std::vector<Eigen::Vector2d> pixels;     // undistorted pixel positions
};
struct CharucoBoardSpec {
  int squares_x = 7, squares_y = 5;
  double square_mm = 30.0, marker_mm = 22.0;
  int dictionary = 10;                     // cv::aruco::DICT_6X6_250
  std::string Check() const;
  // Corner `id` in the board frame (z = 0 plane, origin at the board's first inner corner's square
  // origin as in OpenCV: corner (i, j) at ((i + 1) s, (j + 1) s)).
  Eigen::Vector3d Corner(int id) const;
  int NumCorners() const { return (squares_x - 1) * (squares_y - 1); }
};
// The board's image (8-bit grey, `px_per_mm` resolution, white margin of one square) as OpenCV draws it.
std::vector<uint8_t> DrawCharucoBoard(const CharucoBoardSpec& board, double px_per_mm, int* width, int* height);
// Detects the board's ChArUco corners in an 8-bit grey image (OpenCV aruco + interpolateCornersCharuco;
// K with fx <= 0: without intrinsics, by local homographies).
ChessboardCorners DetectCharucoCorners(const CharucoBoardSpec& board, const std::vector<uint8_t>& gray, int width,
                                       int height, const PinholeIntrinsics& K);

// ---- Turntable axis, centre and encoder offset from tool-tip touches of marks on the disc.
struct TurntableTouch {
  int mark = 0;                // index into the mark positions
  double reading_rad = 0.0;    // the encoder's reading
  Eigen::Vector3d p_base_tip = Eigen::Vector3d::Zero();  // where the tip touched (T_base_flange * t_flange_tip)
};
struct TurntableResult {
  // The axis frame: origin on the disc's top face at the axis, z along the axis (up), x along the base
  // x axis projected onto the disc plane (a convention that fixes the frame's turn about its axis).
  Pose T_base_table = Pose::Identity();
  double encoder_offset_rad = 0.0;  // true angle = reading + offset
  Pose linear_T_base_table = Pose::Identity();  // plane + circle fit
  double linear_encoder_offset_rad = 0.0;
  Eigen::Vector3d sigma_centre_mm = Eigen::Vector3d::Zero();
  double sigma_axis_rad = 0.0;      // of the axis direction (largest of its two tangent directions)
  double sigma_offset_rad = 0.0;
  Matrix6d covariance = Matrix6d::Zero();  // (dc, alpha, beta, doffset), see PerturbTurntable
  CalibrationStats stats;
};
// p = c + B(a) Rz(reading + offset) m_j for mark j at its known position m_j on the disc (table frame):
// a plane fit (PCA) and per-mark circle fits (Kasa) initialise, a joint Ceres fit of the axis
// (SphereManifold), the centre and the offset refines. Throws on fewer than 3 distinct angles, angles
// spanning less than 30 degrees, or marks on the axis.
TurntableResult CalibrateTurntable(const std::vector<TurntableTouch>& touches,
                                   const std::vector<Eigen::Vector3d>& marks_table);
// The touches as the flange poses that made them, with the calibrated tool tip and its covariance: the
// tip is common to every touch, so its error does not average out, and it is propagated into the
// result's covariance (re-solving at +-1 sigma of the tip).
struct TurntableFlangeTouch {
  int mark = 0;
  double reading_rad = 0.0;
  Pose T_base_flange = Pose::Identity();
};
TurntableResult CalibrateTurntableWithTip(const std::vector<TurntableFlangeTouch>& touches,
                                          const std::vector<Eigen::Vector3d>& marks_table,
                                          const Eigen::Vector3d& t_flange_tip, const Eigen::Matrix3d& tip_covariance);

// The alternative without touches: a ChArUco board lying flat on the disc (printed side up), seen by a
// calibrated camera (T_base_cam) at several table readings. PnP per view, the axis from the relative
// rotations (the eigenvector of the smallest eigenvalue of sum (R_k - I)^T (R_k - I)) and the centre
// from (I - R_k) c = t_k, then Ceres over the axis, the centre and the board's place on the disc
// (x, y and turn) minimising the reprojection error of every corner. The encoder offset is not
// observable without marks at known places (the board lies anywhere): it is reported as 0 and the
// board's (and later the object's) turn on the disc absorbs it.
struct TurntableBoardView {
  double reading_rad = 0.0;
  ChessboardCorners corners;
};
// With `T_base_cam_covariance`, the top camera's uncertainty is propagated into the result's.
TurntableResult CalibrateTurntableFromBoard(const std::vector<TurntableBoardView>& views, const CharucoBoardSpec& board,
                                            const PinholeIntrinsics& K, const Pose& T_base_cam,
                                            const Matrix6d& T_base_cam_covariance = Matrix6d::Zero());

// The axis frame convention of TurntableResult: z = a, x = base x projected onto the plane ⟂ a.
Eigen::Matrix3d TableAxisFrame(const Eigen::Vector3d& axis);

// ---- Hand-eye (eye-in-hand camera on the flange, static board).
struct BoardView {
  Pose T_base_flange = Pose::Identity();
  ChessboardCorners corners;
};
struct OpencvHandEye {
  std::string method;   // Tsai, Park, Horaud, Andreff, Daniilidis (hand-eye); Shah, Li (robot-world)
  Pose T = Pose::Identity();
  double reprojection_rms_px = 0.0;  // with the board pose that fits it best
};
struct HandEyeResult {
  Pose T_flange_cam = Pose::Identity();
  Pose T_base_board = Pose::Identity();
  std::vector<OpencvHandEye> opencv;     // each OpenCV closed-form method on the same views
  Eigen::Vector3d sigma_rotation_deg = Eigen::Vector3d::Zero();  // 1-sigma, per tangent axis
  Eigen::Vector3d sigma_translation_mm = Eigen::Vector3d::Zero();
  Matrix6d covariance = Matrix6d::Zero();  // of T_flange_cam, (omega, dt)
  CalibrationStats stats;                // reprojection, px
};
// PnP per view, cv::calibrateHandEye (every method; the best by reprojection initialises), then Ceres
// over T_flange_cam and T_base_board minimising the reprojection error of every corner (Huber).
// Throws on fewer than 3 usable views or flange rotations about one axis.
HandEyeResult CalibrateHandEye(const std::vector<BoardView>& views, const CharucoBoardSpec& board,
                               const PinholeIntrinsics& K);

// ---- Camera-to-robot (fixed top-view camera, board on the flange).
struct TopCameraResult {
  Pose T_base_cam = Pose::Identity();
  Pose T_flange_board = Pose::Identity();
  std::vector<OpencvHandEye> opencv;     // cv::calibrateRobotWorldHandEye (Shah, Li): T_base_cam
  Eigen::Vector3d sigma_rotation_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_translation_mm = Eigen::Vector3d::Zero();
  Matrix6d covariance = Matrix6d::Zero();  // of T_base_cam, (omega, dt)
  CalibrationStats stats;
};
TopCameraResult CalibrateTopCamera(const std::vector<BoardView>& views, const CharucoBoardSpec& board,
                                   const PinholeIntrinsics& K);

// ---- The object's placement on the disc (T_table_obj at table angle 0), from eye-in-hand clouds.
struct PlacementView {
  Pose T_base_flange = Pose::Identity();
  double reading_rad = 0.0;
  PointCloud cloud_cam;                  // measured points (camera frame), any density
};
struct PlacementResult {
  Pose T_table_obj = Pose::Identity();
  Eigen::Vector3d sigma_rotation_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_translation_mm = Eigen::Vector3d::Zero();
  Matrix6d covariance = Matrix6d::Zero();              // of T_table_obj, (omega, dt): all of it
  Matrix6d covariance_measurement = Matrix6d::Zero();  // the part from the clouds alone
  // d(placement)/d(upstream), upstream = (hand-eye d, turntable d) as PerturbPose / PerturbTurntable:
  // the placement absorbs part of an upstream error, so a GT pose's covariance needs this correlation.
  Eigen::Matrix<double, 6, 12> d_upstream = Eigen::Matrix<double, 6, 12>::Zero();
  CalibrationStats stats;                // point-to-plane, mm
};
// Point-to-plane alignment of the model's surface to all views jointly (one pose, every view), from the
// nominal placement: alternating nearest-neighbour correspondences (model points facing each camera)
// and a Ceres solve, the inlier distance shrinking from `max_distance_mm`. `upstream_covariance` (12 x 12,
// hand-eye then turntable, as d_upstream) is propagated into `covariance`; zero leaves the clouds' part.
// The placement's upstream covariance in d_upstream's layout: hand-eye and turntable, independent.
Eigen::Matrix<double, 12, 12> PlacementUpstreamCovariance(const Matrix6d& hand_eye, const Matrix6d& turntable);
PlacementResult CalibratePlacement(const std::vector<PlacementView>& views, const PointCloud& model_points_normals,
                                   const Pose& T_table_obj_nominal, const Pose& T_flange_cam,
                                   const Pose& T_base_table, double encoder_offset_rad, double max_distance_mm = 20.0,
                                   const Eigen::Matrix<double, 12, 12>& upstream_covariance =
                                       Eigen::Matrix<double, 12, 12>::Zero());

// ---- The GT chain (Fig. 14): the object in a camera, from the calibrated transforms.
Pose TableToBase(const Pose& T_base_table, double reading_rad, double encoder_offset_rad);  // T_base_table Rz(reading + offset)
Pose ChainHandCamObj(const Pose& T_base_flange, const Pose& T_flange_cam, const Pose& T_base_table, double reading_rad,
                     double encoder_offset_rad, const Pose& T_table_obj);
Pose ChainTopCamObj(const Pose& T_base_cam, const Pose& T_base_table, double reading_rad, double encoder_offset_rad,
                    const Pose& T_table_obj);

// The GT pose's covariance (T_cam_obj, (omega, dt) in the camera frame) from the calibrations it is
// chained from: the hand-eye (eye-in-hand views) or the top camera, the turntable, the placement with
// its correlation to the hand-eye and turntable, and the frame's own flange pose (the robot's
// repeatability, zero if unknown). The calibrations are taken as independent of each other apart from
// the placement's d_upstream (the top camera and a board-on-disc turntable are not: that correlation
// is left out).
struct GtChainUncertainty {
  Pose T_flange_cam = Pose::Identity();
  Matrix6d hand_eye_covariance = Matrix6d::Zero();
  Pose T_base_cam_top = Pose::Identity();
  Matrix6d top_camera_covariance = Matrix6d::Zero();
  Pose T_base_table = Pose::Identity();
  double encoder_offset_rad = 0.0;
  Matrix6d turntable_covariance = Matrix6d::Zero();
  Pose T_table_obj = Pose::Identity();
  Matrix6d placement_covariance_measurement = Matrix6d::Zero();
  Eigen::Matrix<double, 6, 12> placement_d_upstream = Eigen::Matrix<double, 6, 12>::Zero();
  Matrix6d flange_covariance = Matrix6d::Zero();  // per frame: the robot's repeatability
};
// A robot's repeatability as a flange pose covariance (isotropic, per axis 1-sigma).
Matrix6d RobotRepeatabilityCovariance(double rotation_sigma_deg, double translation_sigma_mm);
Matrix6d HandGtCovariance(const GtChainUncertainty& u, const Pose& T_base_flange, double reading_rad);
Matrix6d TopGtCovariance(const GtChainUncertainty& u, double reading_rad);

// The rotation (deg) and translation (mm) between two poses.
struct PoseError {
  double rotation_deg = 0.0, translation_mm = 0.0;
};
PoseError ComparePoses(const Pose& a, const Pose& b);

}  // namespace dlppf

#endif  // DLPPF_CALIBRATION_CALIBRATION_H_
