// Calibration: each cost functor against numeric differentiation, each solver on exact and noisy
// synthetic data, degenerate geometry detected, and the whole chain on the simulated rig's
// measurements (rendered ChArUco images, tip touches, D435 clouds) against the simulator's truth.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <random>

#include "calibration/calibration.h"
#include "calibration/costs.h"
#include "calibration/io.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/mesh.h"
#include "src/core/ply.h"
#include "datasets/bop_images.h"
#include "src/rig/calibration_sim.h"

namespace dlppf {
namespace {
using namespace calib_internal;

Eigen::Matrix3d RandomRotation(std::mt19937_64* rng, double max_deg) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  return Eigen::AngleAxisd(max_deg * M_PI / 180 * u(*rng), Eigen::Vector3d(g(*rng), g(*rng), g(*rng)).normalized()).toRotationMatrix();
}

// Compares the autodiff Jacobians of `cost` with central differences of the same functor.
void ExpectJacobiansMatchNumeric(ceres::CostFunction* autodiff, ceres::CostFunction* numeric, std::vector<double*> params) {
  const int m = autodiff->num_residuals();
  std::vector<std::vector<double>> ja, jn;
  std::vector<double*> pa, pn;
  for (int size : autodiff->parameter_block_sizes()) {
    ja.emplace_back(m * size);
    jn.emplace_back(m * size);
  }
  for (auto& j : ja) pa.push_back(j.data());
  for (auto& j : jn) pn.push_back(j.data());
  std::vector<double> ra(m), rn(m);
  ASSERT_TRUE(autodiff->Evaluate(params.data(), ra.data(), pa.data()));
  ASSERT_TRUE(numeric->Evaluate(params.data(), rn.data(), pn.data()));
  for (int i = 0; i < m; ++i) EXPECT_NEAR(ra[i], rn[i], 1e-9);
  for (size_t b = 0; b < ja.size(); ++b)
    for (size_t k = 0; k < ja[b].size(); ++k) EXPECT_NEAR(ja[b][k], jn[b][k], 1e-5 * (1 + std::abs(ja[b][k]))) << "block " << b;
  delete autodiff;
  delete numeric;
}

TEST(CalibrationCostTest, AutodiffMatchesNumericDifferentiation) {
  std::mt19937_64 rng(3);
  const Pose T = MakePose(RandomRotation(&rng, 170), {100, -50, 400});
  {
    double t[3] = {1, 2, 180}, c[3] = {500, 10, 5};
    ExpectJacobiansMatchNumeric(PivotCost::Create(T),
                                new ceres::NumericDiffCostFunction<PivotCost, ceres::CENTRAL, 3, 3, 3>(
                                    new PivotCost{T.linear(), T.translation()}),
                                {t, c});
  }
  {
    Eigen::Vector3d a = Eigen::Vector3d(0.02, -0.01, 1).normalized();
    double ap[3] = {a.x(), a.y(), a.z()}, c[3] = {600, 0, 20}, o[1] = {0.01};
    const Eigen::Vector3d m(150, 0, 0), p(700, 100, 21);
    ExpectJacobiansMatchNumeric(TurntableTouchCost::Create(m, 0.5, p),
                                new ceres::NumericDiffCostFunction<TurntableTouchCost, ceres::CENTRAL, 3, 3, 3, 1>(
                                    new TurntableTouchCost{m, 0.5, p}),
                                {ap, c, o});
  }
  PinholeIntrinsics K;
  K.fx = K.fy = 600;
  K.cx = 320;
  K.cy = 240;
  K.width = 640;
  K.height = 480;
  {
    PoseBlock fc(MakePose(RandomRotation(&rng, 20), {0, 60, 40}));
    const Pose T_base_flange = MakePose(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix(), {400, 300, 450});
    PoseBlock bb(MakePose(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix(), {330, 280, 0}));
    const Eigen::Vector3d P(60, 30, 0);
    const Eigen::Vector2d u(300, 250);
    const Pose inv = T_base_flange.inverse();
    ExpectJacobiansMatchNumeric(HandEyeReprojectionCost::Create(K, P, u, T_base_flange),
                                new ceres::NumericDiffCostFunction<HandEyeReprojectionCost, ceres::CENTRAL, 2, 4, 3, 4, 3>(
                                    new HandEyeReprojectionCost{K, P, u, inv.linear(), inv.translation()}),
                                {fc.q, fc.t, bb.q, bb.t});
    PoseBlock bc(LookAt({600, 0, 1100}, {600, 0, 0}, {-1, 0, 0}));
    PoseBlock fb(MakePose(Eigen::Matrix3d::Identity(), {-100, -70, 60}));
    ExpectJacobiansMatchNumeric(TopCameraReprojectionCost::Create(K, P, u, T_base_flange),
                                new ceres::NumericDiffCostFunction<TopCameraReprojectionCost, ceres::CENTRAL, 2, 4, 3, 4, 3>(
                                    new TopCameraReprojectionCost{K, P, u, T_base_flange.linear(), T_base_flange.translation()}),
                                {bc.q, bc.t, fb.q, fb.t});
  }
  {
    PoseBlock p(MakePose(RandomRotation(&rng, 30), {2, -1, 80}));
    const Eigen::Vector3d s(10, 20, 90), m(8, 21, 11), n = Eigen::Vector3d(0.3, 0.2, 1).normalized();
    ExpectJacobiansMatchNumeric(PlacementPointToPlaneCost::Create(s, m, n),
                                new ceres::NumericDiffCostFunction<PlacementPointToPlaneCost, ceres::CENTRAL, 1, 4, 3>(
                                    new PlacementPointToPlaneCost{s, m, n}),
                                {p.q, p.t});
  }
}

TEST(PivotTest, RecoversTheTipAndRejectsDegenerateMotions) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 0.05);
  const Eigen::Vector3d tip(2, -3, 180), pivot(500, 100, 0);
  const Eigen::Matrix3d down = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  std::vector<Pose> poses;
  for (int i = 0; i < 10; ++i) {
    const Eigen::Matrix3d R = RandomRotation(&rng, 35) * down;
    poses.push_back(MakePose(R, pivot + Eigen::Vector3d(g(rng), g(rng), g(rng)) - R * tip));
  }
  const PivotResult r = CalibratePivot(poses);
  EXPECT_LT((r.t_flange_tip - tip).norm(), 0.2);
  EXPECT_LT((r.p_base_pivot - pivot).norm(), 0.2);
  EXPECT_GT(r.sigma_tip_mm.norm(), 0.0);
  EXPECT_LT(r.stats.rms, 0.2);
  // All rotations about one axis: the tip offset along it is unobservable.
  std::vector<Pose> one_axis;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix() * down;
    one_axis.push_back(MakePose(R, pivot - R * tip));
  }
  try {
    CalibratePivot(one_axis);
    ADD_FAILURE() << "one-axis rotations accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("one axis"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CalibratePivot({poses[0], poses[1]}), Error);
}

