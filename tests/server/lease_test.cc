// One cycle, one rig: the rig lease of the service (a capture takes it for its session; Msg 6,
// release or the holder's silence ends it; other captures wait in order), and two clients running
// Steps 1-7 concurrently whose every pose belongs to the scene that client captured.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "datasets/objects/catalogue.h"
#include "src/core/file_io.h"
#include "src/server/rigs.h"
#include "src/server/service.h"
#include "src/sim/sensors.h"

namespace dlppf {
namespace {

std::string Call(const std::string& method, const std::string& members) {
  return "<?xml version=\"1.0\"?><methodCall><methodName>" + method +
         "</methodName><params><param><value><struct>" + members +
         "</struct></value></param></params></methodCall>";
}
std::string Int(const std::string& k, int v) {
  return "<member><name>" + k + "</name><value><int>" + std::to_string(v) +
         "</int></value></member>";
}
std::string Dbl(const std::string& k, double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return "<member><name>" + k + "</name><value><double>" + s.str() + "</double></value></member>";
}
std::string Str(const std::string& k, const std::string& v) {
  return "<member><name>" + k + "</name><value><string>" + v + "</string></value></member>";
}
std::string Bool(const std::string& k, bool v) {
  return "<member><name>" + k + "</name><value><boolean>" + (v ? "1" : "0") +
         "</boolean></value></member>";
}
Pose FromRowMajor(const std::array<double, 16>& m) {
  Eigen::Matrix3d R;
  for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = m[(i / 3) * 4 + i % 3];
  return MakePose(R, Eigen::Vector3d(m[3], m[7], m[11]));
}
bool IsFault(const std::string& r) { return r.find("<fault>") != std::string::npos; }
std::string Member(const std::string& r, const std::string& name) {
  const std::regex re("<name>" + name + "</name>\\s*<value>\\s*(?:<[a-z0-9.]+>)?([^<]*)");
  std::smatch m;
  return std::regex_search(r, m, re) ? m[1].str() : "";
}
std::string ArrayMember(const std::string& r, const std::string& name) {
  const size_t at = r.find("<name>" + name + "</name>");
  if (at == std::string::npos) return "";
  const size_t end = r.find("</array>", at);
  return "<member>" + r.substr(at, end + 8 - at) + "</value></member>";
}
std::vector<double> Numbers(const std::string& r, const std::string& name) {
  const std::string part = ArrayMember(r, name);
  std::vector<double> v;
  const std::regex re("<double>([^<]*)</double>");
  for (auto it = std::sregex_iterator(part.begin(), part.end(), re); it != std::sregex_iterator();
       ++it)
    v.push_back(std::stod((*it)[1].str()));
  return v;
}

class LeaseTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = testing::TempDir() + "/dlppf_lease_" + std::to_string(getpid());
    std::filesystem::remove_all(dir_);
    ExportCatalogue(dir_, CatalogueOptions(), {1, 3, 7});
  }
  void Make(double lease_timeout_s, double lease_wait_s) {
    SimRigOptions ro;
    ro.seed = 5;
    rig_ = std::make_unique<SimulatedRig>(ro);
    estimator_ = MakePoseEstimator("ppf", dir_ + "/models");
    RigCalibration cal = NominalCalibration(ro.layout);
    diameters_ = DiametersFromModelsInfo(dir_ + "/models/models_info.json");
    pipeline_ =
        std::make_unique<HybridPipeline>(&rig_->robot(), &rig_->top_camera(), &rig_->hand_camera(),
                                         estimator_.get(), diameters_, cal, PipelineOptions());
    SimScenario sc;
    sc.objects = {1, 3, 7};
    server_rig_ = MakeSimServerRig(rig_.get(), sc);
    ServiceOptions so;
    so.out_dir = dir_ + "/out";
    so.lease_timeout_s = lease_timeout_s;
    so.lease_wait_s = lease_wait_s;
    service_ = std::make_unique<PipelineService>(pipeline_.get(), server_rig_.get(), so);
  }
  // The journal's line for `capture`: the target's id and true pose.
  bool Truth(int capture, int* obj_id, Pose* T_base_obj) {
    std::ifstream in(dir_ + "/out/ground_truth.jsonl");
    for (std::string line; std::getline(in, line);) {
      const nlohmann::json j = nlohmann::json::parse(line);
      if (j["capture"] != capture) continue;
      for (const auto& o : j["objects"]) {
        if (!o["target"]) continue;
        *obj_id = o["obj_id"];
        std::array<double, 16> m;
        for (int i = 0; i < 16; ++i) m[i] = o["T_base_obj"][i];
        *T_base_obj = FromRowMajor(m);
        return true;
      }
    }
    return false;
  }
  // One client's Steps 1-7 on the capture it just took: locate the target from the journal's truth
  // (the client's "detector"), move, estimate; the pose error against that capture's truth.
  struct Outcome {
    int capture = -1;
    double te_mm = 1e9, re_deg = 180;
    std::string error;
  };
  Outcome Cycle(std::string* session) {
    Outcome o;
    const std::string r2 = service_->HandleXml(
        Call("capture", Int("msg_id", 1) + (session->empty() ? "" : Str("session", *session))));
    if (IsFault(r2)) return o.error = r2, o;
    *session = Member(r2, "session");
    o.capture = std::stoi(Member(r2, "capture"));
    int obj = 0;
    Pose T_base_obj;
    if (!Truth(o.capture, &obj, &T_base_obj)) return o.error = "no truth line", o;
    const Eigen::Vector3d p_top =
        rig_->options().layout.T_base_cam_top.inverse() * T_base_obj.translation();
    const PinholeIntrinsics K = RcVisardColor();
    const Eigen::Vector2d c = K.Project(p_top);
    const double d_px = K.fx * diameters_.at(obj) / p_top.z();
    const std::string r4 = service_->HandleXml(
        Call("locate", Int("msg_id", 3) + Str("session", *session) + Dbl("u", c.x()) +
                           Dbl("v", c.y()) + Dbl("diameter_px", d_px)));
    if (IsFault(r4) || Member(r4, "reachable") != "1") return o.error = r4, o;
    const std::string moved = service_->HandleXml(
        Call("move_robot", Str("session", *session) + ArrayMember(r4, "T_base_flange")));
    if (IsFault(moved)) return o.error = moved, o;
    const std::string r6 = service_->HandleXml(
        Call("estimate", Int("msg_id", 5) + Str("session", *session) + Int("class_id", obj)));
    if (IsFault(r6) || Member(r6, "found") != "1") return o.error = r6, o;
    const std::vector<double> T = Numbers(r6, "T_base_obj");
    std::array<double, 16> m;
    std::copy(T.begin(), T.end(), m.begin());
    const Pose est = FromRowMajor(m);
    o.te_mm = (est.translation() - T_base_obj.translation()).norm();
    const double c_angle = ((est.linear().transpose() * T_base_obj.linear()).trace() - 1) / 2;
    o.re_deg = std::acos(std::clamp(c_angle, -1.0, 1.0)) * 180 / M_PI;
    return o;
  }

