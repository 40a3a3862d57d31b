// Hand-eye (eye-in-hand) and camera-to-robot (eye-to-hand) calibration: OpenCV's closed forms as
// initialisation and as peers, Ceres reprojection refinement (reference section 3.2 (b)).
#include <Eigen/Dense>
#include <optional>
#include <string>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "calibration/calibration.h"
#include "calibration/ceres_util.h"
#include "calibration/costs.h"
#include "src/core/error.h"

namespace dlppf {
using namespace calib_internal;

namespace {

cv::Mat CvK(const PinholeIntrinsics& K) { return (cv::Mat_<double>(3, 3) << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1); }

// The board pose in the camera (solvePnP on the undistorted corners); false with fewer than 6 corners.
bool BoardPose(const ChessboardCorners& c, const CharucoBoardSpec& board, const PinholeIntrinsics& K, Pose* T_cam_board) {
  if (c.ids.size() < 6) return false;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (size_t i = 0; i < c.ids.size(); ++i) {
    const Eigen::Vector3d P = board.Corner(c.ids[i]);
    obj.emplace_back(P.x(), P.y(), P.z());
    img.emplace_back(c.pixels[i].x(), c.pixels[i].y());
  }
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(obj, img, CvK(K), cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE)) return false;
  cv::solvePnPRefineLM(obj, img, CvK(K), cv::noArray(), rvec, tvec);
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  Eigen::Vector3d te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(tvec, te);
  *T_cam_board = MakePose(Re, te);
  return true;
}

// Fresh matrices every call: eigen2cv writes into an existing cv::Mat's (shared) buffer.
void Split(const Pose& T, cv::Mat* R, cv::Mat* t) {
  cv::Mat r, v;
  cv::eigen2cv(Eigen::Matrix3d(T.linear()), r);
  cv::eigen2cv(Eigen::Vector3d(T.translation()), v);
  *R = r;
  *t = v;
}
Pose Join(const cv::Mat& R, const cv::Mat& t) {
  Eigen::Matrix3d Re;
  Eigen::Vector3d te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(t, te);
  return MakePose(ProjectToRotation(Re), te);
}

// The mean of rigid transforms (chordal mean of the rotations, mean of the translations).
Pose MeanPose(const std::vector<Pose>& poses) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (const Pose& T : poses) R += T.linear(), t += T.translation();
  return MakePose(ProjectToRotation(R), t / poses.size());
}

// Throws unless the relative rotations between views turn about at least two directions.
void CheckRotationAxes(const std::vector<Pose>& T_base_flange, const std::string& what) {
  std::vector<Eigen::Vector3d> axes;
  for (size_t i = 0; i < T_base_flange.size(); ++i)
    for (size_t j = i + 1; j < T_base_flange.size(); ++j) {
      const Eigen::AngleAxisd aa(T_base_flange[i].linear().transpose() * T_base_flange[j].linear());
      if (aa.angle() > 2.0 * M_PI / 180.0) axes.push_back(aa.axis());
    }
  if (axes.empty()) ThrowError("", what, "degenerate measurements: the flange never turns (by more than 2 degrees) between views");
  for (const Eigen::Vector3d& a : axes)
    if (std::abs(a.dot(axes[0])) < std::cos(5.0 * M_PI / 180.0)) return;
  ThrowError("", what, "degenerate measurements: all flange rotations are about one axis (the translation along it is unobservable); rotate about at least two axes");
}

struct UsableViews {
  std::vector<Pose> T_base_flange, T_cam_board;
  std::vector<const ChessboardCorners*> corners;
};