TEST(TurntableTest, RecoversAxisCentreAndOffsetAndRejectsNarrowAngles) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> g(0.0, 0.05);
  const Eigen::Vector3d axis = Eigen::Vector3d(0.01, -0.02, 1).normalized();
  const Pose T_base_table = MakePose(TableAxisFrame(axis), {600, 10, 20});
  const double offset = 0.006;
  const std::vector<Eigen::Vector3d> marks = {{150, 0, 0}, {-75, 129.9, 0}, {-75, -129.9, 0}};
  std::vector<TurntableTouch> touches;
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 3; ++j) {
      const double reading = k * M_PI / 6;
      touches.push_back({j, reading, TableToBase(T_base_table, reading, offset) * marks[j] + Eigen::Vector3d(g(rng), g(rng), g(rng))});
    }
  const TurntableResult r = CalibrateTurntable(touches, marks);
  EXPECT_LT((r.T_base_table.translation() - T_base_table.translation()).norm(), 0.1);
  EXPECT_LT(std::acos(std::min(1.0, r.T_base_table.linear().col(2).dot(axis))) * 180 / M_PI, 0.02);
  EXPECT_NEAR(r.encoder_offset_rad, offset, 0.001);
  EXPECT_LT(ComparePoses(r.T_base_table, T_base_table).rotation_deg, 0.1);
  std::vector<TurntableTouch> narrow;
  for (const TurntableTouch& t : touches)
    if (t.reading_rad < 0.4) narrow.push_back(t);
  EXPECT_THROW(CalibrateTurntable(narrow, marks), Error);
  EXPECT_THROW(CalibrateTurntable(touches, {{0.5, 0, 0}, {-75, 129.9, 0}, {-75, -129.9, 0}}), Error);
}