  static std::string dir_;
  std::unique_ptr<SimulatedRig> rig_;
  std::unique_ptr<PoseEstimator> estimator_;
  std::map<int, double> diameters_;
  std::unique_ptr<HybridPipeline> pipeline_;
  std::unique_ptr<ServerRig> server_rig_;
  std::unique_ptr<PipelineService> service_;
};
std::string LeaseTest::dir_;

TEST_F(LeaseTest, ACaptureWaitsForTheHolderAndNamesIt) {
  Make(30.0, 0.3);
  const std::string a = service_->HandleXml(Call("capture", Int("msg_id", 1)));
  ASSERT_FALSE(IsFault(a)) << a;
  const std::string sa = Member(a, "session");
  const auto t0 = std::chrono::steady_clock::now();
  const std::string b = service_->HandleXml(Call("capture", Int("msg_id", 1)));
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(IsFault(b));
  EXPECT_NE(b.find("leased to session '" + sa + "'"), std::string::npos) << b;
  EXPECT_GE(waited, 0.29);
  EXPECT_LT(waited, 2.0);
  const std::string status = service_->HandleXml(Call("status", ""));
  EXPECT_EQ(Member(status, "lease_holder"), sa);
  // The holder captures again (its own lease), then releases; the other gets the rig.
  EXPECT_FALSE(
      IsFault(service_->HandleXml(Call("capture", Int("msg_id", 1) + Str("session", sa)))));
  EXPECT_NE(service_->HandleXml(Call("release", Str("session", sa))).find("<boolean>1</boolean>"),
            std::string::npos);
  const std::string b2 = service_->HandleXml(Call("capture", Int("msg_id", 1)));
  ASSERT_FALSE(IsFault(b2)) << b2;
  // The released session may not act on the scene the other one set up.
  const std::string late =
      service_->HandleXml(Call("locate", Int("msg_id", 3) + Str("session", sa) + Dbl("u", 640) +
                                             Dbl("v", 480) + Dbl("diameter_px", 150)));
  EXPECT_TRUE(IsFault(late));
  EXPECT_NE(late.find("out of order, expected Msg 1"), std::string::npos) << late;
  // Releasing what one does not hold is no error and frees nothing.
  EXPECT_NE(service_->HandleXml(Call("release", Str("session", sa))).find("<boolean>0</boolean>"),
            std::string::npos);
  EXPECT_EQ(Member(service_->HandleXml(Call("status", "")), "lease_holder"), Member(b2, "session"));
}

