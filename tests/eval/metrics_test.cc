// Hand-computed cases for every pose error, and the real LM-O eval meshes against brute force.
#include "eval/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "src/core/ply.h"
#include "src/sim/render_scene.h"
#include "src/sim/renderer.h"

namespace dlppf {
namespace {

Pose Rot(const Eigen::Vector3d& axis, double deg, const Eigen::Vector3d& t = Eigen::Vector3d::Zero()) {
  return MakePose(Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized()).toRotationMatrix(), t);
}

// Six points on the axes at distance 10: rotations about an axis move four of them by 2*10*sin(a/2).
std::vector<Eigen::Vector3d> AxisPoints() {
  return {{10, 0, 0}, {-10, 0, 0}, {0, 10, 0}, {0, -10, 0}, {0, 0, 10}, {0, 0, -10}};
}

TEST(MetricsTest, IdentityGivesZeroErrors) {
  const Pose T = Rot({1, 2, 3}, 40, {10, -20, 500});
  const ModelPoints model(AxisPoints());
  EXPECT_NEAR(RotationErrorDeg(T.linear(), T.linear()), 0.0, 1e-6);
  EXPECT_EQ(TranslationErrorMm(T.translation(), T.translation()), 0.0);
  EXPECT_NEAR(Add(T, T, model.pts()), 0.0, 1e-12);
  EXPECT_NEAR(Adds(T, T, model), 0.0, 1e-12);
  EXPECT_NEAR(Mssd(T, T, model.pts(), {Pose::Identity()}), 0.0, 1e-12);
  const PinholeIntrinsics K{640, 480, 600, 600, 320, 240};
  EXPECT_NEAR(Mspd(T, T, K, model.pts(), {Pose::Identity()}), 0.0, 1e-9);
  EXPECT_TRUE(CmDegCorrect(T, T, 5, 5));
}

TEST(MetricsTest, PureTranslation) {
  const Pose gt = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 600});
  const Pose est = MakePose(Eigen::Matrix3d::Identity(), {30, 40, 600});  // 50 mm off
  const ModelPoints model(AxisPoints());
  EXPECT_DOUBLE_EQ(TranslationErrorMm(est.translation(), gt.translation()), 50.0);
  EXPECT_DOUBLE_EQ(RotationErrorDeg(est.linear(), gt.linear()), 0.0);
  EXPECT_NEAR(Add(est, gt, model.pts()), 50.0, 1e-12);
  EXPECT_NEAR(Mssd(est, gt, model.pts(), {Pose::Identity()}), 50.0, 1e-12);
  // ADD-S: each GT point's nearest estimated point. GT (10,0,0) -> nearest of the estimates shifted by
  // (30, 40, 0): computed in full below.
  double expected = 0;
  for (const auto& p : model.pts()) {
    double best = 1e9;
    for (const auto& q : model.pts()) best = std::min(best, ((gt * p) - (est * q)).norm());
    expected += best / 6;
  }
  EXPECT_NEAR(Adds(est, gt, model), expected, 1e-12);
  EXPECT_LT(Adds(est, gt, model), 50.0);
  // Strictly below the threshold: exactly 50 mm is not within 5 cm.
  EXPECT_FALSE(CmDegCorrect(est, gt, 5, 5));
  EXPECT_TRUE(CmDegCorrect(est, gt, 5.0001, 5));
  // MSPD of a pure lateral shift at depth 600 with f = 600: 30 px and 40 px -> 50 px for every point
  // at depth 600, more for the point nearer to the camera.
  const PinholeIntrinsics K{640, 480, 600, 600, 320, 240};
  EXPECT_NEAR(Mspd(est, gt, K, model.pts(), {Pose::Identity()}), 50.0 * 600.0 / 590.0, 1e-9);
  EXPECT_NEAR(TranslationErrorPerAxisMm(est, gt).x(), 30.0, 1e-12);
}