TEST(CalibrationIoTest, MalformedFilesNameTheField) {
  const std::string path = testing::TempDir() + "/dlppf_calib_io_" + std::to_string(getpid()) + ".json";
  WriteFileAtomic(path, R"({"format": "dlppf-pivot-1", "T_base_flange": [[1, 0, 0]]})");
  try {
    ReadPivotMeasurements(path);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("T_base_flange[0]"), std::string::npos) << e.what();
  }
  WriteFileAtomic(path, R"({"format": "dlppf-pivot-1", "T_base_flange": [[2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]]})");
  EXPECT_THROW(ReadPivotMeasurements(path), Error);  // not a rotation
  WriteFileAtomic(path, R"({"format": "dlppf-turntable-touch-1", "marks_table_mm": [[150, 0, 0]],
                            "touches": [{"mark": 3, "reading_deg": 0, "T_base_flange": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})");
  try {
    ReadTurntableMeasurements(path);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("touches[0].mark"), std::string::npos) << e.what();
  }
  WriteFileAtomic(path, "{not json");
  EXPECT_THROW(ReadBoardMeasurements(path), Error);
  PivotResult pr;
  pr.t_flange_tip = {1, 2, 3};
  WritePivotResult(path, pr);
  EXPECT_EQ(ReadPivotTip(path), pr.t_flange_tip);
  EXPECT_THROW(ReadHandEyeCalibration(path), Error);  // a pivot result is not a hand-eye result
  std::filesystem::remove(path);
}

// Board views of a measurement file, corners detected in its images.
std::vector<BoardView> LoadViews(const std::string& dir, const std::string& file, BoardMeasurements* m) {
  *m = ReadBoardMeasurements(dir + "/" + file);
  std::vector<BoardView> views;
  for (const auto& v : m->views) {
    const RgbImage rgb = ReadRgb(dir + "/" + v.image);
    std::vector<uint8_t> gray(static_cast<size_t>(rgb.width) * rgb.height);
    for (size_t i = 0; i < gray.size(); ++i) gray[i] = rgb.data[3 * i];
    views.push_back({v.T_base_flange, DetectCharucoCorners(m->board, gray, rgb.width, rgb.height, m->K)});
  }
  return views;
}

// The simulated rig's measurements (rendered ChArUco images, tip touches, D435 clouds), calibrated end
// to end against the simulator's truth: the targets of the calibration issue.
class SimulatedRigCalibrationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::TempDir() + "/dlppf_calib_sim_" + std::to_string(getpid()));
    truth_ = new CalibrationTruth(SimulateCalibration(*dir_, CalibrationSimOptions()));
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete truth_;
  }
  static std::string* dir_;
  static CalibrationTruth* truth_;
};
std::string* SimulatedRigCalibrationTest::dir_ = nullptr;
CalibrationTruth* SimulatedRigCalibrationTest::truth_ = nullptr;

TEST_F(SimulatedRigCalibrationTest, PivotAndTurntableMeetTheirTargets) {
  const PivotResult pv = CalibratePivot(ReadPivotMeasurements(*dir_ + "/pivot.json"));
  EXPECT_LT((pv.t_flange_tip - truth_->t_flange_tip).norm(), 0.2);  // TCP <= 0.2 mm
  const TurntableMeasurements tm = ReadTurntableMeasurements(*dir_ + "/turntable.json");
  std::vector<TurntableTouch> touches;
  for (const auto& t : tm.touches) touches.push_back({t.mark, t.reading_rad, t.T_base_flange * pv.t_flange_tip});
  const TurntableResult tt = CalibrateTurntable(touches, tm.marks_table);
  EXPECT_LT((tt.T_base_table.translation() - truth_->T_base_table.translation()).norm(), 0.3);  // centre <= 0.3 mm
  const double axis_deg =
      std::acos(std::min(1.0, tt.T_base_table.linear().col(2).dot(truth_->T_base_table.linear().col(2)))) * 180 / M_PI;
  EXPECT_LT(axis_deg, 0.05);  // axis <= 0.05 deg
  EXPECT_LT(std::abs(tt.encoder_offset_rad - truth_->encoder_offset_rad) * 180 / M_PI, 0.05);
  EXPECT_GT(tt.sigma_offset_rad, 0.0);
}

// The alternative: a board lying on the disc, seen by the top camera at every step.
TEST_F(SimulatedRigCalibrationTest, TurntableFromABoardOnTheDisc) {
  BoardMeasurements m;
  const std::vector<BoardView> bv = LoadViews(*dir_, "turntable_board.json", &m);
  std::vector<TurntableBoardView> views;
  for (size_t i = 0; i < bv.size(); ++i) {
    ASSERT_TRUE(m.views[i].reading_rad.has_value());
    views.push_back({*m.views[i].reading_rad, bv[i].corners});
  }
  const TurntableResult r = CalibrateTurntableFromBoard(views, m.board, m.K, truth_->T_base_cam_top);
  EXPECT_LT((r.T_base_table.translation() - truth_->T_base_table.translation()).norm(), 0.5);
  const double axis_deg =
      std::acos(std::min(1.0, r.T_base_table.linear().col(2).dot(truth_->T_base_table.linear().col(2)))) * 180 / M_PI;
  EXPECT_LT(axis_deg, 0.05);
  EXPECT_LT(r.stats.rms, 0.5);
  views.resize(2);
  EXPECT_THROW(CalibrateTurntableFromBoard(views, m.board, m.K, truth_->T_base_cam_top), Error);
}