TEST_F(LeaseTest, ASilentHolderLosesTheLeaseToTheNextCapture) {
  Make(0.3, 5.0);
  const std::string a = service_->HandleXml(Call("capture", Int("msg_id", 1)));
  const std::string sa = Member(a, "session");
  const std::string r4 =
      service_->HandleXml(Call("locate", Int("msg_id", 3) + Str("session", sa) + Dbl("u", 640) +
                                             Dbl("v", 480) + Dbl("diameter_px", 150)));
  ASSERT_FALSE(IsFault(r4)) << r4;
  const auto t0 = std::chrono::steady_clock::now();
  const std::string b =
      service_->HandleXml(Call("capture", Int("msg_id", 1)));  // waits out the 0.3 s
  ASSERT_FALSE(IsFault(b)) << b;
  EXPECT_GT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.25);
  const std::string moved = service_->HandleXml(
      Call("move_robot", Str("session", sa) + ArrayMember(r4, "T_base_flange")));
  EXPECT_TRUE(IsFault(moved));
  EXPECT_NE(moved.find("rig lease has ended"), std::string::npos) << moved;
  // Its state went back to "capture first".
  const std::string again = service_->HandleXml(
      Call("estimate", Int("msg_id", 5) + Str("session", sa) + Int("class_id", 3)));
  EXPECT_NE(again.find("expected Msg 1"), std::string::npos) << again;
}

TEST_F(LeaseTest, KeepLeaseHoldsTheRigAcrossQueriesOfOneCapture) {
  Make(30.0, 0.2);
  std::string s;
  const Outcome first = Cycle(&s);
  ASSERT_TRUE(first.error.empty()) << first.error;
  // Cycle() ended with a plain Msg 6: the lease is free.
  EXPECT_EQ(Member(service_->HandleXml(Call("status", "")), "lease_holder"), "");
  const std::string r2 = service_->HandleXml(Call("capture", Int("msg_id", 1) + Str("session", s)));
  const std::string r4 =
      service_->HandleXml(Call("locate", Int("msg_id", 3) + Str("session", s) + Dbl("u", 640) +
                                             Dbl("v", 480) + Dbl("diameter_px", 150)));
  ASSERT_FALSE(IsFault(r4)) << r4;
  ASSERT_FALSE(IsFault(service_->HandleXml(
      Call("move_robot", Str("session", s) + ArrayMember(r4, "T_base_flange")))));
  const std::string r6 =
      service_->HandleXml(Call("estimate", Int("msg_id", 5) + Str("session", s) +
                                               Int("class_id", 3) + Bool("keep_lease", true)));
  ASSERT_FALSE(IsFault(r6)) << r6;
  EXPECT_EQ(Member(service_->HandleXml(Call("status", "")), "lease_holder"), s);
  EXPECT_TRUE(IsFault(service_->HandleXml(
      Call("capture", Int("msg_id", 1)))));  // still held: the other waits 0.2 s
  EXPECT_FALSE(IsFault(
      service_->HandleXml(Call("locate", Int("msg_id", 3) + Str("session", s) + Dbl("u", 640) +
                                             Dbl("v", 480) + Dbl("diameter_px", 150)))));
  EXPECT_TRUE(IsFault(
      service_->HandleXml(Call("estimate", Int("msg_id", 5) + Str("session", s) +
                                               Int("class_id", 3) + Str("keep_lease", "yes")))));
}

// Issue 27's target: two clients running Steps 1-7 concurrently, 100 cycles each; every pose of
// both within 5 cm / 5 deg of the truth of the scene that client captured. Without the lease, one
// client's capture between the other's Msg 4 and Msg 5 would put another object (1, 3, 7 alternate)
// or another turntable angle under the hand camera.
TEST_F(LeaseTest, TwoClientsConcurrentlyEachPoseBelongsToItsOwnCapture) {
  Make(30.0, 60.0);
  constexpr int kCycles = 100;
  std::vector<Outcome> outcomes[2];
  std::thread clients[2];
  for (int c = 0; c < 2; ++c) {
    clients[c] = std::thread([&, c]() {
      std::string session;
      for (int k = 0; k < kCycles; ++k) outcomes[c].push_back(Cycle(&session));
    });
  }
  for (auto& t : clients) t.join();
  std::set<int> captures;
  for (int c = 0; c < 2; ++c) {
    ASSERT_EQ(outcomes[c].size(), static_cast<size_t>(kCycles));
    for (const Outcome& o : outcomes[c]) {
      EXPECT_TRUE(o.error.empty())
          << "client " << c << ", capture " << o.capture << ": " << o.error.substr(0, 300);
      EXPECT_LT(o.te_mm, 50.0) << "client " << c << ", capture " << o.capture;
      EXPECT_LT(o.re_deg, 5.0) << "client " << c << ", capture " << o.capture;
      captures.insert(o.capture);
    }
  }
  EXPECT_EQ(captures.size(),
            2u * kCycles);  // every capture index once: no cycle saw another's scene
}

}  // namespace
}  // namespace dlppf
