#include "src/server/remote_rig.h"

#include <xmlrpc-c/base.h>
#include <xmlrpc-c/base.hpp>
#include <xmlrpc-c/client.hpp>
#include <xmlrpc-c/client_transport.hpp>
#include <xmlrpc-c/girerr.hpp>

#include <cmath>
#include <cstring>
#include <mutex>
#include <utility>

#include "src/core/error.h"
#include "src/server/rig_service.h"
#include "src/server/xmlrpc_values.h"

namespace dlppf {

namespace {

using xmlrpc::Struct;
using xmlrpc_c::value;

constexpr int kMaxSide = 16384;  // px: larger than any depth or colour camera's image

}  // namespace

std::string RemoteRigOptions::Check() const {
  if (url.rfind("http://", 0) != 0 && url.rfind("https://", 0) != 0)
    return "url must start with http:// or https:// (e.g. http://127.0.0.1:8766/RPC2), got '" + url + "'";
  if (!(timeout_s >= 0.1 && timeout_s <= 3600)) return "timeout_s must be in [0.1, 3600]";
  if (max_response_bytes < (size_t{1} << 20)) return "max_response_bytes must be at least 1 MiB";
  return "";
}

struct RemoteRig::Impl {
  RemoteRigOptions options;
  RemoteRigInfo info;
  std::unique_ptr<xmlrpc_c::clientXmlTransport_curl> transport;
  std::unique_ptr<xmlrpc_c::client_xml> client;
  std::unique_ptr<xmlrpc_c::carriageParm_curl0> parm;
  std::mutex mutex;  // one call on the wire at a time

  class RemoteRobot : public Robot {
   public:
    explicit RemoteRobot(Impl* rig) : rig_(rig) {}
    void MoveTo(const Pose& T_base_flange) override {
      const Struct r = rig_->Call("robot.move_to", Struct{{"T_base_flange", xmlrpc::Pose16(T_base_flange)}});
      current_ = rig_->PoseOf(r, "robot.move_to");
    }
    Pose CurrentPose() const override { return rig_->PoseOf(rig_->Call("robot.pose", Struct{}), "robot.pose"); }

   private:
    Impl* rig_;
    Pose current_ = Pose::Identity();
  };

  class RemoteTurntable : public Turntable {
   public:
    explicit RemoteTurntable(Impl* rig) : rig_(rig) {}
    void RotateTo(double angle_rad) override {
      Require(std::isfinite(angle_rad), rig_->options.url, "turntable.rotate_to", "the angle must be finite");
      rig_->AngleOf(rig_->Call("turntable.rotate_to", Struct{{"angle_rad", xmlrpc_c::value_double(angle_rad)}}),
                    "turntable.rotate_to");
    }
    double Angle() const override { return rig_->AngleOf(rig_->Call("turntable.angle", Struct{}), "turntable.angle"); }

   private:
    Impl* rig_;
  };

  class RemoteCamera : public Camera {
   public:
    RemoteCamera(Impl* rig, std::string name) : rig_(rig), name_(std::move(name)) {}
    RgbdFrame Capture() override {
      return rig_->FrameOf(rig_->Call("camera.capture", Struct{{"camera", xmlrpc_c::value_string(name_)}}), name_);
    }
    std::string Name() const override { return name_; }

   private:
    Impl* rig_;
    std::string name_;
  };

  std::unique_ptr<RemoteRobot> robot;
  std::unique_ptr<RemoteTurntable> turntable;
  std::map<std::string, std::unique_ptr<RemoteCamera>> cameras;

  [[noreturn]] void Fail(const std::string& method, const std::string& why) const {
    ThrowError(options.url, method, why);
  }

  // One call; the answer's value, or an Error naming the method (a fault, no answer, a timeout).
  value CallValue(const std::string& method, const Struct& params) {
    xmlrpc_c::paramList list;
    list.add(xmlrpc_c::value_struct(params));
    xmlrpc_c::rpcPtr rpc(method, list);
    std::lock_guard<std::mutex> l(mutex);
    try {
      rpc->call(client.get(), parm.get());
    } catch (const std::exception& e) {
      Fail(method, std::string("no answer from the rig: ") + e.what());
    }
    if (!rpc->isSuccessful()) Fail(method, "the rig refused: " + rpc->getFault().getDescription());
    return rpc->getResult();
  }

  Struct Call(const std::string& method, const Struct& params) {
    const value v = CallValue(method, params);
    if (v.type() != value::TYPE_STRUCT) Fail(method, "the answer is not a struct");
    return static_cast<Struct>(xmlrpc_c::value_struct(v));
  }

  // Runs `read` on an answer; the readers' faults (xmlrpc_values.h) become errors of this method.
  template <typename F>
  auto Read(const std::string& method, F read) const -> decltype(read()) {
    try {
      return read();
    } catch (const xmlrpc_c::fault& f) {
      Fail(method, "bad answer: " + f.getDescription());
    } catch (const girerr::error& e) {
      Fail(method, std::string("bad answer: ") + e.what());
    }
  }