TEST_F(SimulatedRigCalibrationTest, HandEyeBeatsEveryOpencvMethod) {
  BoardMeasurements m;
  const HandEyeResult r = CalibrateHandEye(LoadViews(*dir_, "hand_eye.json", &m), m.board, m.K);
  const PoseError e = ComparePoses(r.T_flange_cam, truth_->T_flange_cam);
  EXPECT_LT(e.rotation_deg, 0.1);
  EXPECT_LT(e.translation_mm, 0.5);
  EXPECT_LT(r.stats.rms, 0.5);  // px
  ASSERT_EQ(r.opencv.size(), 5u);
  for (const OpencvHandEye& o : r.opencv) {
    const PoseError eo = ComparePoses(o.T, truth_->T_flange_cam);
    EXPECT_LT(e.rotation_deg, eo.rotation_deg) << o.method;
    EXPECT_LT(e.translation_mm, eo.translation_mm) << o.method;
  }
}

TEST_F(SimulatedRigCalibrationTest, TopCameraBeatsEveryOpencvMethod) {
  BoardMeasurements m;
  const TopCameraResult r = CalibrateTopCamera(LoadViews(*dir_, "top_camera.json", &m), m.board, m.K);
  const PoseError e = ComparePoses(r.T_base_cam, truth_->T_base_cam_top);
  EXPECT_LT(e.rotation_deg, 0.1);
  EXPECT_LT(e.translation_mm, 1.0);
  for (const OpencvHandEye& o : r.opencv) {
    const PoseError eo = ComparePoses(o.T, truth_->T_base_cam_top);
    EXPECT_LT(e.rotation_deg, eo.rotation_deg) << o.method;
    EXPECT_LT(e.translation_mm, eo.translation_mm) << o.method;
  }
}

TEST_F(SimulatedRigCalibrationTest, PlacementFromTheCalibratedChain) {
  const PlacementMeasurements pm = ReadPlacementMeasurements(*dir_ + "/placement.json");
  const TriangleMesh mesh = ReadPly(*dir_ + "/" + pm.model);
  std::vector<PlacementView> views;
  for (const auto& v : pm.views) views.push_back({v.T_base_flange, v.reading_rad, PointCloud()});
  for (size_t k = 0; k < views.size(); ++k) views[k].cloud_cam.points = ReadPly(*dir_ + "/" + pm.views[k].cloud).vertices;
  // With the true rig transforms the placement itself is measured; the chain's errors add on top.
  const PlacementResult r = CalibratePlacement(views, SampleSurfaceUniform(mesh, 20000, 1), pm.T_table_obj_nominal,
                                               truth_->T_flange_cam, truth_->T_base_table, truth_->encoder_offset_rad);
  const PoseError e = ComparePoses(r.T_table_obj, truth_->T_table_obj);
  const PoseError start = ComparePoses(pm.T_table_obj_nominal, truth_->T_table_obj);
  EXPECT_LT(e.translation_mm, 0.5);
  EXPECT_LT(e.rotation_deg, 0.2);
  EXPECT_LT(e.translation_mm, start.translation_mm);
  // The GT chain from the calibrated pieces: the object in the eye-in-hand camera of view 0.
  const Pose est = ChainHandCamObj(pm.views[0].T_base_flange, truth_->T_flange_cam, truth_->T_base_table,
                                   pm.views[0].reading_rad, truth_->encoder_offset_rad, r.T_table_obj);
  const Pose expected = (pm.views[0].T_base_flange * truth_->T_flange_cam).inverse() *
                        TableToBase(truth_->T_base_table, pm.views[0].reading_rad, truth_->encoder_offset_rad) * r.T_table_obj;
  EXPECT_LT(ComparePoses(est, expected).translation_mm, 1e-9);
}

