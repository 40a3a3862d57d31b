#include "src/core/pose.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <random>

#include "src/core/error.h"
#include "src/core/pose_json.h"

namespace dlppf {
namespace {

Eigen::Matrix3d Rz(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}
Eigen::Matrix3d Rx(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

Eigen::Matrix3d RandomRotation(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(*rng), n(*rng), n(*rng), n(*rng));
  return q.normalized().toRotationMatrix();
}

TEST(PoseTest, MakePoseMapsPointsFromBToA) {
  const Pose T = MakePose(Rz(M_PI / 2), Eigen::Vector3d(10, 20, 30));
  const Eigen::Vector3d p = T * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(p.x(), 10.0, 1e-12);
  EXPECT_NEAR(p.y(), 21.0, 1e-12);
  EXPECT_NEAR(p.z(), 30.0, 1e-12);
  // Composition T_a_c = T_a_b * T_b_c.
  const Pose T2 = MakePose(Rx(0.3), Eigen::Vector3d(-1, 2, 0));
  const Eigen::Vector3d q(3, -4, 5);
  EXPECT_TRUE((T * (T2 * q)).isApprox((T * T2) * q, 1e-12));
}

TEST(PoseTest, RotationAngleBetweenKnownRotations) {
  EXPECT_NEAR(RotationAngleBetween(Rz(0.3), Rz(0.3)), 0.0, 1e-7);
  EXPECT_NEAR(RotationAngleBetween(Rz(0.3), Rz(0.3) * Rx(0.5)), 0.5, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(Rz(-0.2), Rz(0.7)), 0.9, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(Eigen::Matrix3d::Identity(), Rx(M_PI)), M_PI, 1e-7);
  // Beyond pi the relative angle wraps: 1.5 pi about z is 0.5 pi the other way.
  EXPECT_NEAR(RotationAngleBetween(Eigen::Matrix3d::Identity(), Rz(1.5 * M_PI)), 0.5 * M_PI, 1e-12);
  // Symmetric in its arguments.
  std::mt19937 rng(1);
  const Eigen::Matrix3d A = RandomRotation(&rng), B = RandomRotation(&rng);
  EXPECT_NEAR(RotationAngleBetween(A, B), RotationAngleBetween(B, A), 1e-12);
}

TEST(PoseTest, RotationAngleBetweenClampsRoundingNoise) {
  // A matrix slightly larger than a rotation makes (trace - 1) / 2 exceed 1: the clamp must avoid
  // NaN.
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const double a = RotationAngleBetween(I, I * (1.0 + 1e-12));
  EXPECT_FALSE(std::isnan(a));
  EXPECT_NEAR(a, 0.0, 1e-5);
  const Eigen::Matrix3d flip = Rx(M_PI) * (1.0 + 1e-12);
  const double b = RotationAngleBetween(I, flip);
  EXPECT_FALSE(std::isnan(b));
  EXPECT_NEAR(b, M_PI, 1e-5);
}

TEST(PoseTest, AxisAngleRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(0.01, M_PI - 0.01);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const Eigen::Vector3d v = axis * angle(rng);
    const Eigen::Matrix3d R = AxisAngleToRotation(v);
    ASSERT_TRUE(IsRotation(R, 1e-12));
    EXPECT_NEAR(RotationAngleBetween(Eigen::Matrix3d::Identity(), R), v.norm(), 1e-9);
    const Eigen::Vector3d back = RotationToAxisAngle(R);
    EXPECT_LT((back - v).norm(), 1e-9) << "i=" << i;
    EXPECT_LT((AxisAngleToRotation(back) - R).norm(), 1e-12);
  }
  // A rotation vector applied to its own axis leaves it fixed.
  const Eigen::Vector3d v(0.2, -0.4, 0.1);
  EXPECT_TRUE((AxisAngleToRotation(v) * v).isApprox(v, 1e-12));
}

TEST(PoseTest, AxisAngleZeroIsIdentity) {
  EXPECT_TRUE(AxisAngleToRotation(Eigen::Vector3d::Zero()).isIdentity(0.0));
  EXPECT_LT(RotationToAxisAngle(Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // Known value: 90 degrees about x.
  const Eigen::Vector3d v = RotationToAxisAngle(Rx(M_PI / 2));
  EXPECT_NEAR(v.x(), M_PI / 2, 1e-12);
  EXPECT_NEAR(v.y(), 0.0, 1e-12);
  EXPECT_NEAR(v.z(), 0.0, 1e-12);
}

TEST(PoseTest, EulerZyxMatchesComposition) {
  const double yaw = 0.4, pitch = -0.3, roll = 1.1;
  const Eigen::Matrix3d expected =
      Rz(yaw) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() * Rx(roll);
  EXPECT_LT((EulerZYXToRotation({yaw, pitch, roll}) - expected).norm(), 1e-12);
  // Pure yaw: the explicit matrix.
  Eigen::Matrix3d rz;
  rz << std::cos(0.5), -std::sin(0.5), 0, std::sin(0.5), std::cos(0.5), 0, 0, 0, 1;
  EXPECT_LT((EulerZYXToRotation({0.5, 0, 0}) - rz).norm(), 1e-12);
}

TEST(PoseTest, EulerZyxRoundTrip) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> full(-M_PI + 1e-3, M_PI - 1e-3);
  std::uniform_real_distribution<double> half(-M_PI / 2 + 1e-3, M_PI / 2 - 1e-3);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d ypr(full(rng), half(rng), full(rng));
    const Eigen::Vector3d back = RotationToEulerZYX(EulerZYXToRotation(ypr));
    EXPECT_LT((back - ypr).norm(), 1e-8) << "i=" << i << " ypr=" << ypr.transpose();
  }
}

TEST(PoseTest, EulerZyxGimbalLockStillReconstructsRotation) {
  for (double pitch : {M_PI / 2, -M_PI / 2}) {
    const Eigen::Matrix3d R = EulerZYXToRotation({0.3, pitch, -0.2});
    const Eigen::Vector3d ypr = RotationToEulerZYX(R);
    EXPECT_NEAR(ypr[1], pitch, 1e-6);
    EXPECT_EQ(ypr[2], 0.0);  // all of the free angle goes into yaw
    EXPECT_LT(RotationAngleBetween(EulerZYXToRotation(ypr), R), 1e-6);
  }
}

TEST(PoseTest, IsRotation) {
  EXPECT_TRUE(IsRotation(Eigen::Matrix3d::Identity()));
  EXPECT_TRUE(IsRotation(Rz(2.0) * Rx(-1.0)));
  EXPECT_FALSE(IsRotation(Eigen::Vector3d(1, 1, -1).asDiagonal().toDenseMatrix()));  // reflection
  EXPECT_FALSE(IsRotation(Eigen::Matrix3d::Identity() * 1.01));
  EXPECT_TRUE(IsRotation(Eigen::Matrix3d::Identity() * 1.0001, 1e-3));
  Eigen::Matrix3d nan_m = Eigen::Matrix3d::Identity();
  nan_m(1, 2) = std::nan("");
  EXPECT_FALSE(IsRotation(nan_m));
}

TEST(PoseTest, ProjectToRotationIsClosestRotation) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Matrix3d R = RandomRotation(&rng);
    Eigen::Matrix3d M = R;
    for (int k = 0; k < 9; ++k) M(k / 3, k % 3) += noise(rng);
    const Eigen::Matrix3d P = ProjectToRotation(M);
    ASSERT_TRUE(IsRotation(P, 1e-10));
    EXPECT_NEAR(P.determinant(), 1.0, 1e-10);
    // Closer to M (Frobenius) than the rotation M was made from, and than nearby rotations.
    EXPECT_LE((M - P).norm(), (M - R).norm() + 1e-12);
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[k] = 1e-3;
      EXPECT_LE((M - P).norm(), (M - AxisAngleToRotation(d) * P).norm());
    }
  }
  // Rotations are fixed points; a uniformly scaled rotation projects to the rotation.
  const Eigen::Matrix3d R = Rz(0.7) * Rx(0.2);
  EXPECT_LT((ProjectToRotation(R) - R).norm(), 1e-12);
  EXPECT_LT((ProjectToRotation(3.0 * R) - R).norm(), 1e-12);
}