// Real GT rotations are not exactly orthonormal. bop_toolkit's re = arccos((tr(R_est inv(R_gt)) - 1) / 2):
// for R_gt = 1.001 R and R_est = R, tr(R inv(1.001 R)) = 3 / 1.001, so re = arccos((3 / 1.001 - 1) / 2)
// = 3.137 deg, where the transpose's (3.003 - 1) / 2 > 1 would clip to 0.
TEST(MetricsTest, RotationErrorOnNonOrthonormalGtIsBopToolkits) {
  const Eigen::Matrix3d R = Rot({1, 2, 3}, 40, {0, 0, 0}).linear();
  const Eigen::Matrix3d R_gt = 1.001 * R;
  const double expected = std::acos(0.5 * (3.0 / 1.001 - 1.0)) * 180.0 / M_PI;
  EXPECT_NEAR(expected, 3.1370, 1e-4);
  EXPECT_NEAR(RotationErrorDeg(R, R_gt), expected, 1e-9);
  // A 1.6 deg estimate error about x against the same scaled GT: tr(R Rx inv(1.001 R)) = tr(Rx) / 1.001.
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(1.6 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const double c = 0.5 * ((1.0 + 2.0 * std::cos(1.6 * M_PI / 180)) / 1.001 - 1.0);
  EXPECT_NEAR(RotationErrorDeg(R * Rx, R_gt), std::acos(c) * 180.0 / M_PI, 1e-9);
  EXPECT_GT(RotationErrorDeg(R * Rx, R_gt), 3.0);
}

class RotationAxisTest : public ::testing::TestWithParam<int> {};

TEST_P(RotationAxisTest, PureRotationAboutEachAxis) {
  const int axis = GetParam();
  const Pose gt = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 500});
  const Pose est = gt * Rot(Eigen::Vector3d::Unit(axis), 30);
  const ModelPoints model(AxisPoints());
  EXPECT_NEAR(RotationErrorDeg(est.linear(), gt.linear()), 30.0, 1e-9);
  const double chord = 2 * 10 * std::sin(15 * M_PI / 180);  // four of six points move by the chord
  EXPECT_NEAR(Add(est, gt, model.pts()), 4 * chord / 6, 1e-12);
  EXPECT_NEAR(Mssd(est, gt, model.pts(), {Pose::Identity()}), chord, 1e-12);
  EXPECT_NEAR(RotationErrorPerAxisDeg(est, gt)[axis], 30.0, 1e-9);
  EXPECT_NEAR(RotationErrorPerAxisDeg(est, gt).norm(), 30.0, 1e-9);
  EXPECT_TRUE(CmDegCorrect(est, gt, 5, 30.001));
  EXPECT_FALSE(CmDegCorrect(est, gt, 5, 30.0 - 1e-6));
}

INSTANTIATE_TEST_SUITE_P(XYZ, RotationAxisTest, ::testing::Values(0, 1, 2));

TEST(MetricsTest, SymmetricObjectFlippedBySymmetry) {
  // A box-like point set with the half-turn symmetry about z: ADD fails, ADD-S and MSSD pass.
  std::vector<Eigen::Vector3d> pts;
  for (int x : {-1, 1})
    for (int y : {-1, 1})
      for (int z : {-1, 1}) pts.emplace_back(40.0 * x, 20.0 * y, 60.0 * z);
  const ModelPoints model(pts);
  const Pose gt = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 700});
  const Pose sym = Rot({0, 0, 1}, 180);
  const Pose est = gt * sym;
  EXPECT_NEAR(Add(est, gt, pts), 2 * std::sqrt(40.0 * 40 + 20.0 * 20), 1e-9);
  EXPECT_NEAR(Adds(est, gt, model), 0.0, 1e-9);
  EXPECT_NEAR(AddOrAdds(est, gt, model, /*symmetric=*/true), 0.0, 1e-9);
  EXPECT_GT(AddOrAdds(est, gt, model, /*symmetric=*/false), 80.0);
  EXPECT_NEAR(Mssd(est, gt, pts, {Pose::Identity(), sym}), 0.0, 1e-9);
  EXPECT_GT(Mssd(est, gt, pts, {Pose::Identity()}), 80.0);
  const PinholeIntrinsics K{640, 480, 600, 600, 320, 240};
  EXPECT_NEAR(Mspd(est, gt, K, pts, {Pose::Identity(), sym}), 0.0, 1e-9);
}

