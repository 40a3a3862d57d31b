// The calibrations' covariances are claims: each is checked against the true error over many seeds
// (normalised errors of RMS about 1, 95 % within 2 sigma) on synthetic measurements with the error
// sources the simulated rig has (a per-view robot pose error shared by every corner of the view, the
// tool tip's error shared by every touch), and the propagation helpers against exact answers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "calibration/calibration.h"
#include "calibration/ceres_util.h"
#include "src/core/error.h"

namespace dlppf {
namespace {

Eigen::Vector3d Gaussian3(std::mt19937_64* rng, double sigma) {
  std::normal_distribution<double> g(0.0, sigma);
  return Eigen::Vector3d(g(*rng), g(*rng), g(*rng));
}

// Pools z = error / sigma per component.
struct ZScores {
  std::vector<double> z;
  void Add(const Eigen::VectorXd& error, const Eigen::MatrixXd& cov) {
    for (int i = 0; i < error.size(); ++i) z.push_back(error(i) / std::sqrt(cov(i, i)));
  }
  double Rms() const {
    double s = 0;
    for (double v : z) s += v * v;
    return std::sqrt(s / z.size());
  }
  double WithinTwo() const {
    int n = 0;
    for (double v : z) n += std::abs(v) <= 2.0;
    return static_cast<double>(n) / z.size();
  }
};

TEST(UncertaintyTest, PerturbationsAndDifferencesAreInverse) {
  std::mt19937_64 rng(4);
  const Pose T = MakePose(AxisAngleToRotation({0.3, -1.2, 0.5}), {100, -40, 800});
  Vector6d d;
  d << 0.01, -0.02, 0.005, 0.3, -0.1, 0.2;
  EXPECT_LT((PoseDifference(PerturbPose(T, d), T) - d).norm(), 1e-12);
  const Pose table = MakePose(TableAxisFrame(Eigen::Vector3d(0.01, -0.02, 1).normalized()), {600, 0, 20});
  Pose t2;
  double o2;
  PerturbTurntable(table, 0.006, d, &t2, &o2);
  EXPECT_LT((TurntableDifference(t2, o2, table, 0.006) - d).norm(), 1e-9);
  EXPECT_NEAR(o2, 0.006 + d(5), 1e-15);
}

TEST(UncertaintyTest, PropagationIsExactForALinearMap) {
  Eigen::MatrixXd A(2, 3);
  A << 1, 2, 0, -1, 0.5, 3;
  Eigen::Matrix3d C;
  C << 4, 1, 0, 1, 2, 0.5, 0, 0.5, 1;
  Eigen::MatrixXd J;
  const Eigen::MatrixXd out =
      PropagateCovariance([&](const Eigen::VectorXd& x) -> Eigen::VectorXd { return A * x + Eigen::Vector2d(5, 6); }, C, &J);
  EXPECT_LT((J - A).norm(), 1e-9);
  EXPECT_LT((out - A * C * A.transpose()).norm(), 1e-9);
}

// y = x + noise, one residual per measurement.
struct OffsetCost {
  double y;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = x[0] - T(y);
    return true;
  }
};

// The jackknife over clusters against the exact answer: two clusters of measurements of one mean, each
// cluster offset as a whole (variance of the mean = that of the cluster offsets / 2, whatever the count
// per cluster); and where one cluster alone fixes a parameter, the classical covariance instead.
TEST(UncertaintyTest, ClusterJackknifeAndItsFallback) {
  using namespace calib_internal;
  double x[1] = {0.0}, y[1] = {0.0};
  ceres::Problem problem;
  ResidualClusters clusters(2);
  const double offsets[2] = {-1.0, 1.0};
  for (int c = 0; c < 2; ++c)
    for (int i = 0; i < 50; ++i)
      clusters[c].push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<OffsetCost, 1, 1>(new OffsetCost{offsets[c] + 0.01 * (i % 5 - 2)}), nullptr, x));
  Solve(&problem);
  Eigen::MatrixXd cov;
  ASSERT_TRUE(JointCovariance(&problem, {x}, clusters, &cov));
  // Leave-one-out moves the mean by 1 either way: (G - 1) / G sum = 1/2 (1 + 1) = 1.
  EXPECT_NEAR(cov(0, 0), 1.0, 1e-6);
  Eigen::MatrixXd classical;
  ASSERT_TRUE(JointCovariance(&problem, {x}, {}, &classical));
  EXPECT_LT(classical(0, 0), 0.02);  // counts 100 independent measurements: far too small
  // A second parameter measured by the second cluster only: no jackknife, the classical covariance.
  clusters[1].push_back(
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OffsetCost, 1, 1>(new OffsetCost{3.0}), nullptr, y));
  clusters[1].push_back(
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OffsetCost, 1, 1>(new OffsetCost{3.2}), nullptr, y));
  Solve(&problem);
  ASSERT_TRUE(JointCovariance(&problem, {x, y}, clusters, &cov));
  ASSERT_TRUE(JointCovariance(&problem, {x, y}, {}, &classical));
  EXPECT_LT((cov - classical).norm(), 1e-12);
}

