// The XML-RPC service: the Steps 1-7 message sequence on the simulated rig, the session state machine,
// malformed requests answered with faults, and the HTTP transport on a free loopback port.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <thread>

#include "datasets/objects/catalogue.h"
#include "src/core/file_io.h"
#include "src/server/rigs.h"
#include "src/server/service.h"

namespace dlppf {
namespace {

std::string Call(const std::string& method, const std::string& members) {
  return "<?xml version=\"1.0\"?><methodCall><methodName>" + method + "</methodName><params><param><value><struct>" +
         members + "</struct></value></param></params></methodCall>";
}
std::string Int(const std::string& k, int v) {
  return "<member><name>" + k + "</name><value><int>" + std::to_string(v) + "</int></value></member>";
}
std::string Dbl(const std::string& k, double v) {
  return "<member><name>" + k + "</name><value><double>" + std::to_string(v) + "</double></value></member>";
}
std::string Str(const std::string& k, const std::string& v) {
  return "<member><name>" + k + "</name><value><string>" + v + "</string></value></member>";
}
bool IsFault(const std::string& response) { return response.find("<fault>") != std::string::npos; }
// The text of member `name` in a response (the first occurrence).
std::string Member(const std::string& response, const std::string& name) {
  const std::regex re("<name>" + name + "</name>\\s*<value>\\s*(?:<[a-z0-9]+>)?([^<]*)");
  std::smatch m;
  return std::regex_search(response, m, re) ? m[1].str() : "";
}
// The numbers of an array member.
std::vector<double> Numbers(const std::string& response, const std::string& name) {
  const size_t at = response.find("<name>" + name + "</name>");
  std::vector<double> v;
  if (at == std::string::npos) return v;
  const size_t end = response.find("</array>", at);
  const std::string part = response.substr(at, end - at);
  const std::regex re("<double>([^<]*)</double>");
  for (auto it = std::sregex_iterator(part.begin(), part.end(), re); it != std::sregex_iterator(); ++it)
    v.push_back(std::stod((*it)[1].str()));
  return v;
}
std::string PoseMember(const std::string& k, const std::vector<double>& m) {
  std::string s = "<member><name>" + k + "</name><value><array><data>";
  for (double x : m) s += "<value><double>" + std::to_string(x) + "</double></value>";
  return s + "</data></array></value></member>";
}

class ServiceTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = testing::TempDir() + "/dlppf_service_" + std::to_string(getpid());  // ctest runs tests in parallel processes
    std::filesystem::remove_all(dir_);
    ExportCatalogue(dir_, CatalogueOptions(), {3});
  }
  void SetUp() override {
    SimRigOptions ro;
    ro.seed = 3;
    rig_ = std::make_unique<SimulatedRig>(ro);
    estimator_ = MakePoseEstimator("ppf", dir_ + "/models");
    RigCalibration cal = NominalCalibration(ro.layout);
    pipeline_ = std::make_unique<HybridPipeline>(&rig_->robot(), &rig_->top_camera(), &rig_->hand_camera(), estimator_.get(),
                                                 DiametersFromModelsInfo(dir_ + "/models/models_info.json"), cal,
                                                 PipelineOptions());
    SimScenario sc;
    sc.objects = {3};
    server_rig_ = MakeSimServerRig(rig_.get(), sc);
    ServiceOptions so;
    so.out_dir = dir_ + "/out";
    service_ = std::make_unique<PipelineService>(pipeline_.get(), server_rig_.get(), so);
  }
  static std::string dir_;
  std::unique_ptr<SimulatedRig> rig_;
  std::unique_ptr<PoseEstimator> estimator_;
  std::unique_ptr<HybridPipeline> pipeline_;
  std::unique_ptr<ServerRig> server_rig_;
  std::unique_ptr<PipelineService> service_;
};
std::string ServiceTest::dir_;

