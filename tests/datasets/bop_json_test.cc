#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "datasets/bop.h"
#include "datasets/json_util.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "tests/core/test_util.h"

namespace dlppf {
namespace {

namespace ju = json_util;

Eigen::Matrix3d Rot(double angle, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

TEST(JsonUtilTest, FormatDoubleIsPythonRepr) {
  EXPECT_EQ(ju::FormatDouble(0.1), "0.1");
  EXPECT_EQ(ju::FormatDouble(1.0), "1.0");
  EXPECT_EQ(ju::FormatDouble(1e-05), "1e-05");
  EXPECT_EQ(ju::FormatDouble(1e16), "1e+16");
  EXPECT_EQ(ju::FormatDouble(123.456), "123.456");
  EXPECT_EQ(ju::FormatDouble(-0.5), "-0.5");
  EXPECT_EQ(ju::FormatDouble(1234567890123456.0), "1234567890123456.0");
  EXPECT_EQ(ju::FormatDouble(0.0), "0.0");
  EXPECT_EQ(ju::FormatDouble(-0.0), "-0.0");
  EXPECT_EQ(ju::FormatDouble(0.0001), "0.0001");  // exponent -4: still positional
  EXPECT_EQ(ju::FormatDouble(0.00012), "0.00012");
  EXPECT_EQ(ju::FormatDouble(1.5e-7), "1.5e-07");
  EXPECT_EQ(ju::FormatDouble(1e22), "1e+22");
  EXPECT_EQ(ju::FormatDouble(1.2345e100), "1.2345e+100");
  EXPECT_EQ(ju::FormatDouble(-2.5e-300), "-2.5e-300");
  EXPECT_EQ(ju::FormatDouble(100.0), "100.0");
  EXPECT_EQ(ju::FormatDouble(0.1 + 0.2), "0.30000000000000004");  // shortest round trip
  EXPECT_EQ(ju::FormatDouble(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(ju::FormatDouble(9999999999999998.0), "9999999999999998.0");
  EXPECT_EQ(ju::FormatDouble(5e-324), "5e-324");
  EXPECT_THROW(ju::FormatDouble(std::nan("")), Error);
  EXPECT_THROW(ju::FormatDouble(INFINITY), Error);
  // Every formatted value parses back to the same double.
  for (double v : {0.1, 572.41144, -1e-9, 3.14159265358979, 6.02e23, 2.2250738585072014e-308}) {
    EXPECT_EQ(std::strtod(ju::FormatDouble(v).c_str(), nullptr), v) << ju::FormatDouble(v);
  }
}

TEST(JsonUtilTest, DumpValueIsJsonDumpsSortKeys) {
  const ju::Json j = ju::Json::parse(
      R"({"b": [1, 2.5, -3.0], "a": {"z": null, "y": true, "x": "caf\u00e9"}, "B": 1e-5, "c": []})");
  EXPECT_EQ(
      ju::DumpValue(j),
      R"({"B": 1e-05, "a": {"x": "caf\u00e9", "y": true, "z": null}, "b": [1, 2.5, -3.0], "c": []})");
}

TEST(JsonUtilTest, DumpBopSortsIdKeysNumerically) {
  ju::Json j = ju::Json::object();
  j["10"] = 1;
  j["2"] = 2;
  j["1"] = 3;
  EXPECT_EQ(ju::DumpBop(j), "{\n  \"1\": 3,\n  \"2\": 2,\n  \"10\": 1\n}");
  // Non-id keys (camera.json) sort as strings.
  EXPECT_EQ(ju::DumpBop(j, /*numeric_keys=*/false), "{\n  \"1\": 3,\n  \"10\": 1,\n  \"2\": 2\n}");
  EXPECT_EQ(ju::DumpBop(ju::Json::array({1, "x"})), "[\n  1,\n  \"x\"\n]");
  EXPECT_EQ(ju::DumpBop(ju::Json::object()), "{\n}");
  EXPECT_EQ(ju::DumpBop(ju::Json::array()), "[\n]");
}

TEST(JsonUtilTest, IdKeyAcceptsOnlyNonNegativeIntegers) {
  EXPECT_EQ(ju::IdKey("0", "f.json"), 0);
  EXPECT_EQ(ju::IdKey("000123", "f.json"), 123);
  for (const char* bad : {"", "-1", "1.0", "abc", " 1", "1234567890"}) {
    EXPECT_THROW(ju::IdKey(bad, "f.json"), Error) << bad;
  }
}

TEST(SceneGtTest, ExactBytesForTwoImages) {
  SceneGt gt;
  gt[0].push_back(
      GtInstance::FromPose(1, MakePose(Eigen::Matrix3d::Identity(), {0.1, -20.0, 1000.5})));
  GtInstance g;
  g.obj_id = 12;
  g.cam_R_m2c << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  g.cam_t_m2c = {1e-05, 123.456, 1e16};
  gt[1] = {g, GtInstance::FromPose(5, MakePose(Eigen::Matrix3d::Identity(), {-0.5, 0, 0}))};
  const std::string expected =
      "{\n"
      "  \"0\": [{\"cam_R_m2c\": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], "
      "\"cam_t_m2c\": [0.1, -20.0, 1000.5], \"obj_id\": 1}],\n"
      "  \"1\": [{\"cam_R_m2c\": [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0], "
      "\"cam_t_m2c\": [1e-05, 123.456, 1e+16], \"obj_id\": 12}, "
      "{\"cam_R_m2c\": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], "
      "\"cam_t_m2c\": [-0.5, 0.0, 0.0], \"obj_id\": 5}]\n"
      "}";
  EXPECT_EQ(SerializeSceneGt(gt), expected);
  const std::string path = testing_util::MakeTempDir() + "/scene_gt.json";
  WriteSceneGt(path, gt);
  EXPECT_EQ(ReadFileToString(path), expected);  // no trailing newline
}

TEST(SceneGtTest, KeysTwoAndTenInNumericOrder) {
  SceneGt gt;
  gt[10] = {GtInstance::FromPose(3, Pose::Identity())};
  gt[2] = {GtInstance::FromPose(4, Pose::Identity())};
  const std::string s = SerializeSceneGt(gt);
  ASSERT_NE(s.find("\"2\""), std::string::npos);
  EXPECT_LT(s.find("\"2\""), s.find("\"10\""));
  EXPECT_EQ(s.rfind("{\n  \"2\": ", 0), 0u);
}

TEST(SceneGtTest, RoundTripPreservesDoublesExactly) {
  SceneGt gt;
  for (int im = 0; im < 5; ++im) {
    for (int k = 0; k <= im % 3; ++k) {
      const Pose T =
          MakePose(Rot(0.1 * im + k, {1.0, 2.0, 3.0 + k}), {1.0 / 3 + im, -k * 0.7, 1e3 + M_PI});
      gt[im * 7].push_back(GtInstance::FromPose(k + 1, T));
    }
  }
  const std::string path = testing_util::MakeTempDir() + "/scene_gt.json";
  WriteSceneGt(path, gt);
  const SceneGt back = ReadSceneGt(path);
  ASSERT_EQ(back.size(), gt.size());
  for (const auto& [im, list] : gt) {
    ASSERT_EQ(back.at(im).size(), list.size());
    for (size_t i = 0; i < list.size(); ++i) {
      EXPECT_EQ(back.at(im)[i].obj_id, list[i].obj_id);
      EXPECT_EQ(back.at(im)[i].cam_R_m2c, list[i].cam_R_m2c);  // bit-exact
      EXPECT_EQ(back.at(im)[i].cam_t_m2c, list[i].cam_t_m2c);
      EXPECT_TRUE(back.at(im)[i].T_cam_obj().isApprox(list[i].T_cam_obj(), 0.0));
    }
  }
  EXPECT_EQ(SerializeSceneGt(back), ReadFileToString(path));
}

TEST(CameraInfoTest, RoundTripAndExactBytes) {
  CameraInfo c;
  c.intrinsics.width = 640;
  c.intrinsics.height = 480;
  c.intrinsics.fx = 572.41;
  c.intrinsics.fy = 573.57;
  c.intrinsics.cx = 325.26;
  c.intrinsics.cy = 242.04;
  c.depth_scale = 0.1;
  const std::string dir = testing_util::MakeTempDir();
  WriteCameraInfo(dir + "/camera.json", c);
  EXPECT_EQ(ReadFileToString(dir + "/camera.json"),
            "{\n  \"cx\": 325.26,\n  \"cy\": 242.04,\n  \"depth_scale\": 0.1,\n  \"fx\": 572.41,\n"
            "  \"fy\": 573.57,\n  \"height\": 480,\n  \"width\": 640\n}");
  const CameraInfo back = ReadCameraInfo(dir + "/camera.json");
  EXPECT_EQ(back.intrinsics.width, 640);
  EXPECT_EQ(back.intrinsics.height, 480);
  EXPECT_EQ(back.intrinsics.fx, 572.41);
  EXPECT_EQ(back.intrinsics.cy, 242.04);
  ASSERT_TRUE(back.depth_scale.has_value());
  EXPECT_EQ(*back.depth_scale, 0.1);
  // Without depth_scale.
  c.depth_scale.reset();
  WriteCameraInfo(dir + "/camera2.json", c);
  EXPECT_EQ(ReadFileToString(dir + "/camera2.json").find("depth_scale"), std::string::npos);
  EXPECT_FALSE(ReadCameraInfo(dir + "/camera2.json").depth_scale.has_value());
  // The one-line style of the format doc reads too.
  testing_util::WriteRaw(
      dir + "/camera3.json",
      R"({"cx": 325.26, "cy": 242.04, "depth_scale": 1.0, "fx": 572.41, "fy": 573.57, "height": 480, "width": 640})");
  EXPECT_EQ(*ReadCameraInfo(dir + "/camera3.json").depth_scale, 1.0);
  // An invalid camera is not written.
  c.intrinsics.fx = 0;
  EXPECT_THROW(WriteCameraInfo(dir + "/bad.json", c), Error);
  EXPECT_FALSE(FileExists(dir + "/bad.json"));
}

TEST(SceneCameraTest, RoundTripWithAndWithoutWorldPose) {
  SceneCameras cams;
  SceneCamera a;
  a.cam_K << 572.4114, 0, 325.2611, 0, 573.57043, 242.04899, 0, 0, 1;
  a.depth_scale = 1.0;
  cams[0] = a;
  SceneCamera b = a;
  b.depth_scale = 0.1;
  b.cam_R_w2c = Rot(0.3, {0, 1, 1});
  b.cam_t_w2c = Eigen::Vector3d(10.5, -3.25, 800.0);
  b.view_level = 2;
  cams[3] = b;
  const std::string path = testing_util::MakeTempDir() + "/scene_camera.json";
  WriteSceneCameras(path, cams);
  const SceneCameras back = ReadSceneCameras(path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back.at(0).cam_K, a.cam_K);
  EXPECT_EQ(back.at(0).depth_scale, 1.0);
  EXPECT_FALSE(back.at(0).cam_R_w2c.has_value());
  EXPECT_FALSE(back.at(0).cam_t_w2c.has_value());
  EXPECT_FALSE(back.at(0).view_level.has_value());
  EXPECT_FALSE(back.at(0).T_cam_world().has_value());
  EXPECT_EQ(back.at(3).depth_scale, 0.1);
  ASSERT_TRUE(back.at(3).cam_R_w2c.has_value());
  EXPECT_EQ(*back.at(3).cam_R_w2c, *b.cam_R_w2c);
  EXPECT_EQ(*back.at(3).cam_t_w2c, *b.cam_t_w2c);
  EXPECT_EQ(*back.at(3).view_level, 2);
  const std::optional<Pose> T = back.at(3).T_cam_world();
  ASSERT_TRUE(T.has_value());
  EXPECT_TRUE(T->translation().isApprox(*b.cam_t_w2c));
  EXPECT_EQ(SerializeSceneCameras(back), ReadFileToString(path));
}

TEST(SceneCameraTest, ExactBytes) {
  SceneCameras cams;
  SceneCamera c;
  c.cam_K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  c.depth_scale = 0.1;
  c.cam_R_w2c = Eigen::Matrix3d::Identity();
  c.cam_t_w2c = Eigen::Vector3d(0, 0, 700);
  cams[2] = c;
  c.cam_R_w2c.reset();
  c.cam_t_w2c.reset();
  c.depth_scale = 1.0;
  cams[10] = c;
  EXPECT_EQ(SerializeSceneCameras(cams),
            "{\n"
            "  \"2\": {\"cam_K\": [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0], "
            "\"cam_R_w2c\": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], \"cam_t_w2c\": [0.0, "
            "0.0, 700.0], "
            "\"depth_scale\": 0.1},\n"
            "  \"10\": {\"cam_K\": [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0], "
            "\"depth_scale\": 1.0}\n"
            "}");
}

TEST(SceneGtInfoTest, RoundTripAndExactBytes) {
  SceneGtInfo info;
  GtInfo g;
  g.px_count_all = 24;
  g.px_count_valid = 17;
  g.px_count_visib = 12;
  g.visib_fract = 0.5;
  g.bbox_obj = {-2, 1, 7, 2};
  g.bbox_visib = {0, 1, 3, 2};
  info[0] = {g, GtInfo()};
  EXPECT_EQ(
      SerializeSceneGtInfo(info),
      "{\n"
      "  \"0\": [{\"bbox_obj\": [-2, 1, 7, 2], \"bbox_visib\": [0, 1, 3, 2], \"px_count_all\": 24, "
      "\"px_count_valid\": 17, \"px_count_visib\": 12, \"visib_fract\": 0.5}, "
      "{\"bbox_obj\": [-1, -1, -1, -1], \"bbox_visib\": [-1, -1, -1, -1], \"px_count_all\": 0, "
      "\"px_count_valid\": 0, \"px_count_visib\": 0, \"visib_fract\": 0.0}]\n"
      "}");
  g.visib_fract = 2.0 / 3.0;
  info[7] = {g};
  const std::string path = testing_util::MakeTempDir() + "/scene_gt_info.json";
  WriteSceneGtInfo(path, info);
  const SceneGtInfo back = ReadSceneGtInfo(path);
  ASSERT_EQ(back.size(), 2u);
  ASSERT_EQ(back.at(0).size(), 2u);
  EXPECT_EQ(back.at(0)[0].bbox_obj, g.bbox_obj);
  EXPECT_EQ(back.at(0)[0].px_count_valid, 17);
  EXPECT_EQ(back.at(0)[1].bbox_visib, (std::array<int, 4>{-1, -1, -1, -1}));
  EXPECT_EQ(back.at(7)[0].visib_fract, 2.0 / 3.0);
  EXPECT_EQ(SerializeSceneGtInfo(back), ReadFileToString(path));
}

ModelsInfo SymmetricModels() {
  ModelsInfo info;
  ModelInfo plain;
  plain.diameter = 102.099;
  plain.min = {-37.9343, -38.7996, -45.8845};
  plain.size = {75.8686, 77.5992, 91.769};
  info[1] = plain;
  ModelInfo discrete = plain;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Rot(M_PI, {0, 0, 1});
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0.232611, 0.694388, -0.0792063);
  discrete.symmetries_discrete = {T};
  T.topLeftCorner<3, 3>() = Rot(M_PI, {1, 0, 0});
  discrete.symmetries_discrete.push_back(T);
  info[10] = discrete;
  ModelInfo continuous = plain;
  continuous.symmetries_continuous = {{Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 0)}};
  info[2] = continuous;
  ModelInfo both = plain;
  both.symmetries_discrete = {discrete.symmetries_discrete[1]};
  both.symmetries_continuous = {{Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1.5, -2.0, 0)}};
  info[3] = both;
  return info;
}

TEST(ModelsInfoTest, RoundTripWithSymmetries) {
  const ModelsInfo info = SymmetricModels();
  const std::string path = testing_util::MakeTempDir() + "/models_info.json";
  WriteModelsInfo(path, info);
  const ModelsInfo back = ReadModelsInfo(path);
  ASSERT_EQ(back.size(), info.size());
  for (const auto& [id, m] : info) {
    const ModelInfo& b = back.at(id);
    EXPECT_EQ(b.diameter, m.diameter);
    EXPECT_EQ(b.min, m.min);
    EXPECT_EQ(b.size, m.size);
    ASSERT_EQ(b.symmetries_discrete.size(), m.symmetries_discrete.size()) << id;
    for (size_t i = 0; i < m.symmetries_discrete.size(); ++i) {
      EXPECT_EQ(b.symmetries_discrete[i], m.symmetries_discrete[i]);
    }
    ASSERT_EQ(b.symmetries_continuous.size(), m.symmetries_continuous.size()) << id;
    for (size_t i = 0; i < m.symmetries_continuous.size(); ++i) {
      EXPECT_EQ(b.symmetries_continuous[i].axis, m.symmetries_continuous[i].axis);
      EXPECT_EQ(b.symmetries_continuous[i].offset, m.symmetries_continuous[i].offset);
    }
  }
  const std::string bytes = ReadFileToString(path);
  EXPECT_EQ(SerializeModelsInfo(back), bytes);
  // Line for object 2 (keys sorted, continuous symmetry as a list of {axis, offset}).
  EXPECT_NE(
      bytes.find(
          "  \"2\": {\"diameter\": 102.099, \"min_x\": -37.9343, \"min_y\": -38.7996, "
          "\"min_z\": -45.8845, \"size_x\": 75.8686, \"size_y\": 77.5992, \"size_z\": 91.769, "
          "\"symmetries_continuous\": [{\"axis\": [0.0, 0.0, 1.0], \"offset\": [0.0, 0.0, "
          "0.0]}]},\n"),
      std::string::npos)
      << bytes;
  // The objects appear in numeric order 1, 2, 3, 10.
  EXPECT_LT(bytes.find("\"3\":"), bytes.find("\"10\":"));
}

TEST(ModelsInfoTest, ReadsTheRealLmoFile) {
  const ModelsInfo info = ReadModelsInfo(testing_util::LmoDir() + "/models/models_info.json");
  ASSERT_EQ(info.size(), 8u);
  for (int id : {1, 5, 6, 8, 9, 10, 11, 12}) EXPECT_EQ(info.count(id), 1u) << id;
  EXPECT_EQ(info.at(1).diameter, 102.099);
  EXPECT_EQ(info.at(8).min.x(), -114.738);
  EXPECT_EQ(info.at(12).size.z(), 90.8);
  EXPECT_EQ(info.at(10).symmetries_discrete.size(), 1u);  // eggbox
  EXPECT_EQ(info.at(11).symmetries_discrete.size(), 1u);  // glue
  EXPECT_TRUE(info.at(1).symmetries_discrete.empty());
  EXPECT_EQ(info.at(10).symmetries_discrete[0](0, 0), -0.999964);
  EXPECT_EQ(info.at(10).symmetries_discrete[0](3, 3), 1.0);
  EXPECT_EQ(GetSymmetryTransformations(info.at(10)).size(), 2u);
  EXPECT_EQ(GetSymmetryTransformations(info.at(1)).size(), 1u);
}

TEST(SymmetryTest, SetSizes) {
  const ModelsInfo info = SymmetricModels();
  EXPECT_EQ(GetSymmetryTransformations(info.at(1)).size(), 1u);         // identity only
  EXPECT_EQ(GetSymmetryTransformations(info.at(10)).size(), 3u);        // N = 2 discrete -> N + 1
  EXPECT_EQ(GetSymmetryTransformations(info.at(2)).size(), 315u);       // ceil(pi / 0.01)
  EXPECT_EQ(GetSymmetryTransformations(info.at(3)).size(), 2u * 315u);  // (N + 1) * 315
  EXPECT_EQ(GetSymmetryTransformations(info.at(2), 0.1).size(), 32u);   // ceil(31.4159...)
  ModelInfo two = info.at(2);
  two.symmetries_continuous.push_back({Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::Zero()});
  EXPECT_EQ(GetSymmetryTransformations(two).size(), 630u);  // the continuous sets are concatenated
  ModelInfo combined = info.at(10);
  combined.symmetries_continuous = info.at(2).symmetries_continuous;
  EXPECT_EQ(GetSymmetryTransformations(combined).size(), 3u * 315u);
}

TEST(SymmetryTest, ElementsAreTheDocumentedTransforms) {
  const ModelsInfo info = SymmetricModels();
  // Discrete: identity first, then the listed transforms in order.
  const std::vector<Pose> d = GetSymmetryTransformations(info.at(10));
  EXPECT_TRUE(d[0].isApprox(Pose::Identity(), 0.0));
  EXPECT_TRUE(d[1].matrix().isApprox(info.at(10).symmetries_discrete[0], 0.0));
  EXPECT_TRUE(d[2].matrix().isApprox(info.at(10).symmetries_discrete[1], 0.0));
  // Continuous about z through (1.5, -2, 0): rotation i by 2 pi i / 315, axis points fixed.
  const ModelInfo& both = info.at(3);
  const std::vector<Pose> s = GetSymmetryTransformations(both);
  const Eigen::Vector3d on_axis(1.5, -2.0, 42.0);
  for (size_t i = 0; i < 315; ++i) {
    ASSERT_TRUE(IsRotation(s[i].linear(), 1e-9));
    const double expected = 2 * M_PI * i / 315;
    const double angle = RotationAngleBetween(Eigen::Matrix3d::Identity(), s[i].linear());
    EXPECT_NEAR(angle, std::min(expected, 2 * M_PI - expected), 1e-9) << i;
    EXPECT_LT((s[i] * on_axis - on_axis).norm(), 1e-9) << i;
  }
  EXPECT_TRUE(s[0].isApprox(Pose::Identity(), 1e-12));
  // Combined: entry 315 + i is continuous_i * discrete_1 (R = R_c R_d, t = R_c t_d + t_c).
  const Pose Td = MakePose(both.symmetries_discrete[0].topLeftCorner<3, 3>(),
                           both.symmetries_discrete[0].topRightCorner<3, 1>());
  for (size_t i : {0u, 1u, 100u, 314u}) {
    EXPECT_TRUE(s[315 + i].isApprox(s[i] * Td, 1e-12)) << i;
  }
}

TEST(TestTargetsTest, RoundTripAndExactBytes) {
  const std::string dir = testing_util::MakeTempDir();
  const std::vector<TestTarget> targets = {{48, 3, 5, 1}, {48, 3, 12, 2}, {2, 1000, 1, 1}};
  WriteTestTargets(dir + "/test_targets_bop19.json", targets);
  EXPECT_EQ(ReadFileToString(dir + "/test_targets_bop19.json"),
            "[\n"
            "  {\"im_id\": 3, \"inst_count\": 1, \"obj_id\": 5, \"scene_id\": 48},\n"
            "  {\"im_id\": 3, \"inst_count\": 2, \"obj_id\": 12, \"scene_id\": 48},\n"
            "  {\"im_id\": 1000, \"inst_count\": 1, \"obj_id\": 1, \"scene_id\": 2}\n"
            "]");
  const std::vector<TestTarget> back = ReadTestTargets(dir + "/test_targets_bop19.json");
  ASSERT_EQ(back.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].scene_id, targets[i].scene_id);
    EXPECT_EQ(back[i].im_id, targets[i].im_id);
    EXPECT_EQ(back[i].obj_id, targets[i].obj_id);
    EXPECT_EQ(back[i].inst_count, targets[i].inst_count);
  }
  const std::vector<ImageTarget> images = {{1, 0}, {1, 7}, {3, 2}};
  WriteImageTargets(dir + "/test_targets_bop24.json", images);
  EXPECT_EQ(ReadFileToString(dir + "/test_targets_bop24.json"),
            "[\n  {\"im_id\": 0, \"scene_id\": 1},\n  {\"im_id\": 7, \"scene_id\": 1},\n"
            "  {\"im_id\": 2, \"scene_id\": 3}\n]");
  const std::vector<ImageTarget> images_back = ReadImageTargets(dir + "/test_targets_bop24.json");
  ASSERT_EQ(images_back.size(), 3u);
  EXPECT_EQ(images_back[1].im_id, 7);
  EXPECT_EQ(images_back[2].scene_id, 3);
  // Empty lists round-trip as well.
  WriteImageTargets(dir + "/empty.json", {});
  EXPECT_TRUE(ReadImageTargets(dir + "/empty.json").empty());
}

