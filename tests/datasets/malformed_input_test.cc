// Broken inputs of every parser: each must raise dlppf::Error naming the file and the field at
// fault, never crash or throw anything else.
#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "datasets/bop.h"
#include "datasets/bop_images.h"
#include "datasets/results.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"
#include "tests/core/test_util.h"

namespace dlppf {
namespace {

using Reader = std::function<void(const std::string& path)>;

struct BrokenInput {
  std::string name;                // test name, also the file name stem
  std::string extension;           // ".ply", ".json", ".csv", ...
  std::string content;             // bytes of the file
  Reader read;                     // the reader under test
  std::vector<std::string> hints;  // substrings the message must contain (besides the path)
};

std::ostream& operator<<(std::ostream& os, const BrokenInput& b) { return os << b.name; }

const Reader kPly = [](const std::string& p) { ReadPly(p); };
const Reader kSceneGt = [](const std::string& p) { ReadSceneGt(p); };
const Reader kSceneCamera = [](const std::string& p) { ReadSceneCameras(p); };
const Reader kSceneGtInfo = [](const std::string& p) { ReadSceneGtInfo(p); };
const Reader kCamera = [](const std::string& p) { ReadCameraInfo(p); };
const Reader kModelsInfo = [](const std::string& p) { ReadModelsInfo(p); };
const Reader kTargets = [](const std::string& p) { ReadTestTargets(p); };
const Reader kResults = [](const std::string& p) { ReadBopResults(p); };
const Reader kDetections = [](const std::string& p) { ReadDetections(p); };
const Reader kDepthPng = [](const std::string& p) { ReadDepthPng(p, 1.0); };
const Reader kDepthExr = [](const std::string& p) { ReadDepthExr(p); };
const Reader kMask = [](const std::string& p) { ReadMask(p); };

TriangleMesh Tetrahedron() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  return m;
}

const char kPlyHeader[] =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float "
    "z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";

const char kIdentity[] = "1 0 0 0 1 0 0 0 1";
const char kCsvHeader[] = "scene_id,im_id,obj_id,score,R,t,time\n";

std::string Csv(const std::string& line) { return kCsvHeader + line; }

std::vector<BrokenInput> BrokenInputs() {
  const std::string binary = SerializePly(Tetrahedron(), PlyFormat::kBinaryLittleEndian);
  std::string more_vertices = binary;
  more_vertices.replace(more_vertices.find("element vertex 4"), 16, "element vertex 5");
  const std::string ascii_vertices = "0 0 0\n1 0 0\n0 1 0\n";
  const std::string gt_ok = R"("cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [0, 0, 500])";
  const std::string info_ok =
      R"("bbox_obj": [1, 2, 3, 4], "bbox_visib": [1, 2, 3, 4], "px_count_all": 10, "px_count_valid": 9, "px_count_visib": 8)";
  const std::string model_ok =
      R"("diameter": 10, "min_x": -5, "min_y": -5, "min_z": -5, "size_x": 10, "size_y": 10, "size_z": 10)";
  const std::string det_ok = R"("scene_id": 1, "image_id": 2, "category_id": 3, "score": 0.5)";
  const std::string line_ok = std::string(",") + kIdentity + ",0 0 500,";
  return {
      // ---- PLY ----
      {"PlyTruncatedBinary",
       ".ply",
       binary.substr(0, binary.size() - 5),
       kPly,
       {"face 3", "truncated"}},
      {"PlyWrongVertexCount", ".ply", more_vertices, kPly, {"face"}},
      // Found by fuzz_ply: the index was cast to long long for the message (undefined beyond its range).
      {"PlyHugeFaceIndex", ".ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar float vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7.7e43\n",
       kPly, {"vertex index 7.7e+43 out of range"}},
      // Found by fuzz_ply.
      {"PlyTwoVertexElements", ".ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\n"
       "property float ny\nproperty float nz\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
       "end_header\n0 0 0 0 0 1\n1 1 1\n",
       kPly, {"more than one 'element vertex'"}},
      {"PlyUnknownPropertyType",
       ".ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n0\n",
       kPly,
       {"header line 4", "unknown type 'float128'"}},
      {"PlyNanVertexAscii",
       ".ply",
       std::string(kPlyHeader) + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n",
       kPly,
       {"vertex 1", "non-finite"}},
      {"PlyFaceIndexOutOfRange",
       ".ply",
       std::string(kPlyHeader) + ascii_vertices + "3 0 1 9\n",
       kPly,
       {"face 0", "vertex index 9 out of range"}},
      {"PlyMissingEndHeader",
       ".ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty "
       "float z\n",
       kPly,
       {"header", "end_header"}},
      {"PlyBadMagic",
       ".ply",
       std::string("plx") + (kPlyHeader + 3) + ascii_vertices + "3 0 1 2\n",
       kPly,
       {"header", "magic"}},
      {"PlyUnknownFormat",
       ".ply",
       "ply\nformat binary_middle_endian 1.0\nelement vertex 0\nproperty float x\nend_header\n",
       kPly,
       {"header line 2", "binary_middle_endian"}},
      {"PlyHugeElementCount",
       ".ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n\x01\x02\x03\x04",
       kPly,
       {"element vertex", "too short"}},
      {"PlyTrailingBytes",
       ".ply",
       binary + "junk",
       kPly,
       {"body", "4 bytes after the last element"}},
      {"PlyNegativeListCount",
       ".ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty "
       "float z\n"
       "element face 1\nproperty list char int vertex_indices\nend_header\n" +
           ascii_vertices + "-1 0 1 2\n",
       kPly,
       {"face 0", "list length"}},
      {"PlyTwoCornerFace",
       ".ply",
       std::string(kPlyHeader) + ascii_vertices + "2 0 1\n",
       kPly,
       {"face 0", "at least 3"}},
      {"PlyNotANumber",
       ".ply",
       std::string(kPlyHeader) + "0 abc 0\n1 0 0\n0 1 0\n3 0 1 2\n",
       kPly,
       {"vertex 0 property y", "expected a number"}},
      {"PlyFractionalIndex",
       ".ply",
       std::string(kPlyHeader) + ascii_vertices + "3 0 1.5 2\n",
       kPly,
       {"face 0", "expected an integer"}},
      {"PlyMissingZ",
       ".ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 "
       "0\n",
       kPly,
       {"element vertex", "x, y or z"}},
      {"PlyEmptyFile", ".ply", "", kPly, {"magic"}},
      // ---- BOP JSON ----
      {"JsonSyntaxError", ".json", R"({"0": [{"obj_id": 1,]})", kSceneGt, {"invalid JSON"}},
      {"JsonNanToken",
       ".json",
       "{\"0\": [{" + gt_ok.substr(0, gt_ok.size() - 5) + "NaN], \"obj_id\": 1}]}",
       kSceneGt,
       {"invalid JSON"}},
      {"CamKWrongType",
       ".json",
       R"({"0": {"cam_K": "572 0 325 0 573 242 0 0 1", "depth_scale": 1.0}})",
       kSceneCamera,
       {"[\"0\"].cam_K", "expected a list of 9 numbers, got string"}},
      {"CamKEightNumbers",
       ".json",
       R"({"0": {"cam_K": [572, 0, 325, 0, 573, 242, 0, 0], "depth_scale": 1.0}})",
       kSceneCamera,
       {"[\"0\"].cam_K", "expected 9 numbers, got 8"}},
      {"CamKNotIntrinsic",
       ".json",
       R"({"0": {"cam_K": [572, 0, 325, 0, 573, 242, 0, 0, 0], "depth_scale": 1.0}})",
       kSceneCamera,
       {"[\"0\"].cam_K"}},
      {"DepthScaleNegative",
       ".json",
       R"({"5": {"cam_K": [572, 0, 325, 0, 573, 242, 0, 0, 1], "depth_scale": -1}})",
       kSceneCamera,
       {"[\"5\"].depth_scale", "positive"}},
      {"CamRw2cSixNumbers",
       ".json",
       R"({"0": {"cam_K": [572, 0, 325, 0, 573, 242, 0, 0, 1], "cam_R_w2c": [1, 0, 0, 0, 1, 0]}})",
       kSceneCamera,
       {"[\"0\"].cam_R_w2c", "expected 9 numbers, got 6"}},
      {"GtMissingObjId",
       ".json",
       "{\"0\": [{" + gt_ok + "}]}",
       kSceneGt,
       {"[\"0\"][0].obj_id", "missing field"}},
      {"GtObjIdNotInteger",
       ".json",
       "{\"3\": [{" + gt_ok + ", \"obj_id\": 1.5}]}",
       kSceneGt,
       {"[\"3\"][0].obj_id", "expected an integer"}},
      {"GtObjIdZero",
       ".json",
       "{\"3\": [{" + gt_ok + ", \"obj_id\": 0}]}",
       kSceneGt,
       {"[\"3\"][0].obj_id", "positive"}},
      {"GtTranslationString",
       ".json",
       R"({"0": [{"cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [0, 0, "500"], "obj_id": 1}]})",
       kSceneGt,
       {"[\"0\"][0].cam_t_m2c[2]", "expected a number"}},
      {"GtNonIntegerKey",
       ".json",
       "{\"abc\": [{" + gt_ok + ", \"obj_id\": 1}]}",
       kSceneGt,
       {"key \"abc\"", "integer id"}},
      {"GtNegativeKey", ".json", "{\"-1\": []}", kSceneGt, {"key \"-1\""}},
      {"GtTopLevelList", ".json", "[]", kSceneGt, {"expected a JSON object"}},
      {"GtInstancesNotAList",
       ".json",
       "{\"0\": {\"obj_id\": 1}}",
       kSceneGt,
       {"[\"0\"]", "list of instances"}},
      {"GtInfoVisibFractAboveOne",
       ".json",
       "{\"0\": [{" + info_ok + ", \"visib_fract\": 1.5}]}",
       kSceneGtInfo,
       {"[\"0\"][0].visib_fract", "[0, 1]"}},
      {"GtInfoBboxThreeNumbers",
       ".json",
       R"({"0": [{"bbox_obj": [1, 2, 3], "bbox_visib": [1, 2, 3, 4], "px_count_all": 1, "px_count_valid": 1, "px_count_visib": 1, "visib_fract": 1.0}]})",
       kSceneGtInfo,
       {"[\"0\"][0].bbox_obj", "[x, y, w, h]"}},
      {"GtInfoNegativeCount",
       ".json",
       R"({"0": [{"bbox_obj": [1, 2, 3, 4], "bbox_visib": [1, 2, 3, 4], "px_count_all": -1, "px_count_valid": 1, "px_count_visib": 1, "visib_fract": 1.0}]})",
       kSceneGtInfo,
       {"[\"0\"][0]", "non-negative"}},
      {"CameraMissingFx",
       ".json",
       R"({"cx": 325.26, "cy": 242.04, "fy": 573.57, "height": 480, "width": 640})",
       kCamera,
       {"fx", "missing field"}},
      {"CameraZeroWidth",
       ".json",
       R"({"cx": 1, "cy": 1, "fx": 1, "fy": 1, "height": 480, "width": 0})",
       kCamera,
       {"size"}},
      {"ModelsInfoSymmetry15Numbers",
       ".json",
       "{\"1\": {" + model_ok +
           ", \"symmetries_discrete\": [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0]]}}",
       kModelsInfo,
       {"[\"1\"].symmetries_discrete[0]", "expected 16 numbers, got 15"}},
      // Found by fuzz_bop_json: nlohmann throws out_of_range, not parse_error, for a number beyond double.
      {"ModelsInfoNumberOverflow", ".json", "{\"1\": {\"diameter\": 77.5E992}}", kModelsInfo, {"invalid JSON", "number overflow"}},
      {"ModelsInfoSymmetryNotRotation",
       ".json",
       "{\"1\": {" + model_ok +
           ", \"symmetries_discrete\": [[2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]]}}",
       kModelsInfo,
       {"[\"1\"].symmetries_discrete[0]", "orthonormal"}},
      {"ModelsInfoZeroAxis",
       ".json",
       "{\"1\": {" + model_ok +
           ", \"symmetries_continuous\": [{\"axis\": [0, 0, 0], \"offset\": [0, 0, 0]}]}}",
       kModelsInfo,
       {"[\"1\"].symmetries_continuous[0].axis", "non-zero"}},
      {"ModelsInfoNegativeDiameter",
       ".json",
       R"({"1": {"diameter": -1, "min_x": 0, "min_y": 0, "min_z": 0, "size_x": 1, "size_y": 1, "size_z": 1}})",
       kModelsInfo,
       {"[\"1\"].diameter", "positive"}},
      {"TargetsStringSceneId",
       ".json",
       R"([{"im_id": 3, "inst_count": 1, "obj_id": 5, "scene_id": "48"}])",
       kTargets,
       {"[0].scene_id", "expected an integer, got string"}},
      {"TargetsZeroInstances",
       ".json",
       R"([{"im_id": 3, "inst_count": 0, "obj_id": 5, "scene_id": 48}])",
       kTargets,
       {"[0].inst_count", "positive"}},
      // ---- results CSV ----
      {"CsvSixFields",
       ".csv",
       Csv("1,2,3,0.5," + std::string(kIdentity) + ",0 0 500"),
       kResults,
       {"line 2", "expected 7 comma-separated fields", "got 6"}},
      {"CsvNonOrthonormalR",
       ".csv",
       Csv("1,2,3,0.5,1 0 0 0 2 0 0 0 1,0 0 500,1.0"),
       kResults,
       {"line 2 R", "not a rotation matrix"}},
      {"CsvReflectionR",
       ".csv",
       Csv("1,2,3,0.5,1 0 0 0 1 0 0 0 -1,0 0 500,1.0"),
       kResults,
       {"line 2 R", "not a rotation matrix"}},
      {"CsvEightRValues",
       ".csv",
       Csv("1,2,3,0.5,1 0 0 0 1 0 0 0,0 0 500,1.0"),
       kResults,
       {"line 2 R", "expected 9 space-separated numbers, got 8"}},
      {"CsvNanInT",
       ".csv",
       Csv("1,2,3,0.5," + std::string(kIdentity) + ",0 nan 500,1.0"),
       kResults,
       {"line 2 t", "finite"}},
      {"CsvInconsistentTimes",
       ".csv",
       Csv("1,2,3,0.5" + line_ok + "1.0\n1,2,4,0.5" + line_ok + "1.5"),
       kResults,
       {"line 3 time", "scene 1 image 2"}},
      {"CsvScoreNotANumber",
       ".csv",
       Csv("1,2,3,high" + line_ok + "1.0"),
       kResults,
       {"line 2 score", "expected a number, got 'high'"}},
      {"CsvObjIdNotInteger",
       ".csv",
       Csv("1,2,3.5,0.5" + line_ok + "1.0"),
       kResults,
       {"line 2 obj_id", "expected an integer"}},
      // ---- detections JSON / RLE ----
      {"DetStringImageId",
       ".json",
       R"([{"scene_id": 1, "image_id": "2", "category_id": 3, "score": 0.5, "bbox": [0, 0, 1, 1]}])",
       kDetections,
       {"[0].image_id", "expected an integer, got string"}},
      {"DetFloatCategoryId",
       ".json",
       R"([{"scene_id": 1, "image_id": 2, "category_id": 3.0, "score": 0.5, "bbox": [0, 0, 1, 1]}])",
       kDetections,
       {"[0].category_id", "expected an integer"}},
      {"DetRleCountsDoNotSum",
       ".json",
       "[{" + det_ok +
           R"(, "bbox": [0, 0, 1, 1], "segmentation": {"counts": [1, 1, 1, 2], "size": [3, 2]}}])",
       kDetections,
       {"[0].segmentation.counts", "runs sum to 5, expected height*width = 6"}},
      {"DetRleCompressedString",
       ".json",
       "[{" + det_ok +
           R"(, "bbox": [0, 0, 1, 1], "segmentation": {"counts": "0`0h0", "size": [3, 2]}}])",
       kDetections,
       {"[0].segmentation.counts", "compressed"}},
      {"DetRleNegativeRun",
       ".json",
       "[{" + det_ok +
           R"(, "bbox": [0, 0, 1, 1], "segmentation": {"counts": [4, -1, 3], "size": [3, 2]}}])",
       kDetections,
       {"[0].segmentation.counts[1]", "non-negative"}},
      {"DetRleBadSize",
       ".json",
       "[{" + det_ok +
           R"(, "bbox": [0, 0, 1, 1], "segmentation": {"counts": [6], "size": [3, 2, 1]}}])",
       kDetections,
       {"[0].segmentation.size"}},
      // Found by fuzz_detections_json: a size beyond int was cast before it was checked.
      {"DetRleHugeSize",
       ".json",
       "[{" + det_ok +
           R"(, "bbox": [0, 0, 1, 1], "segmentation": {"counts": [6], "size": [1.29e16, 2]}}])",
       kDetections,
       {"[0].segmentation.size", "at most 100 megapixels"}},
      {"DetNegativeBboxWidth",
       ".json",
       "[{" + det_ok + R"(, "bbox": [10, 10, -5, 3]}])",
       kDetections,
       {"[0].bbox", "non-negative"}},
      {"DetBboxThreeNumbers",
       ".json",
       "[{" + det_ok + R"(, "bbox": [10, 10, 5]}])",
       kDetections,
       {"[0].bbox", "expected 4 numbers, got 3"}},
      {"DetMissingScore",
       ".json",
       R"([{"scene_id": 1, "image_id": 2, "category_id": 3, "bbox": [0, 0, 1, 1]}])",
       kDetections,
       {"[0].score", "missing field"}},
      {"DetInconsistentTimes",
       ".json",
       "[{" + det_ok + R"(, "bbox": [0, 0, 1, 1], "time": 1.0}, {)" + det_ok +
           R"(, "bbox": [0, 0, 1, 1], "time": 2.0}])",
       kDetections,
       {"[1].time", "differs"}},
      {"DetTopLevelObject", ".json", "{\"0\": []}", kDetections, {"expected a list of detections"}},
      // ---- empty and undecodable files ----
      {"EmptySceneCamera", ".json", "", kSceneCamera, {"invalid JSON"}},
      {"EmptyDepthPng", ".png", "", kDepthPng, {"empty image file"}},
      {"GarbageDepthPng",
       ".png",
       "\x89PNG\r\n\x1a\nthis is not a png",
       kDepthPng,
       {"cannot decode image"}},
      {"GarbageMask", ".png", "not an image at all", kMask, {"cannot decode image"}},
      {"GarbageExr", ".exr", "v/1\x01 definitely not OpenEXR", kDepthExr, {"OpenEXR"}},
  };
}

class MalformedInputTest : public ::testing::TestWithParam<BrokenInput> {};

// Runs `read` on `path` and checks it throws dlppf::Error mentioning the path and every hint.
void ExpectDlppfError(const Reader& read, const std::string& path,
                      const std::vector<std::string>& hints) {
  try {
    read(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << "message lacks the file name: " << msg;
    for (const std::string& h : hints)
      EXPECT_NE(msg.find(h), std::string::npos) << "lacks '" << h << "': " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-dlppf exception: " << e.what();
  }
}

TEST_P(MalformedInputTest, ThrowsErrorNamingFileAndField) {
  const BrokenInput& in = GetParam();
  const std::string path = testing_util::MakeTempDir() + "/" + in.name + in.extension;
  testing_util::WriteRaw(path, in.content);
  ExpectDlppfError(in.read, path, in.hints);
}

INSTANTIATE_TEST_SUITE_P(All, MalformedInputTest, ::testing::ValuesIn(BrokenInputs()),
                         [](const ::testing::TestParamInfo<BrokenInput>& i) {
                           return i.param.name;
                         });

TEST(MalformedInputExtraTest, CaseCount) { EXPECT_GE(BrokenInputs().size(), 20u); }

TEST(MalformedInputExtraTest, MissingFilesAndDirectories) {
  const std::string dir = testing_util::MakeTempDir();
  const std::vector<Reader> readers = {kPly,        kSceneGt,    kSceneCamera, kSceneGtInfo,
                                       kCamera,     kModelsInfo, kTargets,     kResults,
                                       kDetections, kDepthPng,   kDepthExr,    kMask};
  for (const Reader& r : readers) {
    ExpectDlppfError(r, dir + "/does_not_exist.xyz", {"file not found"});
    ExpectDlppfError(r, dir, {"is a directory"});
  }
}

TEST(MalformedInputExtraTest, RleCountsNotSummingInMemory) {
  Rle rle;
  rle.height = 2;
  rle.width = 2;
  rle.counts = {1, 1};
  try {
    RleToMask(rle);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("segmentation.counts"), std::string::npos) << e.what();
  }
}

// Every prefix of valid files and random corruptions either parse or raise dlppf::Error.
void ExpectParsesOrDlppfError(const std::function<void()>& f, const std::string& what) {
  try {
    f();
  } catch (const Error&) {
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": non-dlppf exception " << e.what();
  }
}

TEST(MalformedInputExtraTest, TruncatedPlyAtEveryByte) {
  TriangleMesh m = Tetrahedron();
  m.normals.assign(4, Eigen::Vector3f(0, 0, 1));
  m.colors.assign(4, {{1, 2, 3}});
  for (PlyFormat format :
       {PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian, PlyFormat::kBinaryBigEndian}) {
    const std::string bytes = SerializePly(m, format);
    int errors = 0;
    for (size_t n = 0; n < bytes.size(); ++n) {
      try {
        ParsePly(bytes.substr(0, n), "prefix.ply");
      } catch (const Error&) {
        ++errors;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "prefix " << n << ": " << e.what();
      }
    }
    if (format != PlyFormat::kAscii)
      EXPECT_EQ(errors, static_cast<int>(bytes.size()));  // all rejected
    else
      EXPECT_GT(errors, static_cast<int>(bytes.size()) * 9 / 10);
  }
}

TEST(MalformedInputExtraTest, CorruptedBinaryPlyNeverCrashes) {
  const std::string bytes = SerializePly(Tetrahedron(), PlyFormat::kBinaryLittleEndian);
  std::mt19937 rng(77);
  std::uniform_int_distribution<size_t> pos(0, bytes.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int trial = 0; trial < 500; ++trial) {
    std::string b = bytes;
    for (int k = 0; k < 1 + trial % 4; ++k) b[pos(rng)] = static_cast<char>(byte(rng));
    ExpectParsesOrDlppfError([&] { ParsePly(b, "corrupt.ply"); }, "trial " + std::to_string(trial));
  }
}

TEST(MalformedInputExtraTest, TruncatedJsonAndCsvAtEveryByte) {
  const std::string dir = testing_util::MakeTempDir();
  SceneGt gt;
  gt[0] = {GtInstance::FromPose(1, Pose::Identity())};
  gt[1] = {GtInstance::FromPose(2, Pose::Identity())};
  const std::string json = SerializeSceneGt(gt);
  for (size_t n = 0; n < json.size(); ++n) {
    const std::string path = dir + "/scene_gt.json";
    testing_util::WriteRaw(path, json.substr(0, n));
    try {
      ReadSceneGt(path);
      ADD_FAILURE() << "prefix " << n << " of scene_gt.json parsed";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
  PoseEstimate e;
  e.scene_id = 1;
  e.score = 0.5;
  e.t = Eigen::Vector3d(1, 2, 3);
  const std::string csv = SerializeBopResults({e, e});
  for (size_t n = 0; n < csv.size(); ++n) {
    ExpectParsesOrDlppfError([&] { ParseBopResults(csv.substr(0, n), "prefix.csv"); },
                             "csv prefix " + std::to_string(n));
  }
}

}  // namespace
}  // namespace dlppf