TEST(MetricsTest, VsdOfAPlateSeenFrontally) {
  // A 100 x 100 mm plate 500 mm away; the test depth is the plate itself (fully visible).
  TriangleMesh plate;
  plate.vertices = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
  plate.faces = {{0, 1, 2}, {0, 2, 3}};
  RenderScene scene;
  scene.AddInstance(scene.AddMesh(plate), Pose::Identity(), 0);
  scene.Commit();
  const PinholeIntrinsics K{200, 200, 300, 300, 99.5, 99.5};
  const ModelDepthRenderer render = [&](const Pose& T_cam_obj, const PinholeIntrinsics& k) {
    return RenderInstanceDepth(scene, 0, k, T_cam_obj.inverse(), {0, 0, k.width, k.height}, 1);
  };
  const Pose gt = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 500});
  const DepthImage test = render(gt, K);
  const std::vector<double> taus = {5.0, 20.0};
  // Identical pose: error 0 for every tau.
  for (double e : Vsd(gt, gt, test, K, 15.0, taus, render)) EXPECT_NEAR(e, 0.0, 1e-12);
  // 10 mm further away: the estimate is visible (behind the test surface by less than delta) on almost
  // the same pixels; every distance differs by ~10 mm: cost 1 for tau 5, 0 for tau 20.
  const Pose farther = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 510});
  const std::vector<double> e = Vsd(farther, gt, test, K, 15.0, taus, render);
  EXPECT_GT(e[0], 0.99);
  // Tau 20: only the pixels of the GT silhouette that the (smaller, farther) estimate does not cover:
  // 1 - (58 / 60)^2 with the plate 60 px wide at 500 mm and 58.8 px at 510 mm.
  EXPECT_GT(e[1], 0.03);
  EXPECT_LT(e[1], 0.08);
  // Shifted sideways by half its width: half the union is not shared.
  const Pose side = MakePose(Eigen::Matrix3d::Identity(), {50, 0, 500});
  const std::vector<double> s = Vsd(side, gt, test, K, 15.0, taus, render);
  EXPECT_NEAR(s[1], 2.0 / 3.0, 0.03);  // |A xor B| / |A u B| for two squares overlapping by half
  // Nothing visible anywhere: error 1.
  const Pose behind = MakePose(Eigen::Matrix3d::Identity(), {0, 0, -500});
  const DepthImage empty(K.width, K.height);
  for (double v : Vsd(behind, behind, empty, K, 15.0, taus, render)) EXPECT_EQ(v, 1.0);
}

// On the real LM-O eval meshes: ADD, ADD-S and MSSD of perturbed poses equal brute-force loops.
TEST(MetricsTest, LmoEvalMeshesMatchBruteForce) {
  const BopPaths paths(std::string(DLPPF_SHARED_DIR) + "/data/lmo");
  const ModelsInfo info = ReadModelsInfo(paths.ModelsInfo("eval"));
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int obj : {1, 10, 11}) {  // ape, and the two symmetric ones (eggbox, glue)
    const TriangleMesh mesh = ReadPly(paths.ModelPly(obj, "eval"));
    std::vector<Eigen::Vector3d> pts;
    for (size_t i = 0; i < mesh.vertices.size(); i += 3) pts.push_back(mesh.vertices[i].cast<double>());
    const ModelPoints model(pts);
    const std::vector<Pose> syms = GetSymmetryTransformations(info.at(obj));
    const Pose gt = Rot({g(rng), g(rng), g(rng)}, 70, {20, -10, 800});
    const Pose est = gt * Rot({g(rng), g(rng), g(rng)}, 7, {3, -4, 5});
    double add = 0, adds = 0;
    for (const auto& p : pts) {
      add += ((est * p) - (gt * p)).norm();
      double best = 1e18;
      for (const auto& q : pts) best = std::min(best, ((gt * p) - (est * q)).norm());
      adds += best;
    }
    double mssd = 1e18;
    for (const Pose& S : syms) {
      double worst = 0;
      for (const auto& p : pts) worst = std::max(worst, ((est * p) - (gt * (S * p))).norm());
      mssd = std::min(mssd, worst);
    }
    EXPECT_NEAR(Add(est, gt, pts), add / pts.size(), 1e-9) << obj;
    EXPECT_NEAR(Adds(est, gt, model), adds / pts.size(), 1e-9) << obj;
    EXPECT_NEAR(Mssd(est, gt, pts, syms), mssd, 1e-9) << obj;
    EXPECT_EQ(syms.size(), info.at(obj).symmetries_discrete.size() + 1);
  }
}

}  // namespace
}  // namespace dlppf