UsableViews PnpViews(const std::vector<BoardView>& views, const CharucoBoardSpec& board, const PinholeIntrinsics& K,
                     const std::string& what) {
  UsableViews u;
  for (const BoardView& v : views) {
    Pose T;
    if (!BoardPose(v.corners, board, K, &T)) continue;
    u.T_base_flange.push_back(v.T_base_flange);
    u.T_cam_board.push_back(T);
    u.corners.push_back(&v.corners);
  }
  if (u.T_base_flange.size() < 3)
    ThrowError("", what, "need at least 3 views with 6 or more board corners, got " + std::to_string(u.T_base_flange.size()));
  CheckRotationAxes(u.T_base_flange, what);
  return u;
}

// The reprojection refinement both board calibrations end with: two rigid unknowns, the calibrated
// transform T and the board's pose, over every corner of every view (Huber-robust), and T's covariance,
// cluster-robust by view (a view's corners share its flange pose error). `Cost::Create(K, corner, pixel,
// T_base_flange)` is one corner's residual (costs.h).
struct BoardRefinement {
  Pose T, T_board;
  CalibrationStats stats;
  std::optional<Matrix6d> covariance;
};

template <typename Cost>
BoardRefinement RefineOnBoardCorners(const UsableViews& u, const CharucoBoardSpec& board, const PinholeIntrinsics& K,
                                     const Pose& init, const Pose& init_board, const std::string& what,
                                     const std::string& degenerate) {
  PoseBlock a(init), b(init_board);
  ceres::Problem problem;
  a.AddTo(&problem);
  b.AddTo(&problem);
  int n = 0;
  ResidualClusters clusters(u.T_base_flange.size());
  for (size_t i = 0; i < u.T_base_flange.size(); ++i)
    for (size_t k = 0; k < u.corners[i]->ids.size(); ++k, ++n)
      clusters[i].push_back(problem.AddResidualBlock(
          Cost::Create(K, board.Corner(u.corners[i]->ids[k]), u.corners[i]->pixels[k], u.T_base_flange[i]),
          new ceres::HuberLoss(1.0), a.q, a.t, b.q, b.t));
  BoardRefinement out;
  out.stats.solver_summary = Solve(&problem);
  out.stats.condition_number = JacobianCondition(&problem);
  CheckConditioning(out.stats.condition_number, 1e7, what, degenerate);
  out.stats.rms = ResidualRms(&problem);
  out.stats.units = "px (per image axis)";
  out.stats.observations = n;
  out.T = a.ToPose();
  out.T_board = b.ToPose();
  Eigen::MatrixXd cov;
  if (JointCovariance(&problem, {a.q, a.t}, clusters, &cov)) out.covariance = PoseCovarianceFromTangent(cov);
  return out;
}

}  // namespace