// The placement's derivative with respect to the hand-eye and the turntable (implicit differentiation
// at fixed correspondences) against re-solving with them perturbed: what carries their covariance
// into the placement's and a GT pose's.
TEST_F(SimulatedRigCalibrationTest, PlacementUpstreamDerivativeMatchesAResolve) {
  const PlacementMeasurements pm = ReadPlacementMeasurements(*dir_ + "/placement.json");
  const PointCloud model = SampleSurfaceUniform(ReadPly(*dir_ + "/" + pm.model), 20000, 1);
  std::vector<PlacementView> views;
  for (const auto& v : pm.views) views.push_back({v.T_base_flange, v.reading_rad, PointCloud()});
  for (size_t k = 0; k < views.size(); ++k) views[k].cloud_cam.points = ReadPly(*dir_ + "/" + pm.views[k].cloud).vertices;
  Eigen::Matrix<double, 12, 12> upstream = Eigen::Matrix<double, 12, 12>::Zero();
  upstream.diagonal() << 1e-6, 1e-6, 1e-6, 0.04, 0.04, 0.04, 0.01, 0.01, 0.01, 1e-8, 1e-8, 1e-8;
  const PlacementResult r0 = CalibratePlacement(views, model, pm.T_table_obj_nominal, truth_->T_flange_cam,
                                                truth_->T_base_table, truth_->encoder_offset_rad, 20.0, upstream);
  // The covariance is the clouds' part plus the propagated one, and positive.
  EXPECT_LT((r0.covariance - r0.covariance_measurement - r0.d_upstream * upstream * r0.d_upstream.transpose()).norm(),
            1e-12);
  EXPECT_GT(r0.covariance_measurement.diagonal().minCoeff(), 0.0);
  Vector6d d_he, d_table;
  d_he << 0.0004, -0.0003, 0.0005, 0.3, -0.2, 0.25;
  d_table << 0.2, -0.15, 0.3, 0.0002, -0.0003, 0.0004;
  for (int which = 0; which < 2; ++which) {
    Pose T_flange_cam = truth_->T_flange_cam, T_base_table = truth_->T_base_table;
    double offset = truth_->encoder_offset_rad;
    Eigen::Matrix<double, 12, 1> d = Eigen::Matrix<double, 12, 1>::Zero();
    if (which == 0) {
      T_flange_cam = PerturbPose(T_flange_cam, d_he);
      d.head<6>() = d_he;
    } else {
      PerturbTurntable(truth_->T_base_table, offset, d_table, &T_base_table, &offset);
      d.tail<6>() = d_table;
    }
    const PlacementResult r1 =
        CalibratePlacement(views, model, pm.T_table_obj_nominal, T_flange_cam, T_base_table, offset, 20.0);
    const Vector6d moved = PoseDifference(r1.T_table_obj, r0.T_table_obj), predicted = r0.d_upstream * d;
    EXPECT_LT((moved - predicted).tail<3>().norm(), 0.15 * predicted.tail<3>().norm() + 0.01) << "upstream block " << which;
    EXPECT_LT((moved - predicted).head<3>().norm(), 0.15 * predicted.head<3>().norm() + 2e-5) << "upstream block " << which;
  }
}

// Flange rotations about a single axis leave the hand-eye translation along it unobservable.
TEST(HandEyeTest, RejectsRotationsAboutOneAxis) {
  CharucoBoardSpec board;
  PinholeIntrinsics K;
  K.fx = K.fy = 600;
  K.cx = 320;
  K.cy = 240;
  K.width = 640;
  K.height = 480;
  const Pose T_flange_cam = MakePose(Eigen::Matrix3d::Identity(), {0, 60, 40});
  const Pose T_base_board = MakePose(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix(), {300, 300, 0});
  std::vector<BoardView> views;
  for (int i = 0; i < 6; ++i) {
    const Pose T_base_cam = LookAt(Eigen::Vector3d(390, 360, 400), Eigen::Vector3d(390, 360, 0),
                                   Eigen::Vector3d(std::cos(0.3 * i), std::sin(0.3 * i), 0));
    BoardView v;
    v.T_base_flange = T_base_cam * T_flange_cam.inverse();
    const Pose T_cam_board = T_base_cam.inverse() * T_base_board;
    for (int id = 0; id < board.NumCorners(); ++id) {
      v.corners.ids.push_back(id);
      v.corners.pixels.push_back(K.Project(T_cam_board * board.Corner(id)));
    }
    views.push_back(v);
  }
  try {
    CalibrateHandEye(views, board, K);
    ADD_FAILURE() << "one-axis motion accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("one axis"), std::string::npos) << e.what();
  }
  views.resize(2);
  EXPECT_THROW(CalibrateHandEye(views, board, K), Error);
}

}  // namespace
}  // namespace dlppf