TEST(EnumerateTestTargetsTest, CountsVisibleInstancesPerObject) {
  SceneGt gt;
  SceneGtInfo info;
  auto add = [&](int im, int obj, double visib) {
    gt[im].push_back(GtInstance::FromPose(obj, Pose::Identity()));
    GtInfo g;
    g.visib_fract = visib;
    info[im].push_back(g);
  };
  add(0, 5, 0.9);
  add(0, 2, 0.1);   // exactly at the threshold: counts
  add(0, 5, 0.05);  // below: does not count
  add(0, 5, 0.4);
  add(3, 7, 0.0999);  // image 3 has no visible instance: no target
  add(4, 1, 1.0);
  const std::vector<TestTarget> t = EnumerateTestTargets(9, gt, info);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[0].scene_id, 9);
  EXPECT_EQ(t[0].im_id, 0);
  EXPECT_EQ(t[0].obj_id, 2);
  EXPECT_EQ(t[0].inst_count, 1);
  EXPECT_EQ(t[1].im_id, 0);
  EXPECT_EQ(t[1].obj_id, 5);
  EXPECT_EQ(t[1].inst_count, 2);
  EXPECT_EQ(t[2].im_id, 4);
  EXPECT_EQ(t[2].obj_id, 1);
  EXPECT_EQ(t[2].inst_count, 1);
  EXPECT_EQ(EnumerateTestTargets(9, gt, info, 0.0).size(), 4u);
  // GT and GT info out of step.
  info[4].push_back(GtInfo());
  EXPECT_THROW(EnumerateTestTargets(9, gt, info), Error);
}

TEST(GtInstanceTest, PoseConversions) {
  const Pose T = MakePose(Rot(0.4, {1, -1, 0}), {1, 2, 3});
  const GtInstance g = GtInstance::FromPose(4, T);
  EXPECT_EQ(g.obj_id, 4);
  EXPECT_TRUE(g.T_cam_obj().isApprox(T, 0.0));
  EXPECT_EQ(g.cam_t_m2c, Eigen::Vector3d(1, 2, 3));
}

}  // namespace
}  // namespace dlppf