  Pose PoseOf(const Struct& r, const std::string& method) const {
    return Read(method, [&]() { return xmlrpc::PoseMember(r, "T_base_flange", method.c_str()); });
  }

  double AngleOf(const Struct& r, const std::string& method) const {
    return Read(method, [&]() { return xmlrpc::Number(r, "angle_rad", method.c_str()); });
  }

  int Side(const Struct& r, const std::string& k, const std::string& method) const {
    const int v = Read(method, [&]() { return xmlrpc::Integer(r, k, method.c_str()); });
    if (v < 1 || v > kMaxSide) Fail(method, "member '" + k + "' must be in [1, " + std::to_string(kMaxSide) + "]");
    return v;
  }

  PinholeIntrinsics IntrinsicsOf(const Struct& r, const std::string& k, int w, int h, const std::string& method) const {
    const auto it = r.find(k);
    if (it == r.end() || it->second.type() != value::TYPE_ARRAY) Fail(method, "member '" + k + "' must be 9 numbers");
    const std::vector<value> a = xmlrpc_c::value_array(it->second).vectorValueValue();
    if (a.size() != 9) Fail(method, "member '" + k + "' must be 9 numbers");
    Eigen::Matrix3d K;
    for (int i = 0; i < 9; ++i) {
      const Struct one{{"v", a[i]}};
      K(i / 3, i % 3) = Read(method, [&]() { return xmlrpc::Number(one, "v", method.c_str()); });
    }
    if (K(0, 1) != 0 || K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1)
      Fail(method, "member '" + k + "' must be [fx 0 cx; 0 fy cy; 0 0 1]");
    const PinholeIntrinsics P = PinholeIntrinsics::FromK(K, w, h);
    if (const std::string e = P.Check(); !e.empty()) Fail(method, "member '" + k + "': " + e);
    return P;
  }

  std::vector<unsigned char> BytesOf(const Struct& r, const std::string& k, size_t expected,
                                     const std::string& method) const {
    const auto it = r.find(k);
    if (it == r.end() || it->second.type() != value::TYPE_BYTESTRING) Fail(method, "member '" + k + "' must be base64 bytes");
    std::vector<unsigned char> b = xmlrpc_c::value_bytestring(it->second).vectorUcharValue();
    if (b.size() != expected)
      Fail(method, "member '" + k + "' holds " + std::to_string(b.size()) + " bytes, expected " + std::to_string(expected));
    return b;
  }

