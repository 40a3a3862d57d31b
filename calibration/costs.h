// Internal: the cost functors of the calibration problems (each unit-tested against numeric
// differentiation in tests/calibration).
#ifndef DLPPF_CALIBRATION_COSTS_H_
#define DLPPF_CALIBRATION_COSTS_H_

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

#include "calibration/ceres_util.h"
#include "src/core/camera.h"
#include "src/core/pose.h"

namespace dlppf {
namespace calib_internal {

// Pivot: r = R_i t + p_i - c (mm).
struct PivotCost {
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  template <typename T>
  bool operator()(const T* t, const T* c, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = R(i, 0) * t[0] + R(i, 1) * t[1] + R(i, 2) * t[2] + T(p[i]) - c[i];
    return true;
  }
  static ceres::CostFunction* Create(const Pose& T_base_flange) {
    return new ceres::AutoDiffCostFunction<PivotCost, 3, 3, 3>(new PivotCost{T_base_flange.linear(), T_base_flange.translation()});
  }
};

// The rotation about the unit axis a by angle theta applied to x (Rodrigues), templated.
template <typename T>
void RotateAbout(const T* a, const T& theta, const T* x, T* y) {
  const T aa[3] = {a[0] * theta, a[1] * theta, a[2] * theta};
  ceres::AngleAxisRotatePoint(aa, x, y);
}

// The table frame's x axis for axis a: base x projected onto the plane orthogonal to a (unit).
template <typename T>
void TableX(const T* a, T* x) {
  const T d = a[0];
  x[0] = T(1.0) - d * a[0];
  x[1] = -d * a[1];
  x[2] = -d * a[2];
  const T n = ceres::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  x[0] /= n;
  x[1] /= n;
  x[2] /= n;
}

// Turntable touch: r = c + B(a) Rz(reading + offset) m - p (mm), with B(a) = [x(a), a x x(a), a].
struct TurntableTouchCost {
  Eigen::Vector3d m;    // mark in the table frame
  double reading;
  Eigen::Vector3d p;    // touched point, base frame
  template <typename T>
  bool operator()(const T* a, const T* c, const T* offset, T* r) const {
    T ex[3];
    TableX(a, ex);
    const T ey[3] = {a[1] * ex[2] - a[2] * ex[1], a[2] * ex[0] - a[0] * ex[2], a[0] * ex[1] - a[1] * ex[0]};
    const T th = T(reading) + offset[0];
    const T ct = ceres::cos(th), st = ceres::sin(th);
    const T mx = ct * T(m.x()) - st * T(m.y()), my = st * T(m.x()) + ct * T(m.y()), mz = T(m.z());
    for (int i = 0; i < 3; ++i) r[i] = c[i] + ex[i] * mx + ey[i] * my + a[i] * mz - T(p[i]);
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::Vector3d& m, double reading, const Eigen::Vector3d& p) {
    return new ceres::AutoDiffCostFunction<TurntableTouchCost, 3, 3, 3, 1>(new TurntableTouchCost{m, reading, p});
  }
};

// Pinhole projection residual (px) of a camera-frame point.
template <typename T>
void ProjectResidual(const PinholeIntrinsics& K, const T* X, const Eigen::Vector2d& u, T* r);

// Turntable from a board on the disc: X_cam = T_cam_base (c + B(a) Rz(reading) (Rz(yaw) Rx(pi) P + (x, y, 0))).
struct TurntableBoardCost {
  PinholeIntrinsics K;
  Eigen::Vector3d P;
  Eigen::Vector2d u;
  Eigen::Matrix3d R_cam_base;
  Eigen::Vector3d t_cam_base;
  double reading;
  template <typename T>
  bool operator()(const T* a, const T* c, const T* b, T* r) const {
    // The board on the disc: flat, printed side up (its z into the disc), at (x, y) turned by yaw.
    const T cy = ceres::cos(b[2]), sy = ceres::sin(b[2]);
    const T px = T(P.x()), py = -T(P.y());  // Rx(pi): (x, y, 0) -> (x, -y, 0)
    const T xt = cy * px - sy * py + b[0], yt = sy * px + cy * py + b[1];
    const T cr = ceres::cos(T(reading)), sr = ceres::sin(T(reading));
    const T xr = cr * xt - sr * yt, yr = sr * xt + cr * yt;
    T ex[3];
    TableX(a, ex);
    const T ey[3] = {a[1] * ex[2] - a[2] * ex[1], a[2] * ex[0] - a[0] * ex[2], a[0] * ex[1] - a[1] * ex[0]};
    T Xb[3], Xc[3];
    for (int i = 0; i < 3; ++i) Xb[i] = c[i] + ex[i] * xr + ey[i] * yr;
    for (int i = 0; i < 3; ++i)
      Xc[i] = T(R_cam_base(i, 0)) * Xb[0] + T(R_cam_base(i, 1)) * Xb[1] + T(R_cam_base(i, 2)) * Xb[2] + T(t_cam_base[i]);
    ProjectResidual(K, Xc, u, r);
    return true;
  }
  static ceres::CostFunction* Create(const PinholeIntrinsics& K, const Eigen::Vector3d& P, const Eigen::Vector2d& u,
                                     const Pose& T_base_cam, double reading) {
    const Pose inv = T_base_cam.inverse();
    return new ceres::AutoDiffCostFunction<TurntableBoardCost, 2, 3, 3, 3>(
        new TurntableBoardCost{K, P, u, inv.linear(), inv.translation(), reading});
  }
};

// Pinhole projection residual (px) of a camera-frame point.
template <typename T>
void ProjectResidual(const PinholeIntrinsics& K, const T* X, const Eigen::Vector2d& u, T* r) {
  r[0] = T(K.fx) * X[0] / X[2] + T(K.cx) - T(u.x());
  r[1] = T(K.fy) * X[1] / X[2] + T(K.cy) - T(u.y());
}

// Eye-in-hand reprojection: X_cam = T_flange_cam^-1 T_base_flange_i^-1 T_base_board P.
struct HandEyeReprojectionCost {
  PinholeIntrinsics K;
  Eigen::Vector3d P;               // corner, board frame
  Eigen::Vector2d u;               // detected pixel
  Eigen::Matrix3d R_flange_base;   // T_base_flange_i^-1
  Eigen::Vector3d t_flange_base;
  template <typename T>
  bool operator()(const T* q_fc, const T* t_fc, const T* q_bb, const T* t_bb, T* r) const {
    const T Pj[3] = {T(P.x()), T(P.y()), T(P.z())};
    T Xb[3], Xf[3], Xc[3];
    Transform(q_bb, t_bb, Pj, Xb);
    for (int i = 0; i < 3; ++i)
      Xf[i] = T(R_flange_base(i, 0)) * Xb[0] + T(R_flange_base(i, 1)) * Xb[1] + T(R_flange_base(i, 2)) * Xb[2] + T(t_flange_base[i]);
    InverseTransform(q_fc, t_fc, Xf, Xc);
    ProjectResidual(K, Xc, u, r);
    return true;
  }
  static ceres::CostFunction* Create(const PinholeIntrinsics& K, const Eigen::Vector3d& P, const Eigen::Vector2d& u,
                                     const Pose& T_base_flange) {
    const Pose inv = T_base_flange.inverse();
    return new ceres::AutoDiffCostFunction<HandEyeReprojectionCost, 2, 4, 3, 4, 3>(
        new HandEyeReprojectionCost{K, P, u, inv.linear(), inv.translation()});
  }
};

// Eye-to-hand reprojection: X_cam = T_base_cam^-1 T_base_flange_i T_flange_board P.
struct TopCameraReprojectionCost {
  PinholeIntrinsics K;
  Eigen::Vector3d P;
  Eigen::Vector2d u;
  Eigen::Matrix3d R_base_flange;
  Eigen::Vector3d t_base_flange;
  template <typename T>
  bool operator()(const T* q_bc, const T* t_bc, const T* q_fb, const T* t_fb, T* r) const {
    const T Pj[3] = {T(P.x()), T(P.y()), T(P.z())};
    T Xf[3], Xb[3], Xc[3];
    Transform(q_fb, t_fb, Pj, Xf);
    for (int i = 0; i < 3; ++i)
      Xb[i] = T(R_base_flange(i, 0)) * Xf[0] + T(R_base_flange(i, 1)) * Xf[1] + T(R_base_flange(i, 2)) * Xf[2] + T(t_base_flange[i]);
    InverseTransform(q_bc, t_bc, Xb, Xc);
    ProjectResidual(K, Xc, u, r);
    return true;
  }
  static ceres::CostFunction* Create(const PinholeIntrinsics& K, const Eigen::Vector3d& P, const Eigen::Vector2d& u,
                                     const Pose& T_base_flange) {
    return new ceres::AutoDiffCostFunction<TopCameraReprojectionCost, 2, 4, 3, 4, 3>(
        new TopCameraReprojectionCost{K, P, u, T_base_flange.linear(), T_base_flange.translation()});
  }
};

// Placement point-to-plane: the scene point s (base frame, already through the view's rotated table
// frame: s_table = T_table_k^-1 s) against the model point m with normal n (object frame):
// r = n . (T_table_obj^-1 s_table - m) (mm).
struct PlacementPointToPlaneCost {
  Eigen::Vector3d s_table;
  Eigen::Vector3d m, n;
  template <typename T>
  bool operator()(const T* q, const T* t, T* r) const {
    const T s[3] = {T(s_table.x()), T(s_table.y()), T(s_table.z())};
    T x[3];
    InverseTransform(q, t, s, x);
    r[0] = T(n.x()) * (x[0] - T(m.x())) + T(n.y()) * (x[1] - T(m.y())) + T(n.z()) * (x[2] - T(m.z()));
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::Vector3d& s_table, const Eigen::Vector3d& m, const Eigen::Vector3d& n) {
    return new ceres::AutoDiffCostFunction<PlacementPointToPlaneCost, 1, 4, 3>(new PlacementPointToPlaneCost{s_table, m, n});
  }
};

}  // namespace calib_internal
}  // namespace dlppf

#endif  // DLPPF_CALIBRATION_COSTS_H_
