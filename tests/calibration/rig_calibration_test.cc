// RigCalibration::Load: the one reader of a `dlppf calibrate all` folder for the pipeline, the sweep,
// the protocol and the recordings. Required parts must be there (the error names the file), optional
// ones are read when present, the covariances come along, and the chain carries them.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "calibration/io.h"
#include "calibration/rig_calibration.h"
#include "src/core/error.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

Pose SomePose(double angle, const Eigen::Vector3d& t) {
  return MakePose(Eigen::AngleAxisd(angle, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(), t);
}

class RigCalibrationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir() + "/rig_calibration_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void WriteTop() {
    TopCameraResult r;
    r.T_base_cam = SomePose(0.3, {600, 5, 1100});
    r.covariance = Matrix6d::Identity() * 2e-6;
    WriteTopCameraResult(dir_ + "/top_camera_result.json", r);
  }
  void WriteHandEye() {
    HandEyeResult r;
    r.T_flange_cam = SomePose(-0.2, {1, 60, 40});
    r.covariance = Matrix6d::Identity() * 3e-6;
    WriteHandEyeResult(dir_ + "/hand_eye_result.json", r);
  }
  void WriteTurntable() {
    TurntableResult r;
    r.T_base_table = SomePose(0.01, {600, 2, 21.5});
    r.encoder_offset_rad = 0.006;
    r.covariance = Matrix6d::Identity() * 4e-6;
    WriteTurntableResult(dir_ + "/turntable_result.json", r);
  }
  std::string dir_;
};

TEST_F(RigCalibrationTest, ReadsEveryPartWithItsCovariance) {
  WriteTop();
  WriteHandEye();
  WriteTurntable();
  const RigCalibration c = RigCalibration::Load(dir_, RigCalibration::kAll);
  EXPECT_EQ(c.parts, RigCalibration::kAll);
  EXPECT_EQ(c.source, dir_);
  EXPECT_LT((c.T_base_cam_top.matrix() - SomePose(0.3, {600, 5, 1100}).matrix()).norm(), 1e-9);
  EXPECT_LT((c.T_flange_cam_hand.matrix() - SomePose(-0.2, {1, 60, 40}).matrix()).norm(), 1e-9);
  EXPECT_LT((c.T_base_table.matrix() - SomePose(0.01, {600, 2, 21.5}).matrix()).norm(), 1e-9);
  EXPECT_NEAR(c.encoder_offset_rad, 0.006, 1e-12);
  EXPECT_NEAR(c.top_camera_covariance(0, 0), 2e-6, 1e-15);
  EXPECT_NEAR(c.hand_eye_covariance(5, 5), 3e-6, 1e-15);
  EXPECT_NEAR(c.turntable_covariance(2, 2), 4e-6, 1e-15);
  ASSERT_TRUE(c.support_z_mm.has_value());
  EXPECT_NEAR(*c.support_z_mm, 21.5, 1e-9);  // the table frame's origin is on the disc's top face

  const GtChainUncertainty u = c.Chain(Matrix6d::Identity() * 5e-6);
  EXPECT_LT((u.T_flange_cam.matrix() - c.T_flange_cam_hand.matrix()).norm(), 1e-12);
  EXPECT_LT((u.T_base_table.matrix() - c.T_base_table.matrix()).norm(), 1e-12);
  EXPECT_EQ(u.encoder_offset_rad, c.encoder_offset_rad);
  EXPECT_EQ(u.hand_eye_covariance, c.hand_eye_covariance);
  EXPECT_EQ(u.turntable_covariance, c.turntable_covariance);
  EXPECT_EQ(u.top_camera_covariance, c.top_camera_covariance);
  EXPECT_NEAR(u.flange_covariance(3, 3), 5e-6, 1e-15);
}

TEST_F(RigCalibrationTest, OptionalPartsAreReadOnlyWhenPresent) {
  WriteTop();
  WriteHandEye();
  const RigCalibration c = RigCalibration::Load(dir_);  // the pipeline's: top camera and hand-eye
  EXPECT_TRUE(c.Has(RigCalibration::kTopCamera));
  EXPECT_TRUE(c.Has(RigCalibration::kHandEye));
  EXPECT_FALSE(c.Has(RigCalibration::kTurntable));
  EXPECT_FALSE(c.support_z_mm.has_value());
  EXPECT_TRUE(c.T_base_table.isApprox(Pose::Identity()));
}

TEST_F(RigCalibrationTest, AMissingRequiredPartNamesItsFile) {
  WriteTop();
  WriteHandEye();
  try {
    RigCalibration::Load(dir_, RigCalibration::kAll);
    FAIL() << "no error for a missing turntable_result.json";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("turntable_result.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RigCalibration::Load(dir_ + "/no_such_folder"), Error);
}

TEST_F(RigCalibrationTest, AMalformedOptionalPartIsAnError) {
  WriteTop();
  WriteHandEye();
  {
    std::FILE* f = std::fopen((dir_ + "/turntable_result.json").c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("{\"format\": \"dlppf-calibration-1\", \"kind\": \"hand-eye\"}", f);
    std::fclose(f);
  }
  EXPECT_THROW(RigCalibration::Load(dir_), Error);
}

}  // namespace
}  // namespace dlppf