HandEyeResult CalibrateHandEye(const std::vector<BoardView>& views, const CharucoBoardSpec& board, const PinholeIntrinsics& K) {
  const UsableViews u = PnpViews(views, board, K, "hand-eye");
  std::vector<cv::Mat> Rg, tg, Rc, tc;
  for (size_t i = 0; i < u.T_base_flange.size(); ++i) {
    cv::Mat R, t;
    Split(u.T_base_flange[i], &R, &t);
    Rg.push_back(R), tg.push_back(t);
    Split(u.T_cam_board[i], &R, &t);
    Rc.push_back(R), tc.push_back(t);
  }
  // The reprojection RMS of a hand-eye estimate with the board pose that fits it best (their mean).
  auto reprojection = [&](const Pose& T_flange_cam, Pose* T_base_board) {
    std::vector<Pose> boards;
    for (size_t i = 0; i < u.T_base_flange.size(); ++i) boards.push_back(u.T_base_flange[i] * T_flange_cam * u.T_cam_board[i]);
    *T_base_board = MeanPose(boards);
    double s = 0;
    int n = 0;
    for (size_t i = 0; i < u.T_base_flange.size(); ++i) {
      const Pose T_cam_board = (u.T_base_flange[i] * T_flange_cam).inverse() * *T_base_board;
      for (size_t k = 0; k < u.corners[i]->ids.size(); ++k) {
        const Eigen::Vector3d X = T_cam_board * board.Corner(u.corners[i]->ids[k]);
        s += (K.Project(X) - u.corners[i]->pixels[k]).squaredNorm();
        ++n;
      }
    }
    return std::sqrt(s / std::max(1, n));
  };
  HandEyeResult r;
  const std::pair<cv::HandEyeCalibrationMethod, const char*> methods[] = {
      {cv::CALIB_HAND_EYE_TSAI, "Tsai"}, {cv::CALIB_HAND_EYE_PARK, "Park"}, {cv::CALIB_HAND_EYE_HORAUD, "Horaud"},
      {cv::CALIB_HAND_EYE_ANDREFF, "Andreff"}, {cv::CALIB_HAND_EYE_DANIILIDIS, "Daniilidis"}};
  Pose init = Pose::Identity(), init_board = Pose::Identity();
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [method, name] : methods) {
    cv::Mat R, t;
    cv::calibrateHandEye(Rg, tg, Rc, tc, R, t, method);
    OpencvHandEye o;
    o.method = name;
    o.T = Join(R, t);
    Pose board_pose;
    o.reprojection_rms_px = reprojection(o.T, &board_pose);
    if (o.reprojection_rms_px < best) best = o.reprojection_rms_px, init = o.T, init_board = board_pose;
    r.opencv.push_back(o);
  }
  const BoardRefinement ref = RefineOnBoardCorners<HandEyeReprojectionCost>(
      u, board, K, init, init_board, "hand-eye", "the views do not constrain the hand-eye transform");
  r.stats = ref.stats;
  r.T_flange_cam = ref.T;
  r.T_base_board = ref.T_board;
  if (ref.covariance) {
    r.covariance = *ref.covariance;
    r.sigma_rotation_deg = SigmaRotationDeg(r.covariance);
    r.sigma_translation_mm = SigmaTranslationMm(r.covariance);
  }
  return r;
}