  RgbdFrame FrameOf(const Struct& r, const std::string& camera) const {
    const std::string method = "camera.capture";
    RgbdFrame f;
    if (Read(method, [&]() { return xmlrpc::String(r, "camera", method.c_str()); }) != camera)
      Fail(method, "the answer is not camera '" + camera + "''s frame");
    f.timestamp_s = Read(method, [&]() { return xmlrpc::Number(r, "timestamp_s", method.c_str()); });
    const int w = Side(r, "width", method), h = Side(r, "height", method);
    f.K = IntrinsicsOf(r, "K", w, h, method);
    const std::vector<unsigned char> rgb = BytesOf(r, "rgb", static_cast<size_t>(w) * h * 3, method);
    f.rgb = RgbImage(w, h, 3);
    std::memcpy(f.rgb.data.data(), rgb.data(), rgb.size());
    const int dw = Side(r, "depth_width", method), dh = Side(r, "depth_height", method);
    f.K_depth = IntrinsicsOf(r, "depth_K", dw, dh, method);
    const double scale = Read(method, [&]() { return xmlrpc::Number(r, "depth_scale", method.c_str()); });
    if (!(scale > 0 && scale <= 100)) Fail(method, "member 'depth_scale' must be in (0, 100] mm per unit");
    const std::vector<unsigned char> db = BytesOf(r, "depth", static_cast<size_t>(dw) * dh * 2, method);
    std::vector<uint16_t> units(static_cast<size_t>(dw) * dh);
    for (size_t i = 0; i < units.size(); ++i) units[i] = static_cast<uint16_t>(db[2 * i] | (db[2 * i + 1] << 8));
    f.depth = DepthFromWire(units, dw, dh, scale);
    if (r.count("disparity")) {
      const int xw = Side(r, "disparity_width", method), xh = Side(r, "disparity_height", method);
      f.K_disparity = IntrinsicsOf(r, "disparity_K", xw, xh, method);
      f.baseline_mm = Read(method, [&]() { return xmlrpc::Number(r, "baseline_mm", method.c_str()); });
      if (!(f.baseline_mm > 0)) Fail(method, "member 'baseline_mm' must be positive");
      const std::vector<unsigned char> xb = BytesOf(r, "disparity", static_cast<size_t>(xw) * xh * 4, method);
      f.disparity = Image<float>(xw, xh);
      for (size_t i = 0; i < f.disparity.data.size(); ++i) {
        const uint32_t u = static_cast<uint32_t>(xb[4 * i]) | (static_cast<uint32_t>(xb[4 * i + 1]) << 8) |
                           (static_cast<uint32_t>(xb[4 * i + 2]) << 16) | (static_cast<uint32_t>(xb[4 * i + 3]) << 24);
        float d;
        std::memcpy(&d, &u, 4);
        if (!std::isfinite(d) || d < 0) Fail(method, "member 'disparity' holds a negative or non-finite value");
        f.disparity.data[i] = d;
      }
    }
    return f;
  }
};

RemoteRig::RemoteRig(RemoteRigOptions options) : impl_(std::make_unique<Impl>()) {
  if (const std::string e = options.Check(); !e.empty()) ThrowError(options.url, "remote rig", e);
  if (xmlrpc_limit_get(XMLRPC_XML_SIZE_LIMIT_ID) < options.max_response_bytes)
    xmlrpc_limit_set(XMLRPC_XML_SIZE_LIMIT_ID, options.max_response_bytes);
  impl_->options = std::move(options);
  xmlrpc_c::clientXmlTransport_curl::constrOpt opt;
  opt.timeout(static_cast<unsigned int>(std::ceil(impl_->options.timeout_s * 1000.0)));
  opt.user_agent("dlppf remote rig");
  impl_->transport = std::make_unique<xmlrpc_c::clientXmlTransport_curl>(opt);
  impl_->client = std::make_unique<xmlrpc_c::client_xml>(impl_->transport.get());
  impl_->parm = std::make_unique<xmlrpc_c::carriageParm_curl0>(impl_->options.url);
  if (!impl_->options.token.empty()) impl_->parm->setBasicAuth("dlppf", impl_->options.token);

  const Struct r = impl_->Call("rig.info", Struct{});
  RemoteRigInfo& info = impl_->info;
  const std::string m = "rig.info";
  info.format = impl_->Read(m, [&]() { return xmlrpc::String(r, "format", m.c_str()); });
  if (info.format != kRigProtocolFormat)
    impl_->Fail(m, "the rig speaks '" + info.format + "', expected '" + kRigProtocolFormat + "'");
  info.name = impl_->Read(m, [&]() { return xmlrpc::String(r, "name", m.c_str()); });
  info.placement = impl_->Read(m, [&]() { return xmlrpc::String(r, "placement", m.c_str()); });
  if (info.placement != "sim" && info.placement != "operator" && info.placement != "client")
    impl_->Fail(m, "member 'placement' must be sim, operator or client, got '" + info.placement + "'");
  const auto it = r.find("cameras");
  if (it == r.end() || it->second.type() != value::TYPE_ARRAY) impl_->Fail(m, "member 'cameras' must be an array of names");
  for (const value& v : xmlrpc_c::value_array(it->second).vectorValueValue()) {
    if (v.type() != value::TYPE_STRING) impl_->Fail(m, "member 'cameras' must hold strings");
    const std::string name = static_cast<std::string>(xmlrpc_c::value_string(v));
    if (name.empty() || impl_->cameras.count(name)) impl_->Fail(m, "member 'cameras' holds an empty or repeated name");
    info.cameras.push_back(name);
    impl_->cameras[name] = std::make_unique<Impl::RemoteCamera>(impl_.get(), name);
  }
  if (info.cameras.empty()) impl_->Fail(m, "the rig has no camera");
  impl_->robot = std::make_unique<Impl::RemoteRobot>(impl_.get());
  impl_->turntable = std::make_unique<Impl::RemoteTurntable>(impl_.get());
}

RemoteRig::~RemoteRig() = default;

const RemoteRigInfo& RemoteRig::info() const { return impl_->info; }
Robot& RemoteRig::robot() { return *impl_->robot; }
Turntable& RemoteRig::turntable() { return *impl_->turntable; }
bool RemoteRig::HasCamera(const std::string& name) const { return impl_->cameras.count(name) > 0; }

Camera& RemoteRig::camera(const std::string& name) {
  const auto it = impl_->cameras.find(name);
  if (it == impl_->cameras.end()) {
    std::string names;
    for (const std::string& n : impl_->info.cameras) names += (names.empty() ? "" : ", ") + n;
    ThrowError(impl_->options.url, "camera", "the rig has no camera '" + name + "'; it has " + names);
  }
  return *it->second;
}

void RemoteRig::Place(int obj_id) { impl_->Call("scene.place", Struct{{"obj_id", xmlrpc_c::value_int(obj_id)}}); }

void RemoteRig::Shutdown() { impl_->CallValue("shutdown", Struct{}); }

}  // namespace dlppf
