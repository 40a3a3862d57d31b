// PPF estimator: model building and file round trip, recovery of random rigid transforms of the
// catalogue objects' sampled clouds.
#include "src/ppf/ppf.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <random>

#include "datasets/objects/catalogue.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/ppf/ppf_common.h"

namespace dlppf {
namespace {

Pose RandomPose(std::mt19937_64* rng, double distance) {
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(g(*rng), g(*rng), g(*rng)).normalized();
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  return MakePose(Eigen::AngleAxisd(u(*rng), axis).toRotationMatrix(),
                  {30 * g(*rng), 30 * g(*rng), distance + 30 * g(*rng)});
}

// The smallest rotation error over the object's symmetries (the identity included).
double SymmetricRotationErrorDeg(const ObjectModel& obj, const Pose& est, const Pose& gt) {
  double best = RotationAngleBetween(est.linear(), gt.linear());
  for (const Eigen::Matrix4d& S : obj.info.symmetries_discrete) {
    best = std::min(best, RotationAngleBetween(est.linear(), gt.linear() * S.topLeftCorner<3, 3>()));
  }
  return best * 180 / M_PI;
}

TEST(PpfTest, AlignToXIsARotationForEveryNormal) {
  // Normals nearly opposite to +x are where float's FromTwoVectors loses its quaternion's unit length;
  // every candidate pose is built from these frames, so they must be rotations.
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0.0f, 1.0f);
  double worst = 0.0;
  for (int i = 0; i < 20000; ++i) {
    const float spread = std::pow(10.0f, -1.0f - 4.0f * (i % 100) / 100.0f);  // 0.1 .. 1e-5 rad off -x
    const Eigen::Vector3f n = (Eigen::Vector3f(-1, spread * g(rng), spread * g(rng))).normalized();
    const Eigen::Matrix3f R = ppf_internal::AlignToX(n);
    worst = std::max(worst, static_cast<double>((R.transpose() * R - Eigen::Matrix3f::Identity()).cwiseAbs().maxCoeff()));
    EXPECT_GT((R * n).x(), 0.999f) << n.transpose();
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(PpfTest, ModelFileRoundTripAndCorruption) {
  const ObjectModel duck = BuildCatalogueObject(3, 3.0);
  const PpfModel m = BuildPpfModel(duck.mesh);
  EXPECT_NEAR(m.diameter, duck.info.diameter, 1.0);
  EXPECT_GT(m.points.size(), 200u);
  EXPECT_LT(m.points.size(), 3000u);
  // All ordered pairs but the short coplanar ones.
  EXPECT_LT(m.entries.size(), m.points.size() * (m.points.size() - 1));
  EXPECT_GT(m.entries.size(), m.points.size() * (m.points.size() - 1) / 2);
  const std::string path = testing::TempDir() + "/dlppf_duck_" + std::to_string(getpid()) + ".ppf";
  SavePpfModel(path, m);
  const PpfModel l = LoadPpfModel(path);
  EXPECT_EQ(l.points.size(), m.points.size());
  EXPECT_EQ(l.offsets, m.offsets);
  EXPECT_EQ(l.entries, m.entries);
  const std::string bytes = ReadFileToString(path);
  WriteFileAtomic(path, bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(LoadPpfModel(path), Error);
  std::string wrong_version = bytes;
  wrong_version[8] = 9;
  WriteFileAtomic(path, wrong_version);
  try {
    LoadPpfModel(path);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("version"), std::string::npos);
  }
  WriteFileAtomic(path, "not a model");
  EXPECT_THROW(LoadPpfModel(path), Error);
  // Found by fuzz_ppf_model (UBSan: memcpy from an empty vector's null data()): a model whose arrays
  // are empty is refused cleanly.
  std::string empty = bytes.substr(0, 8 + 4 + 8 + 4 + 4 + 8 + 8 + 8 + 8 + 8 + 1 + 4 + 8 + 8 + 8 + 8 + 4);
  for (int i = 0; i < 6; ++i) empty += std::string(8, '\0');
  WriteFileAtomic(path, empty);
  EXPECT_THROW(LoadPpfModel(path), Error);
  PpfModelOptions bad;
  bad.alpha_bins = 40;
  EXPECT_NE(bad.Check(), "");
  PpfMatchOptions match;
  EXPECT_EQ(match.Check(), "");
  match.near_symmetry_margin = 1.0;
  EXPECT_NE(match.Check().find("near_symmetry_margin"), std::string::npos);
}

class PpfRecoveryTest : public ::testing::TestWithParam<int> {};

// Random rigid transforms of each object's noise-free sampled cloud are recovered within 1 mm / 1 deg.
TEST_P(PpfRecoveryTest, RecoversRandomTransformsOfNoiseFreeClouds) {
  const ObjectModel obj = BuildCatalogueObject(GetParam(), 3.0);
  const PpfModel model = BuildPpfModel(obj.mesh);
  std::mt19937_64 rng(GetParam());
  for (int trial = 0; trial < 2; ++trial) {
    const Pose T_gt = RandomPose(&rng, 400);
    PointCloud scene = TransformPointCloud(SampleSurfaceUniform(obj.mesh, 20000, 100 + trial), T_gt);
    const PpfResult r = MatchPpf(model, scene);
    ASSERT_FALSE(r.poses.empty());
    const Pose& est = r.poses[0].T_cam_obj;
    EXPECT_LT((est.translation() - T_gt.translation()).norm(), 1.0) << obj.entry.name << " trial " << trial;
    EXPECT_LT(SymmetricRotationErrorDeg(obj, est, T_gt), 1.0) << obj.entry.name << " trial " << trial;
    EXPECT_GT(r.poses[0].score, 0.9);
  }
}

INSTANTIATE_TEST_SUITE_P(Catalogue, PpfRecoveryTest, ::testing::Range(1, 10),
                         [](const ::testing::TestParamInfo<int>& info) { return CatalogueLookup(info.param).name; });

}  // namespace
}  // namespace dlppf
