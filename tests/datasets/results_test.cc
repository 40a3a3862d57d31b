#include "datasets/results.h"

#include <gtest/gtest.h>

#include <cmath>

#include "src/core/error.h"
#include "src/core/file_io.h"
#include "tests/core/test_util.h"

namespace dlppf {
namespace {

PoseEstimate Estimate(int scene, int im, int obj, double score, double angle, double time) {
  PoseEstimate e;
  e.scene_id = scene;
  e.im_id = im;
  e.obj_id = obj;
  e.score = score;
  e.R = Eigen::AngleAxisd(angle, Eigen::Vector3d(1, 2, 2).normalized()).toRotationMatrix();
  e.t = Eigen::Vector3d(10.0 * obj + 0.25, -3.5 * im, 1000.0 + angle);
  e.time = time;
  return e;
}

TEST(BopResultsTest, ExactBytes) {
  PoseEstimate e;
  e.scene_id = 2;
  e.im_id = 96;
  e.obj_id = 6;
  e.score = 0.99984;
  e.t = Eigen::Vector3d(340.72, 89.88, 1295.48);
  e.time = 37.42;
  EXPECT_EQ(SerializeBopResults({e}),
            "scene_id,im_id,obj_id,score,R,t,time\n"
            "2,96,6,0.99984,1.0 0.0 0.0 0.0 1.0 0.0 0.0 0.0 1.0,340.72 89.88 1295.48,37.42");
  EXPECT_EQ(SerializeBopResults({}), "scene_id,im_id,obj_id,score,R,t,time");
}

TEST(BopResultsTest, FileRoundTripIsExact) {
  std::vector<PoseEstimate> results = {
      Estimate(1, 0, 5, 0.9, 0.3, 0.125), Estimate(1, 0, 8, 0.2, 2.9, 0.125),
      Estimate(1, 3, 5, 1.0 / 3.0, -1.0, -1.0), Estimate(48, 1000, 12, 1e-5, 0.0, 12.5)};
  const std::string path = testing_util::MakeTempDir() + "/dlppf_lmo-test.csv";
  WriteBopResults(path, results);
  const std::vector<PoseEstimate> back = ReadBopResults(path);
  ASSERT_EQ(back.size(), results.size());
  for (size_t i = 0; i < results.size(); ++i) {
    EXPECT_EQ(back[i].scene_id, results[i].scene_id);
    EXPECT_EQ(back[i].im_id, results[i].im_id);
    EXPECT_EQ(back[i].obj_id, results[i].obj_id);
    EXPECT_EQ(back[i].score, results[i].score);
    EXPECT_EQ(back[i].R, results[i].R);  // shortest round-trip digits: bit-exact
    EXPECT_EQ(back[i].t, results[i].t);
    EXPECT_EQ(back[i].time, results[i].time);
    EXPECT_TRUE(back[i].T_cam_obj().isApprox(results[i].T_cam_obj(), 0.0));
  }
  EXPECT_EQ(SerializeBopResults(back), ReadFileToString(path));
}

TEST(BopResultsTest, ParsesBopToolkitStyleLines) {
  // A line as found in bop_toolkit's test data (R rounded to 4 decimals), with CRLF, a blank line
  // and a time differing by less than 1 ms for the same image.
  const std::string text =
      "scene_id,im_id,obj_id,score,R,t,time\r\n"
      "2,96,6,0.99984,0.6994 -0.6789 -0.2236 -0.3220 -0.0199 -0.9465 0.6381 0.7340 -0.2325,"
      "340.72 89.88 1295.48,37.42\r\n"
      "\r\n"
      "2,96,9,1,1 0 0 0 1 0 0 0 1, 1 2 3 ,37.4205\r\n";
  const std::vector<PoseEstimate> r = ParseBopResults(text, "cnos_lmo-test.csv");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].obj_id, 6);
  EXPECT_EQ(r[0].R(1, 2), -0.9465);
  EXPECT_EQ(r[0].t.z(), 1295.48);
  EXPECT_EQ(r[0].time, 37.42);
  EXPECT_EQ(r[1].score, 1.0);
  EXPECT_EQ(r[1].t, Eigen::Vector3d(1, 2, 3));
  // Without a header line.
  const std::vector<PoseEstimate> h =
      ParseBopResults("1,2,3,0.5,1 0 0 0 1 0 0 0 1,0 0 0,-1", "x.csv");
  ASSERT_EQ(h.size(), 1u);
  EXPECT_EQ(h[0].time, -1.0);
  // Different images may have different times.
  EXPECT_EQ(ParseBopResults(
                "1,2,3,0.5,1 0 0 0 1 0 0 0 1,0 0 0,1\n1,3,3,0.5,1 0 0 0 1 0 0 0 1,0 0 0,2", "y.csv")
                .size(),
            2u);
}