TopCameraResult CalibrateTopCamera(const std::vector<BoardView>& views, const CharucoBoardSpec& board, const PinholeIntrinsics& K) {
  const UsableViews u = PnpViews(views, board, K, "top-camera");
  TopCameraResult r;
  auto reprojection = [&](const Pose& T_base_cam, Pose* T_flange_board) {
    std::vector<Pose> boards;
    for (size_t i = 0; i < u.T_base_flange.size(); ++i) boards.push_back(u.T_base_flange[i].inverse() * T_base_cam * u.T_cam_board[i]);
    *T_flange_board = MeanPose(boards);
    double s = 0;
    int n = 0;
    for (size_t i = 0; i < u.T_base_flange.size(); ++i) {
      const Pose T_cam_board = T_base_cam.inverse() * u.T_base_flange[i] * *T_flange_board;
      for (size_t k = 0; k < u.corners[i]->ids.size(); ++k) {
        s += (K.Project(T_cam_board * board.Corner(u.corners[i]->ids[k])) - u.corners[i]->pixels[k]).squaredNorm();
        ++n;
      }
    }
    return std::sqrt(s / std::max(1, n));
  };
  Pose init = Pose::Identity(), init_board = Pose::Identity();
  double best = std::numeric_limits<double>::infinity();
  auto consider = [&](const std::string& name, const Pose& T_base_cam) {
    OpencvHandEye o;
    o.method = name;
    o.T = T_base_cam;
    Pose fb;
    o.reprojection_rms_px = reprojection(o.T, &fb);
    if (o.reprojection_rms_px < best) best = o.reprojection_rms_px, init = o.T, init_board = fb;
    r.opencv.push_back(o);
  };
  // Robot-world (AX = ZB) with A = T_board_cam, B = T_flange_base: X = T_cam_base, Z = T_board_flange.
  std::vector<cv::Mat> Rw, tw, Rb, tb;
  for (size_t i = 0; i < u.T_base_flange.size(); ++i) {
    cv::Mat R, t;
    Split(u.T_cam_board[i].inverse(), &R, &t);
    Rw.push_back(R), tw.push_back(t);
    Split(u.T_base_flange[i].inverse(), &R, &t);
    Rb.push_back(R), tb.push_back(t);
  }
  const std::pair<cv::RobotWorldHandEyeCalibrationMethod, const char*> rw[] = {
      {cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH, "Shah"}, {cv::CALIB_ROBOT_WORLD_HAND_EYE_LI, "Li"}};
  for (const auto& [method, name] : rw) {
    cv::Mat R1, t1, R2, t2;
    cv::calibrateRobotWorldHandEye(Rw, tw, Rb, tb, R1, t1, R2, t2, method);
    consider(name, Join(R1, t1).inverse());
  }
  // Eye-to-hand through calibrateHandEye: base2gripper in the gripper2base slot gives cam2base.
  std::vector<cv::Mat> Rc, tc;
  for (size_t i = 0; i < u.T_base_flange.size(); ++i) {
    cv::Mat R, t;
    Split(u.T_cam_board[i], &R, &t);
    Rc.push_back(R), tc.push_back(t);
  }
  const std::pair<cv::HandEyeCalibrationMethod, const char*> he[] = {{cv::CALIB_HAND_EYE_TSAI, "Tsai (eye-to-hand)"},
                                                                      {cv::CALIB_HAND_EYE_PARK, "Park (eye-to-hand)"},
                                                                      {cv::CALIB_HAND_EYE_DANIILIDIS, "Daniilidis (eye-to-hand)"}};
  for (const auto& [method, name] : he) {
    cv::Mat R, t;
    cv::calibrateHandEye(Rb, tb, Rc, tc, R, t, method);
    consider(name, Join(R, t));
  }
  const BoardRefinement ref = RefineOnBoardCorners<TopCameraReprojectionCost>(
      u, board, K, init, init_board, "top-camera", "the views do not constrain the camera-to-robot transform");
  r.stats = ref.stats;
  r.T_base_cam = ref.T;
  r.T_flange_board = ref.T_board;
  if (ref.covariance) {
    r.covariance = *ref.covariance;
    r.sigma_rotation_deg = SigmaRotationDeg(r.covariance);
    r.sigma_translation_mm = SigmaTranslationMm(r.covariance);
  }
  return r;
}

