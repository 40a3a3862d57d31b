// Error-vector conventions, covariance propagation through a solver, and the GT chain's covariance
// (calibration.h, "Uncertainty").
#include <Eigen/Dense>
#include <cmath>

#include "calibration/calibration.h"
#include "calibration/ceres_util.h"
#include "src/core/error.h"

namespace dlppf {

Pose PerturbPose(const Pose& T, const Vector6d& d) {
  return MakePose(AxisAngleToRotation(d.head<3>()) * T.linear(), T.translation() + d.tail<3>());
}

Vector6d PoseDifference(const Pose& T_true, const Pose& T_est) {
  Vector6d d;
  d.head<3>() = RotationToAxisAngle(T_true.linear() * T_est.linear().transpose());
  d.tail<3>() = T_true.translation() - T_est.translation();
  return d;
}

void PerturbTurntable(const Pose& T, double offset, const Vector6d& d, Pose* T_out, double* offset_out) {
  const Eigen::Vector3d omega = d(3) * T.linear().col(0) + d(4) * T.linear().col(1);
  const Eigen::Vector3d axis = AxisAngleToRotation(omega) * T.linear().col(2);
  *T_out = MakePose(TableAxisFrame(axis), T.translation() + d.head<3>());
  *offset_out = offset + d(5);
}

Vector6d TurntableDifference(const Pose& T_true, double offset_true, const Pose& T_est, double offset_est) {
  const Eigen::Vector3d a = T_est.linear().col(2), b = T_true.linear().col(2);
  const Eigen::Vector3d v = a.cross(b);
  const double angle = std::atan2(v.norm(), a.dot(b));
  const Eigen::Vector3d omega = v.norm() > 0 ? Eigen::Vector3d(v / v.norm() * angle) : Eigen::Vector3d::Zero();
  Vector6d d;
  d.head<3>() = T_true.translation() - T_est.translation();
  d(3) = omega.dot(T_est.linear().col(0));
  d(4) = omega.dot(T_est.linear().col(1));
  d(5) = std::remainder(offset_true - offset_est, 2.0 * M_PI);
  return d;
}

Eigen::MatrixXd PropagateCovariance(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                    const Eigen::MatrixXd& C, Eigen::MatrixXd* jacobian) {
  const int n = static_cast<int>(C.rows());
  Eigen::MatrixXd J;
  for (int k = 0; k < n; ++k) {
    if (!(C(k, k) > 0)) continue;
    const double h = std::sqrt(C(k, k));
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(n);
    dx(k) = h;
    const Eigen::VectorXd plus = f(dx);
    dx(k) = -h;
    const Eigen::VectorXd minus = f(dx);
    if (J.size() == 0) J = Eigen::MatrixXd::Zero(plus.size(), n);
    J.col(k) = (plus - minus) / (2.0 * h);
  }
  if (J.size() == 0) {
    if (jacobian) *jacobian = Eigen::MatrixXd();
    const Eigen::VectorXd y = f(Eigen::VectorXd::Zero(n));
    return Eigen::MatrixXd::Zero(y.size(), y.size());
  }
  if (jacobian) *jacobian = J;
  return J * C * J.transpose();
}

Eigen::Vector3d SigmaRotationDeg(const Matrix6d& c) {
  return c.diagonal().head<3>().cwiseMax(0.0).cwiseSqrt() * 180.0 / M_PI;
}
Eigen::Vector3d SigmaTranslationMm(const Matrix6d& c) { return c.diagonal().tail<3>().cwiseMax(0.0).cwiseSqrt(); }

namespace calib_internal {
void SetTurntableSigmas(TurntableResult* r) {
  const Eigen::VectorXd v = r->covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  r->sigma_centre_mm = v.head<3>();
  r->sigma_axis_rad = std::max(v(3), v(4));
  r->sigma_offset_rad = v(5);
}
}  // namespace calib_internal

TurntableResult CalibrateTurntableWithTip(const std::vector<TurntableFlangeTouch>& flange_touches,
                                          const std::vector<Eigen::Vector3d>& marks, const Eigen::Vector3d& tip,
                                          const Eigen::Matrix3d& tip_covariance) {
  auto touches = [&](const Eigen::Vector3d& t) {
    std::vector<TurntableTouch> out;
    for (const TurntableFlangeTouch& f : flange_touches) out.push_back({f.mark, f.reading_rad, f.T_base_flange * t});
    return out;
  };
  TurntableResult r = CalibrateTurntable(touches(tip), marks);
  const Eigen::MatrixXd inherited = PropagateCovariance(
      [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
        const TurntableResult p = CalibrateTurntable(touches(tip + d.head<3>()), marks);
        return TurntableDifference(p.T_base_table, p.encoder_offset_rad, r.T_base_table, r.encoder_offset_rad);
      },
      tip_covariance);
  r.covariance += inherited;
  calib_internal::SetTurntableSigmas(&r);
  return r;
}

namespace {
// Covariance of the chain's GT pose from the error vector x (24) with block-diagonal covariance C:
// `chain(x)` returns the perturbed T_cam_obj.
Matrix6d ChainCovariance(const std::function<Pose(const Eigen::VectorXd&)>& chain, const Eigen::MatrixXd& C) {
  const Pose nominal = chain(Eigen::VectorXd::Zero(C.rows()));
  // The chain is smooth: a fixed small step is exact to first order (no solver inside).
  Eigen::MatrixXd J(6, C.rows());
  const double h = 1e-6;
  for (int k = 0; k < C.rows(); ++k) {
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(C.rows());
    dx(k) = h;
    const Vector6d plus = PoseDifference(chain(dx), nominal);
    dx(k) = -h;
    const Vector6d minus = PoseDifference(chain(dx), nominal);
    J.col(k) = (plus - minus) / (2 * h);
  }
  return J * C * J.transpose();
}

Pose PerturbedPlacement(const GtChainUncertainty& u, const Eigen::VectorXd& he, const Eigen::VectorXd& table,
                        const Eigen::VectorXd& own) {
  Eigen::Matrix<double, 12, 1> up;
  up << he, table;
  return PerturbPose(u.T_table_obj, u.placement_d_upstream * up + own);
}
}  // namespace

Eigen::Matrix<double, 12, 12> PlacementUpstreamCovariance(const Matrix6d& hand_eye, const Matrix6d& turntable) {
  Eigen::Matrix<double, 12, 12> c = Eigen::Matrix<double, 12, 12>::Zero();
  c.topLeftCorner<6, 6>() = hand_eye;
  c.bottomRightCorner<6, 6>() = turntable;
  return c;
}

Matrix6d RobotRepeatabilityCovariance(double rotation_sigma_deg, double translation_sigma_mm) {
  Vector6d v;
  const double r = rotation_sigma_deg * M_PI / 180.0, t = translation_sigma_mm;
  v << r * r, r * r, r * r, t * t, t * t, t * t;
  return v.asDiagonal();
}

Matrix6d HandGtCovariance(const GtChainUncertainty& u, const Pose& T_base_flange, double reading) {
  // x = (hand-eye, turntable, placement's own, flange), 6 each.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(24, 24);
  C.block<6, 6>(0, 0) = u.hand_eye_covariance;
  C.block<6, 6>(6, 6) = u.turntable_covariance;
  C.block<6, 6>(12, 12) = u.placement_covariance_measurement;
  C.block<6, 6>(18, 18) = u.flange_covariance;
  return ChainCovariance(
      [&](const Eigen::VectorXd& x) {
        Pose T_base_table;
        double offset;
        PerturbTurntable(u.T_base_table, u.encoder_offset_rad, x.segment<6>(6), &T_base_table, &offset);
        const Pose T_table_obj = PerturbedPlacement(u, x.segment<6>(0), x.segment<6>(6), x.segment<6>(12));
        return ChainHandCamObj(PerturbPose(T_base_flange, x.segment<6>(18)), PerturbPose(u.T_flange_cam, x.segment<6>(0)),
                               T_base_table, reading, offset, T_table_obj);
      },
      C);
}

Matrix6d TopGtCovariance(const GtChainUncertainty& u, double reading) {
  // x = (top camera, hand-eye (through the placement), turntable, placement's own), 6 each.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(24, 24);
  C.block<6, 6>(0, 0) = u.top_camera_covariance;
  C.block<6, 6>(6, 6) = u.hand_eye_covariance;
  C.block<6, 6>(12, 12) = u.turntable_covariance;
  C.block<6, 6>(18, 18) = u.placement_covariance_measurement;
  return ChainCovariance(
      [&](const Eigen::VectorXd& x) {
        Pose T_base_table;
        double offset;
        PerturbTurntable(u.T_base_table, u.encoder_offset_rad, x.segment<6>(12), &T_base_table, &offset);
        const Pose T_table_obj = PerturbedPlacement(u, x.segment<6>(6), x.segment<6>(12), x.segment<6>(18));
        return ChainTopCamObj(PerturbPose(u.T_base_cam_top, x.segment<6>(0)), T_base_table, reading, offset, T_table_obj);
      },
      C);
}

}  // namespace dlppf