TEST_F(ServiceTest, StepsOneToSevenFindTheDuck) {
  const std::string r2 = service_->HandleXml(Call("capture", Int("msg_id", 1)));
  ASSERT_FALSE(IsFault(r2)) << r2;
  EXPECT_EQ(Member(r2, "msg_id"), "2");
  const std::string session = Member(r2, "session");
  ASSERT_FALSE(session.empty());
  EXPECT_TRUE(std::filesystem::exists(Member(r2, "image_path")));
  // The client's detector: the box of the duck in the top view, from the truth here.
  const std::string truth = ReadFileToString(dir_ + "/out/ground_truth.jsonl");
  EXPECT_NE(truth.find("\"obj_id\":3"), std::string::npos) << truth;
  const Pose T_base_obj = rig_->TrueT_base_obj(0);
  const PinholeIntrinsics K = RcVisardColor();  // the top view's 1280x960 colour image
  const Eigen::Vector2d c = K.Project(rig_->options().layout.T_base_cam_top.inverse() * T_base_obj.translation());
  const std::string r4 = service_->HandleXml(
      Call("locate", Int("msg_id", 3) + Str("session", session) + Dbl("u", c.x()) + Dbl("v", c.y()) + Dbl("diameter_px", 180)));
  ASSERT_FALSE(IsFault(r4)) << r4;
  EXPECT_EQ(Member(r4, "msg_id"), "4");
  EXPECT_EQ(Member(r4, "reachable"), "1");
  const std::vector<double> A_base = Numbers(r4, "A_base");
  ASSERT_EQ(A_base.size(), 3u);
  // The duck's top (90 mm tall), or a little above: the minimum over thousands of noisy stereo depths at
  // 1.1 m lies a few sigma (3-4 mm each) in front of the surface, the paper's safe side.
  EXPECT_GT(A_base[2], T_base_obj.translation().z() + 45 - 3.0);
  EXPECT_LT(A_base[2], T_base_obj.translation().z() + 45 + 25.0);
  // Out of order: Msg 5 before the robot moved.
  const std::string early = service_->HandleXml(Call("estimate", Int("msg_id", 5) + Str("session", session) + Int("class_id", 3)));
  EXPECT_TRUE(IsFault(early));
  EXPECT_NE(early.find("expected move_robot"), std::string::npos) << early;
  const std::string moved = service_->HandleXml(Call("move_robot", Str("session", session) + PoseMember("T_base_flange", Numbers(r4, "T_base_flange"))));
  ASSERT_FALSE(IsFault(moved)) << moved;
  EXPECT_EQ(Member(moved, "arrived"), "1");
  // An unknown class id is a fault and keeps the state.
  EXPECT_TRUE(IsFault(service_->HandleXml(Call("estimate", Int("msg_id", 5) + Str("session", session) + Int("class_id", 8)))));
  const std::string r6 = service_->HandleXml(Call("estimate", Int("msg_id", 5) + Str("session", session) + Int("class_id", 3)));
  ASSERT_FALSE(IsFault(r6)) << r6;
  EXPECT_EQ(Member(r6, "msg_id"), "6");
  EXPECT_EQ(Member(r6, "found"), "1");
  const std::vector<double> T = Numbers(r6, "T_base_obj");
  ASSERT_EQ(T.size(), 16u);
  EXPECT_LT((Eigen::Vector3d(T[3], T[7], T[11]) - T_base_obj.translation()).norm(), 10.0);
  EXPECT_EQ(Numbers(r6, "euler_zyx_deg").size(), 3u);
  // Step 7's "next query": Msg 3 again is allowed, Msg 5 is not.
  EXPECT_TRUE(IsFault(service_->HandleXml(Call("estimate", Int("msg_id", 5) + Str("session", session) + Int("class_id", 3)))));
  const std::string status = service_->HandleXml("<?xml version=\"1.0\"?><methodCall><methodName>status</methodName></methodCall>");
  EXPECT_EQ(Member(status, "captures"), "1");
  EXPECT_EQ(Member(status, "estimates"), "1");
}