TEST(BopResultsTest, ReadsColumnsByTheHeadersNames) {
  // The BOP19 names in another order: read by name, not by position (which would take the object id
  // for the image id).
  const std::vector<PoseEstimate> r = ParseBopResults(
      "scene_id,obj_id,im_id,score,R,t,time\n2,6,96,0.5,1 0 0 0 1 0 0 0 1,1 2 3,4\n", "reordered.csv");
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].scene_id, 2);
  EXPECT_EQ(r[0].im_id, 96);
  EXPECT_EQ(r[0].obj_id, 6);
  EXPECT_EQ(r[0].t, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(r[0].time, 4.0);
  const std::vector<PoseEstimate> spaced = ParseBopResults(
      "time, t, R, score, obj_id, im_id, scene_id\n4,1 2 3,1 0 0 0 1 0 0 0 1,0.5,6,96,2", "spaced.csv");
  ASSERT_EQ(spaced.size(), 1u);
  EXPECT_EQ(spaced[0].im_id, 96);
  EXPECT_EQ(spaced[0].score, 0.5);
  // A missing, unknown or repeated column is refused, naming it.
  const std::string row = "\n2,96,6,0.5,1 0 0 0 1 0 0 0 1,1 2 3,4";
  for (const auto& [header, says] : std::vector<std::pair<std::string, std::string>>{
           {"scene_id,im_id,obj_id,score,R,t,cost", "unknown column 'cost'"},
           {"scene_id,im_id,obj_id,score,R,t", "missing column 'time'"},
           {"scene_id,im_id,im_id,score,R,t,time", "column 'im_id' given twice"}}) {
    try {
      ParseBopResults(header + row, "bad_header.csv");
      ADD_FAILURE() << header;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad_header.csv"), std::string::npos) << e.what();
    }
  }
}

TEST(BopResultsTest, NamesSplitAsBopToolkitSplitsThem) {
  // inout.parse_result_filename: method, then dataset-split[-type]; further '_' parts are an id.
  struct Case {
    std::string file, method, dataset, split, type, folder;
  };
  for (const Case& c : std::vector<Case>{
           {"/r/ppf_tt-test-hand200.csv", "ppf", "tt", "test", "hand200", "test_hand200"},
           {"cnos_lmo-test.csv", "cnos", "lmo", "test", "", "test"},
           {"gdrnpp_tless-test-primesense_run2.csv", "gdrnpp", "tless", "test", "primesense", "test_primesense"},
           {"x_ycbv-test.json.gz", "x", "ycbv", "test", "", "test"},
           // dlppf's old split names: "hand_200" is cut at its '_' (split type "hand").
           {"ppf_tt-test-hand_200.csv", "ppf", "tt", "test", "hand", "test_hand"}}) {
    BopResultName n;
    std::string why;
    ASSERT_TRUE(ParseBopResultName(c.file, &n, &why)) << c.file << ": " << why;
    EXPECT_EQ(n.method, c.method) << c.file;
    EXPECT_EQ(n.dataset, c.dataset) << c.file;
    EXPECT_EQ(n.split, c.split) << c.file;
    EXPECT_EQ(n.split_type, c.type) << c.file;
    EXPECT_EQ(n.SplitFolder(), c.folder) << c.file;
  }
  for (const std::string bad : {"results.csv", "ppf_tt.csv", "_tt-test.csv", "ppf_-test.csv"}) {
    std::string why;
    EXPECT_FALSE(ParseBopResultName(bad, nullptr, &why)) << bad;
    EXPECT_NE(why.find("METHOD_DATASET-SPLIT"), std::string::npos) << why;
  }
}

TEST(BopResultsTest, CheckCountsAndRefusesWhatBopRefuses) {
  const std::string dir = testing_util::MakeTempDir();
  const std::string good = dir + "/ppf_tt-test-top.csv";
  PoseEstimate a = Estimate(1, 0, 5, 0.9, 0.3, 0.5), b = Estimate(1, 0, 8, 0.2, 2.9, 0.5),
               c = Estimate(2, 4, 5, 0.7, 1.0, -1.0);
  WriteBopResults(good, {a, b, c});
  const ResultsCheck r = CheckBopResults(good);
  EXPECT_EQ(r.estimates, 3u);
  EXPECT_EQ(r.images, 2u);
  EXPECT_EQ(r.objects, 2u);
  EXPECT_EQ(r.images_without_time, 1u);
  ASSERT_TRUE(r.name_parses);
  EXPECT_EQ(r.name.SplitFolder(), "test_top");
  // Empty, and one image with two times: bop_toolkit's check fails both.
  WriteBopResults(dir + "/ppf_tt-test-top.csv", {});
  EXPECT_THROW(CheckBopResults(dir + "/ppf_tt-test-top.csv"), Error);
  b.time = 0.7;
  WriteFileAtomic(dir + "/times.csv", SerializeBopResults({a}) + "\n" + SerializeBopResults({b}).substr(37));
  EXPECT_THROW(CheckBopResults(dir + "/times.csv"), Error);
  // A name bop_toolkit cannot parse is reported, not fatal.
  WriteBopResults(dir + "/results.csv", {a});
  EXPECT_FALSE(CheckBopResults(dir + "/results.csv").name_parses);
}

TEST(BopResultsTest, EmptyFileHasNoEstimates) {
  // As inout.load_bop_results: no lines, no estimates (not an error).
  EXPECT_TRUE(ParseBopResults("", "empty.csv").empty());
  EXPECT_TRUE(ParseBopResults("scene_id,im_id,obj_id,score,R,t,time\n", "header_only.csv").empty());
}

TEST(BopResultsTest, WriterRejectsNonFiniteValues) {
  PoseEstimate e = Estimate(1, 1, 1, 0.5, 0.1, 1.0);
  e.t.y() = std::nan("");
  const std::string path = testing_util::MakeTempDir() + "/bad.csv";
  EXPECT_THROW(WriteBopResults(path, {e}), Error);
  EXPECT_FALSE(FileExists(path));
}

}  // namespace
}  // namespace dlppf