TurntableResult CalibrateTurntableFromBoard(const std::vector<TurntableBoardView>& views, const CharucoBoardSpec& board,
                                            const PinholeIntrinsics& K, const Pose& T_base_cam,
                                            const Matrix6d& T_base_cam_covariance) {
  std::vector<Pose> T_base_board;
  std::vector<const TurntableBoardView*> used;
  for (const TurntableBoardView& v : views) {
    Pose T;
    if (!BoardPose(v.corners, board, K, &T)) continue;
    T_base_board.push_back(T_base_cam * T);
    used.push_back(&v);
  }
  if (used.size() < 3) ThrowError("", "turntable", "need at least 3 board views with 6 or more corners, got " + std::to_string(used.size()));
  double lo = 1e9, hi = -1e9;
  for (const TurntableBoardView* v : used) lo = std::min(lo, v->reading_rad), hi = std::max(hi, v->reading_rad);
  if (hi - lo < 30.0 * M_PI / 180.0)
    ThrowError("", "turntable", "the table angles span less than 30 degrees: the axis is ill-defined");
  // Axis: the common rotation axis of the relative motions M_k = T_k T_0^-1 (IGSIO spin calibration).
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  std::vector<Pose> M;
  for (size_t k = 1; k < T_base_board.size(); ++k) {
    M.push_back(T_base_board[k] * T_base_board[0].inverse());
    const Eigen::Matrix3d D = M.back().linear() - Eigen::Matrix3d::Identity();
    S += D.transpose() * D;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S);
  Eigen::Vector3d a = eig.eigenvectors().col(0);
  if (a.z() < 0) a = -a;
  // Centre: (I - R_k) c = t_k, plus a^T c = a^T (board origin) to fix the point along the axis.
  Eigen::MatrixXd A(3 * M.size() + 1, 3);
  Eigen::VectorXd b(3 * M.size() + 1);
  for (size_t k = 0; k < M.size(); ++k) {
    A.block<3, 3>(3 * k, 0) = Eigen::Matrix3d::Identity() - M[k].linear();
    b.segment<3>(3 * k) = M[k].translation();
  }
  A.row(3 * M.size()) = a.transpose();
  b(3 * M.size()) = a.dot(T_base_board[0].translation());
  Eigen::Vector3d centre = A.colPivHouseholderQr().solve(b);
  TurntableResult r;
  r.linear_T_base_table = MakePose(TableAxisFrame(a), centre);
  // The board's place on the disc at reading 0: x, y and turn in the table frame.
  const Pose T_table_board = (TableToBase(r.linear_T_base_table, used[0]->reading_rad, 0.0)).inverse() * T_base_board[0];
  const Eigen::Matrix3d Rb = T_table_board.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix().transpose();
  double a_p[3] = {a.x(), a.y(), a.z()}, c_p[3] = {centre.x(), centre.y(), centre.z()};
  double b_p[3] = {T_table_board.translation().x(), T_table_board.translation().y(), std::atan2(Rb(1, 0), Rb(0, 0))};
  ceres::Problem problem;
  int n = 0;
  ResidualClusters clusters;
  for (const TurntableBoardView* v : used) {
    clusters.emplace_back();
    for (size_t k = 0; k < v->corners.ids.size(); ++k, ++n)
      clusters.back().push_back(problem.AddResidualBlock(
          TurntableBoardCost::Create(K, board.Corner(v->corners.ids[k]), v->corners.pixels[k], T_base_cam, v->reading_rad),
          new ceres::HuberLoss(1.0), a_p, c_p, b_p));
  }
  problem.SetManifold(a_p, new ceres::SphereManifold<3>);
  r.stats.solver_summary = Solve(&problem);
  r.stats.condition_number = JacobianCondition(&problem);
  CheckConditioning(r.stats.condition_number, 1e7, "turntable", "the board views do not pin down the axis and centre");
  r.stats.rms = ResidualRms(&problem);
  r.stats.units = "px (per image axis)";
  r.stats.observations = n;
  r.T_base_table = MakePose(TableAxisFrame(Eigen::Vector3d(a_p[0], a_p[1], a_p[2]).normalized()), Eigen::Vector3d(c_p[0], c_p[1], c_p[2]));
  r.encoder_offset_rad = 0.0;
  // Cluster-robust by view (a view's corners share the disc's angle error and the image's), of the
  // tangent (axis 2, centre 3), mapped to (dc, alpha, beta, doffset = 0: the offset is not estimated).
  Eigen::MatrixXd cov;
  if (JointCovariance(&problem, {a_p, c_p}, clusters, &cov)) {
    Eigen::Matrix<double, 6, 5> M = Eigen::Matrix<double, 6, 5>::Zero();
    M.block<3, 3>(0, 2).setIdentity();
    M.block<2, 2>(3, 0) = AxisTangentToTableAngles(a_p, r.T_base_table);
    r.covariance = M * cov * M.transpose();
  }
  // The top camera's error moves every board pose alike: propagated by re-solving at +-1 sigma.
  if (!T_base_cam_covariance.isZero()) {
    r.covariance += PropagateCovariance(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
          const TurntableResult p = CalibrateTurntableFromBoard(views, board, K, PerturbPose(T_base_cam, d));
          return TurntableDifference(p.T_base_table, 0.0, r.T_base_table, 0.0);
        },
        T_base_cam_covariance);
  }
  SetTurntableSigmas(&r);
  return r;
}

}  // namespace dlppf