TEST(PoseTest, ProjectToRotationFixesReflections) {
  const Eigen::Matrix3d M = Eigen::Vector3d(1, 1, -1).asDiagonal();
  const Eigen::Matrix3d P = ProjectToRotation(M);
  EXPECT_TRUE(IsRotation(P, 1e-12));
  EXPECT_NEAR(P.determinant(), 1.0, 1e-12);
}

TEST(PoseTest, LookAtPointsZAtTarget) {
  const Eigen::Vector3d eye(1000, 200, 300), target(10, -20, 50), up(0, 0, 1);
  const Pose T_world_cam = LookAt(eye, target, up);
  const Eigen::Matrix3d R = T_world_cam.linear();
  EXPECT_TRUE(IsRotation(R, 1e-12));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(T_world_cam.translation().isApprox(eye, 1e-12));
  // The camera z axis points at the target: the target lies on the optical axis.
  EXPECT_TRUE(R.col(2).isApprox((target - eye).normalized(), 1e-12));
  const Eigen::Vector3d target_cam = T_world_cam.inverse() * target;
  EXPECT_NEAR(target_cam.x(), 0.0, 1e-9);
  EXPECT_NEAR(target_cam.y(), 0.0, 1e-9);
  EXPECT_NEAR(target_cam.z(), (target - eye).norm(), 1e-9);
  // World up appears upwards in the image, i.e. along the camera's -y; x is orthogonal to it.
  EXPECT_LT(R.col(1).dot(up), 0.0);
  EXPECT_NEAR(R.col(0).dot(up), 0.0, 1e-12);
  // A point above the target projects above the image centre (smaller v, y_cam < 0).
  EXPECT_LT((T_world_cam.inverse() * (target + 10 * up)).y(), 0.0);
}