TEST_F(ServiceTest, AutoDistanceNeedsTheClassAtLocate) {
  // `dlppf serve --distance auto`: Msg 3 must name the class (the working distance is the class's), an
  // unknown one is a fault, and Msg 4 reports the distance the move plan used.
  PipelineOptions po;
  po.active_distance = ActiveDistanceOptions();
  SimRigOptions ro;
  HybridPipeline pipeline(&rig_->robot(), &rig_->top_camera(), &rig_->hand_camera(), estimator_.get(),
                          DiametersFromModelsInfo(dir_ + "/models/models_info.json"), NominalCalibration(ro.layout), po);
  ServiceOptions so;
  so.out_dir = dir_ + "/out_auto";
  PipelineService service(&pipeline, server_rig_.get(), so);
  const std::string r2 = service.HandleXml(Call("capture", Int("msg_id", 1)));
  ASSERT_FALSE(IsFault(r2)) << r2;
  const std::string session = Member(r2, "session");
  const Eigen::Vector2d c = RcVisardColor().Project(ro.layout.T_base_cam_top.inverse() * rig_->TrueT_base_obj(0).translation());
  const std::string box = Int("msg_id", 3) + Str("session", session) + Dbl("u", c.x()) + Dbl("v", c.y()) + Dbl("diameter_px", 180);
  const std::string none = service.HandleXml(Call("locate", box));
  EXPECT_TRUE(IsFault(none));
  EXPECT_NE(none.find("send a known class_id"), std::string::npos) << none;
  EXPECT_TRUE(IsFault(service.HandleXml(Call("locate", box + Int("class_id", 8)))));
  const std::string r4 = service.HandleXml(Call("locate", box + Int("class_id", 3)));
  ASSERT_FALSE(IsFault(r4)) << r4;
  EXPECT_EQ(Member(r4, "reachable"), "1");
  const double expected = ActiveWorkingDistance(DiametersFromModelsInfo(dir_ + "/models/models_info.json").at(3),
                                                ActiveDistanceOptions())
                              .distance_mm;
  EXPECT_NEAR(std::stod(Member(r4, "working_distance_mm")), expected, 1e-3);
  const std::vector<double> A = Numbers(r4, "A_base"), T = Numbers(r4, "T_base_cam_hand");
  ASSERT_EQ(A.size(), 3u);
  ASSERT_EQ(T.size(), 16u);
  EXPECT_NEAR(T[11] - A[2], expected, 1e-3);
  const std::string status = service.HandleXml("<?xml version=\"1.0\"?><methodCall><methodName>status</methodName></methodCall>");
  EXPECT_EQ(Member(status, "active_distance"), "1");
}