// Hand-eye from synthetic corners: every view's flange pose is off by the robot's repeatability (the
// same for all its corners), every corner by pixel noise. The classical covariance would count each
// view's pose error once per corner; the cluster jackknife by view must be honest.
TEST(UncertaintyTest, HandEyeCovarianceIsHonestUnderPerViewRobotError) {
  CharucoBoardSpec board;
  PinholeIntrinsics K;
  K.fx = K.fy = 600;
  K.cx = 319.5;
  K.cy = 239.5;
  K.width = 640;
  K.height = 480;
  const Pose T_flange_cam_true = MakePose(AxisAngleToRotation({0.01, -0.02, 0.03}), {0, 60, 40});
  const Pose T_base_board = MakePose(AxisAngleToRotation({M_PI, 0, 0}), {320, 320, 0.5});
  const Eigen::Vector3d centre = T_base_board * Eigen::Vector3d(105, 75, 0);
  ZScores zs;
  for (int seed = 1; seed <= 60; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> px(0.0, 0.1);
    std::vector<BoardView> views;
    for (int i = 0; i < 15; ++i) {
      const double el = (50 + 40 * u(rng)) * M_PI / 180, az = 2 * M_PI * u(rng), dist = 320 + 120 * u(rng);
      const Eigen::Vector3d eye = centre + dist * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Pose T_base_cam = LookAt(eye, centre, Eigen::Vector3d(std::cos(az + 1.0 * (u(rng) - 0.5)), std::sin(az), 0).normalized());
      const Pose commanded = T_base_cam * T_flange_cam_true.inverse();
      Vector6d noise;
      noise << Gaussian3(&rng, 0.02 * M_PI / 180), Gaussian3(&rng, 0.05);
      const Pose T_cam_board = (PerturbPose(commanded, noise) * T_flange_cam_true).inverse() * T_base_board;
      BoardView v;
      v.T_base_flange = commanded;
      for (int id = 0; id < board.NumCorners(); ++id) {
        v.corners.ids.push_back(id);
        v.corners.pixels.push_back(K.Project(T_cam_board * board.Corner(id)) + Eigen::Vector2d(px(rng), px(rng)));
      }
      views.push_back(v);
    }
    const HandEyeResult r = CalibrateHandEye(views, board, K);
    zs.Add(PoseDifference(T_flange_cam_true, r.T_flange_cam), r.covariance);
  }
  std::printf("hand-eye over 60 seeds: z RMS %.2f, %.1f %% within 2\n", zs.Rms(), 100 * zs.WithinTwo());
  EXPECT_GT(zs.Rms(), 0.7);
  EXPECT_LT(zs.Rms(), 1.3);
  EXPECT_GT(zs.WithinTwo(), 0.9);
}