TEST(PoseTest, LookAtRejectsUpParallelToViewDirection) {
  EXPECT_THROW(
      LookAt(Eigen::Vector3d(0, 0, 100), Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1)), Error);
}

// The one pose codec: an exact round trip, a rotation written with few digits projected onto SO(3), and
// every malformed value refused with the file and field named.
TEST(PoseJsonTest, RoundTripsExactlyAndRefusesWhatIsNotARigidTransform) {
  const Pose T = MakePose(EulerZYXToRotation({0.3, -1.1, 2.9}), {12.5, -0.125, 1e3 / 3});
  const Pose back = PoseFromJson(PoseToJson(T), "f.json", "T");
  EXPECT_EQ(back.matrix(), T.matrix());
  nlohmann::json few = PoseToJson(T);
  for (auto& v : few) v = std::round(v.get<double>() * 1e5) / 1e5;
  const Pose projected = PoseFromJson(few, "f.json", "T");
  EXPECT_TRUE(IsRotation(projected.linear(), 1e-12));
  EXPECT_LT(RotationAngleBetween(projected.linear(), T.linear()), 1e-4);
  const auto message = [](const nlohmann::json& j) {
    try {
      PoseFromJson(j, "rig.json", "T_base_table");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  nlohmann::json scaled = PoseToJson(T), mirrored = PoseToJson(T), last_row = PoseToJson(T), text = PoseToJson(T);
  scaled[0] = 2.0 * scaled[0].get<double>();
  for (int c : {0, 4, 8}) mirrored[c] = -mirrored[c].get<double>();
  last_row[15] = 2.0;
  text[3] = "12.5";
  for (const nlohmann::json& bad : {nlohmann::json(), nlohmann::json::array({1, 2, 3}), scaled, mirrored, last_row, text}) {
    const std::string m = message(bad);
    EXPECT_NE(m.find("rig.json"), std::string::npos) << bad.dump();
    EXPECT_NE(m.find("T_base_table"), std::string::npos) << bad.dump();
  }
}

}  // namespace
}  // namespace dlppf