TEST_F(ServiceTest, MalformedRequestsGetFaultsAndTheServiceStaysUp) {
  const std::vector<std::string> bad = {
      "",
      "not xml at all",
      "<?xml version=\"1.0\"?><methodCall><methodName>capture</methodName><params><param><value><struct>",
      Call("no_such_method", Int("msg_id", 1)),
      Call("capture", Int("msg_id", 3)),                        // wrong message for the method
      Call("capture", Str("msg_id", "1")),                      // wrong type
      Call("capture", Int("msg_id", 1) + Str("inline_image", "yes")),
      Call("locate", Int("msg_id", 3)),                         // no session
      Call("locate", Int("msg_id", 3) + Str("session", "s999")),  // unknown session
      Call("move_robot", Str("session", "s1")),
      "<?xml version=\"1.0\"?><methodCall><methodName>capture</methodName><params><param><value><int>1</int></value>"
      "</param></params></methodCall>",                         // not a struct
  };
  for (const std::string& b : bad) EXPECT_TRUE(IsFault(service_->HandleXml(b))) << b;
  // A session is opened, then locate gets a centre outside the image, a NaN, a string.
  const std::string r2 = service_->HandleXml(Call("capture", Int("msg_id", 1)));
  const std::string s = Member(r2, "session");
  EXPECT_TRUE(IsFault(service_->HandleXml(Call("locate", Int("msg_id", 3) + Str("session", s) + Dbl("u", 5000) + Dbl("v", 10) + Dbl("diameter_px", 50)))));
  EXPECT_TRUE(IsFault(service_->HandleXml(Call("locate", Int("msg_id", 3) + Str("session", s) + Str("u", "x") + Dbl("v", 10) + Dbl("diameter_px", 50)))));
  EXPECT_TRUE(IsFault(service_->HandleXml(Call("locate", Int("msg_id", 3) + Str("session", s) + Dbl("v", 10) + Dbl("diameter_px", 50)))));
  // A move to a pose that is no rigid transform.
  const std::string r4 = service_->HandleXml(Call("locate", Int("msg_id", 3) + Str("session", s) + Dbl("u", 640) + Dbl("v", 480) + Dbl("diameter_px", 150)));
  ASSERT_FALSE(IsFault(r4)) << r4;
  std::vector<double> scaled = Numbers(r4, "T_base_flange");
  scaled[0] += 0.5;
  EXPECT_TRUE(IsFault(service_->HandleXml(Call("move_robot", Str("session", s) + PoseMember("T_base_flange", scaled)))));
  // Sessions are independent: a second client starts its own cycle once the first releases the rig.
  EXPECT_NE(service_->HandleXml(Call("release", Str("session", s))).find("<boolean>1</boolean>"), std::string::npos);
  const std::string other = service_->HandleXml(Call("capture", Int("msg_id", 1)));
  ASSERT_FALSE(IsFault(other));
  EXPECT_NE(Member(other, "session"), s);
  // Still up.
  EXPECT_FALSE(IsFault(service_->HandleXml(Call("status", ""))));
}

TEST_F(ServiceTest, ServesHttpOnLoopbackAndShutsDown) {
  int port = 0;
  std::thread server([&]() {
    ServerOptions o;
    o.port = 0;
    o.max_request_bytes = 64 * 1024;
    ServeXmlRpc(service_.get(), o, [&](int p) { port = p; });
  });
  for (int i = 0; i < 500 && port == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GT(port, 0);
  auto post = [&](const std::string& body) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    EXPECT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    const std::string req = "POST /RPC2 HTTP/1.0\r\nContent-Type: text/xml\r\nContent-Length: " + std::to_string(body.size()) +
                            "\r\n\r\n" + body;
    size_t sent = 0;
    while (sent < req.size()) {
      const ssize_t n = send(fd, req.data() + sent, req.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) break;
      sent += static_cast<size_t>(n);
    }
    std::string reply;
    char buf[4096];
    for (ssize_t n; (n = recv(fd, buf, sizeof(buf), 0)) > 0;) reply.append(buf, static_cast<size_t>(n));
    close(fd);
    return reply;
  };
  const std::string methods = post("<?xml version=\"1.0\"?><methodCall><methodName>system.listMethods</methodName></methodCall>");
  for (const char* m : {"capture", "locate", "move_robot", "estimate", "status", "shutdown"})
    EXPECT_NE(methods.find(std::string("<string>") + m + "</string>"), std::string::npos) << methods;
  // A request above the cap is refused, and the server stays up.
  const std::string huge = post(Call("status", Str("padding", std::string(200 * 1024, 'x'))));
  EXPECT_EQ(huge.find("<name>captures</name>"), std::string::npos) << huge.substr(0, 300);
  EXPECT_NE(post(Call("status", "")).find("<name>captures</name>"), std::string::npos);
  EXPECT_NE(post(Call("shutdown", "")).find("<boolean>1</boolean>"), std::string::npos);
  server.join();
  EXPECT_TRUE(service_->shutdown_requested());
}

}  // namespace
}  // namespace dlppf
