// The rig protocol (rig_service.h) and its client (remote_rig.h): a served simulated rig seen through
// the remote backend gives the frames, poses and encoder readings of the same rig in process; malformed
// calls get faults and leave the rig as it was; a server that answers wrongly, late or not at all gives
// the client one clear error.
#include <gtest/gtest.h>
#include <xmlrpc-c/base.hpp>
#include <xmlrpc-c/xml.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <thread>

#include "src/core/error.h"
#include "src/rig/sim_session.h"
#include "src/server/remote_rig.h"
#include "src/server/rig_service.h"

namespace dlppf {
namespace {

using Struct = std::map<std::string, xmlrpc_c::value>;

std::string Call(const std::string& method, const std::string& members) {
  return "<?xml version=\"1.0\"?><methodCall><methodName>" + method + "</methodName><params><param><value><struct>" +
         members + "</struct></value></param></params></methodCall>";
}
std::string Dbl(const std::string& k, const std::string& v) {
  return "<member><name>" + k + "</name><value><double>" + v + "</double></value></member>";
}
std::string Str(const std::string& k, const std::string& v) {
  return "<member><name>" + k + "</name><value><string>" + v + "</string></value></member>";
}
std::string Matrix(const std::string& k, const std::vector<double>& m) {
  std::string s = "<member><name>" + k + "</name><value><array><data>";
  for (double x : m) s += "<value><double>" + std::to_string(x) + "</double></value>";
  return s + "</data></array></value></member>";
}
bool IsFault(const std::string& r) { return r.find("<fault>") != std::string::npos; }

// Serves `service` on a free loopback port in a thread for the lifetime of the object.
class Served {
 public:
  explicit Served(XmlRpcService* service) : service_(service) {
    thread_ = std::thread([this]() {
      ServerOptions o;
      o.port = 0;
      o.log_name = "rig test";
      ServeXmlRpc(service_, o, [this](int p) { port_ = p; });
    });
    for (int i = 0; i < 500 && port_ == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // The service's shutdown method stops the transport (its callback, set by ServeXmlRpc).
  ~Served() {
    service_->HandleXml("<?xml version=\"1.0\"?><methodCall><methodName>shutdown</methodName></methodCall>");
    thread_.join();
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/RPC2"; }
  int port() const { return port_; }

 private:
  XmlRpcService* service_;
  std::atomic<int> port_{0};
  std::thread thread_;
};

class RigProtocolTest : public testing::Test {
 protected:
  void SetUp() override {
    ro_.seed = 7;
    served_rig_ = std::make_unique<SimulatedRig>(ro_);
    local_rig_ = std::make_unique<SimulatedRig>(ro_);
    RigEndpoints e;
    e.name = "sim";
    e.robot = &served_rig_->robot();
    e.turntable = &served_rig_->turntable();
    e.cameras = {{"top", &served_rig_->top_camera()}, {"hand", &served_rig_->hand_camera()}};
    SimulatedRig* rig = served_rig_.get();
    e.place = [rig](int obj, double angle_rad) { rig->SetTurntableScene(obj, 0, angle_rad * 180.0 / M_PI); };
    service_ = std::make_unique<RigService>(e, RigServiceOptions());
  }
  SimRigOptions ro_;
  std::unique_ptr<SimulatedRig> served_rig_, local_rig_;
  std::unique_ptr<RigService> service_;
};

// The flange above the disc, looking down from `height_mm` (a pose the pipeline's move would take).
Pose LookDown(const SimRigOptions& ro, double height_mm) {
  const Eigen::Vector3d centre = ro.layout.T_base_table.translation();
  const Pose T_base_cam = MakePose((Eigen::Matrix3d() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished(),
                                   centre + Eigen::Vector3d(0, 0, height_mm));
  return T_base_cam * ro.layout.T_flange_cam_hand.inverse();
}

TEST_F(RigProtocolTest, ServedSimulatedRigGivesTheInProcessRigsFrames) {
  Served served(service_.get());
  ASSERT_GT(served.port(), 0);
  RemoteRigOptions o;
  o.url = served.url();
  RemoteRig remote(o);
  EXPECT_EQ(remote.info().format, "dlppf-rig-1");
  EXPECT_EQ(remote.info().placement, "sim");
  EXPECT_EQ(remote.info().cameras, (std::vector<std::string>{"hand", "top"}));

  // The same calls on both rigs (same seed): the same noise draws, so the same answers.
  remote.Place(3);
  local_rig_->SetTurntableScene(3, 0, 0.0);
  remote.turntable().RotateTo(30.0 * M_PI / 180.0);
  local_rig_->turntable().RotateTo(30.0 * M_PI / 180.0);
  EXPECT_DOUBLE_EQ(remote.turntable().Angle(), local_rig_->turntable().Angle());
  const Pose target = LookDown(ro_, 300.0);
  remote.robot().MoveTo(target);
  local_rig_->robot().MoveTo(target);
  const Pose reported = remote.robot().CurrentPose(), local = local_rig_->robot().CurrentPose();
  EXPECT_LT((reported.matrix() - local.matrix()).cwiseAbs().maxCoeff(), 1e-6);

  for (const char* cam : {"hand", "top"}) {
    SCOPED_TRACE(cam);
    const RgbdFrame r = remote.camera(cam).Capture();
    const RgbdFrame l = std::string(cam) == "hand" ? local_rig_->hand_camera().Capture() : local_rig_->top_camera().Capture();
    EXPECT_EQ(r.rgb.data, l.rgb.data);
    EXPECT_LT((r.K.K() - l.K.K()).cwiseAbs().maxCoeff(), 1e-9) << r.K.K() - l.K.K();
    EXPECT_LT((DepthIntrinsics(r).K() - DepthIntrinsics(l).K()).cwiseAbs().maxCoeff(), 1e-9);
    ASSERT_EQ(r.depth.data.size(), l.depth.data.size());
    int valid = 0;
    double worst = 0;
    for (size_t i = 0; i < r.depth.data.size(); ++i) {
      EXPECT_EQ(r.depth.data[i] > 0, l.depth.data[i] > 0);
      if (l.depth.data[i] > 0) ++valid;
      worst = std::max(worst, std::abs(static_cast<double>(r.depth.data[i]) - l.depth.data[i]));
    }
    EXPECT_GT(valid, static_cast<int>(r.depth.data.size() / 2));
    EXPECT_LE(worst, 0.05 + 1e-3);  // half the wire's 0.1 mm unit
    EXPECT_EQ(r.disparity.empty(), l.disparity.empty());
    EXPECT_EQ(r.disparity.data, l.disparity.data);
    EXPECT_DOUBLE_EQ(r.baseline_mm, l.baseline_mm);
  }
  // The hand camera's depth is the D435's decimated 320x240 beside 640x480 colour.
  const RgbdFrame hand = remote.camera("hand").Capture();
  EXPECT_EQ(hand.K.width, 640);
  EXPECT_EQ(DepthIntrinsics(hand).width, 320);
  EXPECT_THROW(remote.camera("side"), Error);
}

TEST_F(RigProtocolTest, MalformedCallsGetFaultsAndLeaveTheRigAsItWas) {
  const Pose before = served_rig_->robot().CurrentPose();
  const double angle = served_rig_->turntable().Angle();
  std::vector<double> sheared = {1, 0.2, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const std::vector<std::pair<std::string, std::string>> bad = {
      {Call("robot.move_to", Matrix("T_base_flange", sheared)), "not a rigid transform"},
      {Call("robot.move_to", Matrix("T_base_flange", {1, 0, 0})), "16 numbers"},
      {Call("robot.move_to", ""), "must be an array of 16 numbers"},
      {Call("turntable.rotate_to", Str("angle_rad", "1.0")), "must be a number"},
      {Call("turntable.rotate_to", Dbl("angle_rad", "1e300")), "within"},
      {Call("camera.capture", Str("camera", "side")), "this rig has hand, top"},
      {Call("scene.place", Str("obj_id", "3")), "must be an int"},
      {Call("scene.place", "<member><name>obj_id</name><value><int>12</int></value></member>"), "1..9"},
      {"<?xml version=\"1.0\"?><!DOCTYPE x [<!ENTITY a \"b\">]><methodCall><methodName>robot.pose</methodName></methodCall>",
       "DOCTYPE declarations are refused"},
      {"<methodCall><methodName>robot.pose", "not valid XML"},
      {Call("no.such", ""), "no.such"},
  };
  for (const auto& [xml, why] : bad) {
    const std::string r = service_->HandleXml(xml);
    EXPECT_TRUE(IsFault(r)) << xml;
    EXPECT_NE(r.find(why), std::string::npos) << why << " not in " << r;
  }
  EXPECT_EQ(service_->calls(), 0);
  EXPECT_LT((served_rig_->robot().CurrentPose().matrix() - before.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(served_rig_->turntable().Angle(), angle);
  EXPECT_FALSE(IsFault(service_->HandleXml(Call("rig.info", ""))));
  EXPECT_EQ(service_->calls(), 1);
}

TEST_F(RigProtocolTest, ARigWithoutPlacementSaysWhoPlaces) {
  RigEndpoints e;
  e.robot = &served_rig_->robot();
  e.turntable = &served_rig_->turntable();
  e.cameras = {{"hand", &served_rig_->hand_camera()}};
  RigService service(e, RigServiceOptions());
  const std::string info = service.HandleXml(Call("rig.info", ""));
  EXPECT_NE(info.find("<string>client</string>"), std::string::npos) << info;
  const std::string r = service.HandleXml(Call("scene.place", "<member><name>obj_id</name><value><int>3</int></value></member>"));
  EXPECT_TRUE(IsFault(r));
  EXPECT_NE(r.find("by hand"), std::string::npos) << r;
  RigEndpoints none;
  EXPECT_THROW(RigService(none, RigServiceOptions()), Error);
  RigServiceOptions bad;
  bad.depth_scale = 0;
  EXPECT_THROW(RigService(e, bad), Error);
}

// A rig server that answers each method with what the test says (a lying or broken adapter).
class ScriptedRig : public XmlRpcService {
 public:
  std::map<std::string, std::function<xmlrpc_c::value()>> answers;
  double delay_s = 0;
  std::function<void()> stop;

  std::string HandleXml(const std::string& xml) override {
    const size_t a = xml.find("<methodName>") + 12, b = xml.find("</methodName>");
    const std::string method = xml.substr(a, b - a);
    if (method == "shutdown" && stop) stop();
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
    std::string out;
    const auto it = answers.find(method);
    xmlrpc_c::rpcOutcome outcome = it == answers.end()
                                       ? xmlrpc_c::rpcOutcome(xmlrpc_c::fault("scripted: no " + method))
                                       : xmlrpc_c::rpcOutcome(it->second());
    xmlrpc_c::xml::generateResponse(outcome, &out);
    return out;
  }
  void Stop() override {}
  void set_shutdown_callback(std::function<void()> callback) override { stop = std::move(callback); }
};

xmlrpc_c::value Info(const std::string& format) {
  return xmlrpc_c::value_struct(Struct{{"format", xmlrpc_c::value_string(format)},
                                       {"name", xmlrpc_c::value_string("scripted")},
                                       {"cameras", xmlrpc_c::value_array(std::vector<xmlrpc_c::value>{xmlrpc_c::value_string("hand")})},
                                       {"placement", xmlrpc_c::value_string("operator")}});
}

xmlrpc_c::value Nine(const std::vector<double>& v) {
  std::vector<xmlrpc_c::value> a;
  for (double x : v) a.push_back(xmlrpc_c::value_double(x));
  return xmlrpc_c::value_array(a);
}

// A 4x2 frame, depth on the colour grid, with `rgb_bytes` colour bytes.
xmlrpc_c::value Frame(size_t rgb_bytes, double depth_scale = 1.0) {
  const std::vector<double> K = {2, 0, 1.5, 0, 2, 0.5, 0, 0, 1};
  std::vector<unsigned char> depth(4 * 2 * 2, 0);
  depth[0] = 0xe8;  // 1000 units, little-endian
  depth[1] = 0x03;
  return xmlrpc_c::value_struct(Struct{{"camera", xmlrpc_c::value_string("hand")},
                                       {"timestamp_s", xmlrpc_c::value_double(1.5)},
                                       {"width", xmlrpc_c::value_int(4)},
                                       {"height", xmlrpc_c::value_int(2)},
                                       {"K", Nine(K)},
                                       {"rgb", xmlrpc_c::value_bytestring(std::vector<unsigned char>(rgb_bytes, 7))},
                                       {"depth_width", xmlrpc_c::value_int(4)},
                                       {"depth_height", xmlrpc_c::value_int(2)},
                                       {"depth_K", Nine(K)},
                                       {"depth_scale", xmlrpc_c::value_double(depth_scale)},
                                       {"depth", xmlrpc_c::value_bytestring(depth)}});
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(RemoteRigTest, AnswersAreCheckedBeforeUse) {
  ScriptedRig scripted;
  scripted.answers["rig.info"] = []() { return Info("dlppf-rig-1"); };
  scripted.answers["shutdown"] = []() { return xmlrpc_c::value_boolean(true); };
  Served served(&scripted);
  ASSERT_GT(served.port(), 0);
  RemoteRigOptions o;
  o.url = served.url();
  o.timeout_s = 1.0;
  RemoteRig rig(o);
  EXPECT_EQ(rig.info().placement, "operator");

  scripted.answers["camera.capture"] = []() { return Frame(4 * 2 * 3); };
  const RgbdFrame f = rig.camera("hand").Capture();
  EXPECT_EQ(f.rgb.width, 4);
  EXPECT_FLOAT_EQ(f.depth.data[0], 1000.0f);
  EXPECT_EQ(f.depth.data[1], 0.0f);
  EXPECT_DOUBLE_EQ(f.timestamp_s, 1.5);

  scripted.answers["camera.capture"] = []() { return Frame(4 * 2 * 3 - 1); };
  EXPECT_NE(ErrorOf([&]() { rig.camera("hand").Capture(); }).find("'rgb' holds 23 bytes, expected 24"), std::string::npos);
  scripted.answers["camera.capture"] = []() { return Frame(24, -1.0); };
  EXPECT_NE(ErrorOf([&]() { rig.camera("hand").Capture(); }).find("depth_scale"), std::string::npos);
  scripted.answers["robot.pose"] = []() {
    return xmlrpc_c::value_struct(Struct{{"T_base_flange", Nine({1, 0.3, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1})}});
  };
  EXPECT_NE(ErrorOf([&]() { rig.robot().CurrentPose(); }).find("not a rigid transform"), std::string::npos);
  scripted.answers["turntable.angle"] = []() { return xmlrpc_c::value_string("north"); };
  EXPECT_NE(ErrorOf([&]() { rig.turntable().Angle(); }).find("not a struct"), std::string::npos);
  // A fault from the rig names the method and carries the rig's message.
  const std::string fault = ErrorOf([&]() { rig.turntable().RotateTo(0.5); });
  EXPECT_NE(fault.find("turntable.rotate_to"), std::string::npos) << fault;
  EXPECT_NE(fault.find("scripted: no turntable.rotate_to"), std::string::npos) << fault;
  // A rig that does not answer within the timeout (1 s; curl ends it within a second more).
  scripted.answers["robot.pose"] = []() {
    return xmlrpc_c::value_struct(Struct{{"T_base_flange", Nine({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1})}});
  };
  scripted.delay_s = 4.0;
  const auto t0 = std::chrono::steady_clock::now();
  const std::string late = ErrorOf([&]() { rig.robot().CurrentPose(); });
  EXPECT_NE(late.find("no answer"), std::string::npos) << late;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 3.5) << late;
  scripted.delay_s = 0;
}

TEST(RemoteRigTest, ARigOfAnotherProtocolOrNoneIsRefused) {
  ScriptedRig scripted;
  scripted.answers["rig.info"] = []() { return Info("dlppf-rig-0"); };
  scripted.answers["shutdown"] = []() { return xmlrpc_c::value_boolean(true); };
  {
    Served served(&scripted);
    RemoteRigOptions o;
    o.url = served.url();
    EXPECT_NE(ErrorOf([&]() { RemoteRig rig(o); }).find("speaks 'dlppf-rig-0'"), std::string::npos);
  }
  RemoteRigOptions o;
  o.url = "http://127.0.0.1:1/RPC2";  // nothing listens on port 1
  EXPECT_NE(ErrorOf([&]() { RemoteRig rig(o); }).find("no answer"), std::string::npos);
  o.url = "ftp://x";
  EXPECT_NE(ErrorOf([&]() { RemoteRig rig(o); }).find("http://"), std::string::npos);
}

TEST(RigWireTest, DepthRoundsToTheUnitAndClampsToTheRange) {
  DepthImage d(4, 1);
  d.data = {0.0f, 1000.04f, 7000.0f, std::nanf("")};
  const std::vector<uint16_t> w = DepthToWire(d, 0.1);
  EXPECT_EQ(w, (std::vector<uint16_t>{0, 10000, 65535, 0}));
  const DepthImage back = DepthFromWire(w, 4, 1, 0.1);
  EXPECT_NEAR(back.data[1], 1000.0, 1e-3);
  EXPECT_THROW(DepthFromWire(w, 3, 1, 0.1), Error);
}

}  // namespace
}  // namespace dlppf