// The touches share the calibrated tool tip: its error moves the centre as a whole and must be in the
// centre's covariance (CalibrateTurntableWithTip); the touches' own scatter alone is far too small.
TEST(UncertaintyTest, TurntableCarriesTheToolTipsError) {
  const std::vector<Eigen::Vector3d> marks = {{150, 0, 0}, {-75, 129.9, 0}, {-75, -129.9, 0}};
  const Pose table = MakePose(Eigen::Matrix3d::Identity(), {600, 0, 20});
  const Eigen::Vector3d tip_true(1.5, -2.0, 185.0);
  const Eigen::Matrix3d tip_cov = Eigen::Vector3d(0.01, 0.012, 0.014).asDiagonal();  // mm^2
  const Eigen::Matrix3d down = AxisAngleToRotation({M_PI, 0, 0});
  ZScores with_tip, without;
  for (int seed = 1; seed <= 60; ++seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<TurntableFlangeTouch> touches;
    for (int k = 0; k < 12; ++k) {
      const double reading = 2 * M_PI * k / 12;
      for (size_t j = 0; j < marks.size(); ++j) {
        const Eigen::Vector3d p = TableToBase(table, reading, 0.006) * marks[j] + Gaussian3(&rng, 0.02);
        const Eigen::Matrix3d R = AxisAngleToRotation(Gaussian3(&rng, 0.1)) * down;
        touches.push_back({static_cast<int>(j), reading, MakePose(R, p - R * tip_true)});
      }
    }
    // The tip as a pivot calibration would give it: off by its covariance.
    const Eigen::Vector3d tip = tip_true + Eigen::Vector3d(0.1 * g(rng), std::sqrt(0.012) * g(rng), std::sqrt(0.014) * g(rng));
    const TurntableResult r = CalibrateTurntableWithTip(touches, marks, tip, tip_cov);
    const Vector6d d = TurntableDifference(table, 0.006, r.T_base_table, r.encoder_offset_rad);
    with_tip.Add(d.head<3>(), r.covariance.topLeftCorner<3, 3>());
    std::vector<TurntableTouch> fixed;
    for (const TurntableFlangeTouch& t : touches) fixed.push_back({t.mark, t.reading_rad, t.T_base_flange * tip});
    const TurntableResult alone = CalibrateTurntable(fixed, marks);
    without.Add(d.head<3>(), alone.covariance.topLeftCorner<3, 3>());
  }
  std::printf("turntable centre over 60 seeds: z RMS %.2f (%.1f %% within 2); without the tip's error %.2f\n", with_tip.Rms(),
              100 * with_tip.WithinTwo(), without.Rms());
  EXPECT_GT(with_tip.Rms(), 0.7);
  EXPECT_LT(with_tip.Rms(), 1.3);
  EXPECT_GT(with_tip.WithinTwo(), 0.9);
  EXPECT_GT(without.Rms(), 2.0);  // the unmodelled error source the covariance used to miss
}

// The GT pose's covariance against Monte Carlo through the same chain.
TEST(UncertaintyTest, GtCovarianceMatchesMonteCarlo) {
  GtChainUncertainty u;
  u.T_flange_cam = MakePose(Eigen::Matrix3d::Identity(), {0, 60, 40});
  u.T_base_table = MakePose(Eigen::Matrix3d::Identity(), {600, 0, 20});
  u.encoder_offset_rad = 0.006;
  u.T_table_obj = MakePose(AxisAngleToRotation({0, 0, 0.3}), {2, -1, 60});
  u.T_base_cam_top = LookAt({600, 0, 1100}, {600, 0, 0}, {-1, 0, 0});
  Vector6d he, tt, pl, fl;
  he << 1e-6, 2e-6, 1e-6, 0.01, 0.02, 0.01;
  tt << 0.01, 0.01, 0.02, 1e-7, 1e-7, 4e-8;
  pl << 4e-6, 4e-6, 1e-5, 0.003, 0.003, 0.01;
  fl = RobotRepeatabilityCovariance(0.01, 0.02).diagonal();
  u.hand_eye_covariance = he.asDiagonal();
  u.turntable_covariance = tt.asDiagonal();
  u.placement_covariance_measurement = pl.asDiagonal();
  u.flange_covariance = fl.asDiagonal();
  u.placement_d_upstream.setZero();
  u.placement_d_upstream(5, 8) = 0.8;  // the placement absorbs most of the centre's height error
  u.placement_d_upstream(3, 0) = -30;  // and of the hand-eye's tilt
  const Pose T_base_flange = LookAt({450, 0, 350}, {600, 0, 80}, {1, 0, 0}) * u.T_flange_cam.inverse();
  const double reading = 0.7;
  const Matrix6d C = HandGtCovariance(u, T_base_flange, reading);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  auto draw = [&](const Vector6d& var) {
    Vector6d d;
    for (int k = 0; k < 6; ++k) d(k) = std::sqrt(var(k)) * g(rng);
    return d;
  };
  const Pose nominal =
      ChainHandCamObj(T_base_flange, u.T_flange_cam, u.T_base_table, reading, u.encoder_offset_rad, u.T_table_obj);
  Matrix6d mc = Matrix6d::Zero();
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Vector6d dh = draw(he), dt = draw(tt), dp = draw(pl), df = draw(fl);
    Eigen::Matrix<double, 12, 1> up;
    up << dh, dt;
    Pose table;
    double offset;
    PerturbTurntable(u.T_base_table, u.encoder_offset_rad, dt, &table, &offset);
    const Pose T = ChainHandCamObj(PerturbPose(T_base_flange, df), PerturbPose(u.T_flange_cam, dh), table, reading, offset,
                                   PerturbPose(u.T_table_obj, u.placement_d_upstream * up + dp));
    const Vector6d e = PoseDifference(T, nominal);
    mc += e * e.transpose() / n;
  }
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(C(k, k), mc(k, k), 0.05 * mc(k, k)) << "component " << k;
}

}  // namespace
}  // namespace dlppf
