#include "src/server/rig_service.h"

#include <xmlrpc-c/base.h>
#include <xmlrpc-c/base.hpp>
#include <xmlrpc-c/registry.hpp>

#include <atomic>
#include <cmath>
#include <cstring>
#include <mutex>
#include <utility>

#include "src/core/error.h"
#include "src/server/xmlrpc_values.h"

namespace dlppf {

namespace {

using xmlrpc::Fault;
using xmlrpc::Integer;
using xmlrpc::Number;
using xmlrpc::Params;
using xmlrpc::Pose16;
using xmlrpc::PoseMember;
using xmlrpc::String;
using xmlrpc::Struct;
using xmlrpc_c::value;

value Intrinsics9(const PinholeIntrinsics& K) {
  const Eigen::Matrix3d M = K.K();
  double v[9];
  for (int i = 0; i < 9; ++i) v[i] = M(i / 3, i % 3);
  return xmlrpc::Array(v, 9);
}

value Bytes(std::vector<unsigned char> b) { return xmlrpc_c::value_bytestring(b); }

// Little-endian whatever the host is: the wire's byte order is fixed.
std::vector<unsigned char> Uint16Bytes(const std::vector<uint16_t>& v) {
  std::vector<unsigned char> b(v.size() * 2);
  for (size_t i = 0; i < v.size(); ++i) {
    b[2 * i] = static_cast<unsigned char>(v[i] & 0xff);
    b[2 * i + 1] = static_cast<unsigned char>(v[i] >> 8);
  }
  return b;
}

std::vector<unsigned char> Float32Bytes(const std::vector<float>& v) {
  std::vector<unsigned char> b(v.size() * 4);
  for (size_t i = 0; i < v.size(); ++i) {
    uint32_t u;
    std::memcpy(&u, &v[i], 4);
    for (int k = 0; k < 4; ++k) b[4 * i + k] = static_cast<unsigned char>((u >> (8 * k)) & 0xff);
  }
  return b;
}

Struct EncodeFrame(const std::string& camera, const RgbdFrame& f, double depth_scale) {
  const PinholeIntrinsics& Kd = DepthIntrinsics(f);
  Require(f.rgb.channels == 3 && f.rgb.width == f.K.width && f.rgb.height == f.K.height, "", "camera " + camera,
          "the camera's colour image is not width x height x 3");
  Require(f.depth.width == Kd.width && f.depth.height == Kd.height, "", "camera " + camera,
          "the camera's depth image does not match its intrinsics");
  Struct r{{"camera", xmlrpc_c::value_string(camera)},
           {"timestamp_s", xmlrpc_c::value_double(f.timestamp_s)},
           {"width", xmlrpc_c::value_int(f.K.width)},
           {"height", xmlrpc_c::value_int(f.K.height)},
           {"K", Intrinsics9(f.K)},
           {"rgb", Bytes(std::vector<unsigned char>(f.rgb.data.begin(), f.rgb.data.end()))},
           {"depth_width", xmlrpc_c::value_int(Kd.width)},
           {"depth_height", xmlrpc_c::value_int(Kd.height)},
           {"depth_K", Intrinsics9(Kd)},
           {"depth_scale", xmlrpc_c::value_double(depth_scale)},
           {"depth", Bytes(Uint16Bytes(DepthToWire(f.depth, depth_scale)))}};
  if (!f.disparity.empty()) {
    r["disparity_width"] = xmlrpc_c::value_int(f.disparity.width);
    r["disparity_height"] = xmlrpc_c::value_int(f.disparity.height);
    r["disparity_K"] = Intrinsics9(f.K_disparity);
    r["baseline_mm"] = xmlrpc_c::value_double(f.baseline_mm);
    r["disparity"] = Bytes(Float32Bytes(f.disparity.data));
  }
  return r;
}

}  // namespace

std::vector<uint16_t> DepthToWire(const DepthImage& depth, double depth_scale) {
  std::vector<uint16_t> out(depth.data.size(), 0);
  for (size_t i = 0; i < depth.data.size(); ++i) {
    const double z = depth.data[i];
    if (!(z > 0) || !std::isfinite(z)) continue;
    out[i] = static_cast<uint16_t>(std::min(65535.0, std::max(1.0, std::round(z / depth_scale))));
  }
  return out;
}

DepthImage DepthFromWire(const std::vector<uint16_t>& units, int width, int height, double depth_scale) {
  Require(units.size() == static_cast<size_t>(width) * height, "", "depth", "size does not match width x height");
  DepthImage d(width, height);
  for (size_t i = 0; i < units.size(); ++i) d.data[i] = static_cast<float>(units[i] * depth_scale);
  return d;
}

std::string RigEndpoints::Check() const {
  if (name.empty()) return "the rig needs a name";
  if (!robot) return "no robot";
  if (!turntable) return "no turntable";
  if (cameras.empty()) return "no camera";
  for (const auto& [n, c] : cameras)
    if (n.empty() || !c) return "a camera without a name or an object";
  if (place && placement != "sim" && placement != "operator")
    return "placement must be \"sim\" or \"operator\", got '" + placement + "'";
  return "";
}

std::string RigServiceOptions::Check() const {
  if (!(depth_scale >= 0.001 && depth_scale <= 10.0)) return "depth_scale must be in [0.001, 10] mm per unit";
  return "";
}

struct RigService::Impl {
  RigEndpoints rig;
  RigServiceOptions options;
  xmlrpc_c::registry registry;
  std::mutex rig_mutex;  // one physical rig: one call at a time uses it
  double commanded_angle_rad = 0.0;
  std::atomic<int> calls{0};
  std::function<void()> on_shutdown;

  value Info(const xmlrpc_c::paramList& params) {
    Params(params, "rig.info");
    std::vector<value> names;
    for (const auto& [n, c] : rig.cameras) names.push_back(xmlrpc_c::value_string(n));
    Struct r{{"format", xmlrpc_c::value_string(kRigProtocolFormat)},
             {"name", xmlrpc_c::value_string(rig.name)},
             {"cameras", xmlrpc_c::value_array(names)},
             {"placement", xmlrpc_c::value_string(rig.place ? rig.placement : "client")}};
    return Done(xmlrpc_c::value_struct(r));
  }

  value MoveTo(const xmlrpc_c::paramList& params) {
    const Struct p = Params(params, "robot.move_to");
    const Pose T = PoseMember(p, "T_base_flange", "robot.move_to");
    std::lock_guard<std::mutex> l(rig_mutex);
    rig.robot->MoveTo(T);
    return Done(xmlrpc_c::value_struct(Struct{{"T_base_flange", Pose16(rig.robot->CurrentPose())}}));
  }

  value RobotPose(const xmlrpc_c::paramList& params) {
    Params(params, "robot.pose");
    std::lock_guard<std::mutex> l(rig_mutex);
    return Done(xmlrpc_c::value_struct(Struct{{"T_base_flange", Pose16(rig.robot->CurrentPose())}}));
  }

  value RotateTo(const xmlrpc_c::paramList& params) {
    const Struct p = Params(params, "turntable.rotate_to");
    const double a = Number(p, "angle_rad", "turntable.rotate_to");
    if (std::abs(a) > 4 * M_PI)
      Fault("turntable.rotate_to: angle_rad must be within [-4 pi, 4 pi], got " + std::to_string(a),
            xmlrpc_c::fault::CODE_TYPE);
    std::lock_guard<std::mutex> l(rig_mutex);
    rig.turntable->RotateTo(a);
    commanded_angle_rad = a;
    return Done(xmlrpc_c::value_struct(Struct{{"angle_rad", xmlrpc_c::value_double(rig.turntable->Angle())}}));
  }

  value TableAngle(const xmlrpc_c::paramList& params) {
    Params(params, "turntable.angle");
    std::lock_guard<std::mutex> l(rig_mutex);
    return Done(xmlrpc_c::value_struct(Struct{{"angle_rad", xmlrpc_c::value_double(rig.turntable->Angle())}}));
  }

  value Capture(const xmlrpc_c::paramList& params) {
    const Struct p = Params(params, "camera.capture");
    const std::string name = String(p, "camera", "camera.capture");
    const auto it = rig.cameras.find(name);
    if (it == rig.cameras.end()) {
      std::string names;
      for (const auto& [n, c] : rig.cameras) names += (names.empty() ? "" : ", ") + n;
      Fault("camera.capture: no camera '" + name + "'; this rig has " + names, xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    }
    RgbdFrame f;
    {
      std::lock_guard<std::mutex> l(rig_mutex);
      f = it->second->Capture();
    }
    return Done(xmlrpc_c::value_struct(EncodeFrame(name, f, options.depth_scale)));
  }

  value Place(const xmlrpc_c::paramList& params) {
    const Struct p = Params(params, "scene.place");
    const int obj = Integer(p, "obj_id", "scene.place");
    if (!rig.place)
      Fault("scene.place: this rig has no one to place objects; place object " + std::to_string(obj) +
                " by hand (dlppf collect asks its operator)",
            xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    std::lock_guard<std::mutex> l(rig_mutex);
    rig.place(obj, commanded_angle_rad);
    return Done(xmlrpc_c::value_struct(Struct{{"placed", xmlrpc_c::value_boolean(true)}}));
  }

  value Shutdown(const xmlrpc_c::paramList& params) {
    Params(params, "shutdown");
    if (!options.allow_remote_shutdown)
      Fault("shutdown: remote shutdown is disabled on this server; stop it with SIGTERM",
            xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    if (on_shutdown) on_shutdown();
    return Done(xmlrpc_c::value_boolean(true));
  }

  value Done(value v) {
    ++calls;
    return v;
  }

  void Add(const std::string& name, value (Impl::*fn)(const xmlrpc_c::paramList&), const char* help) {
    registry.addMethod(name, xmlrpc_c::methodPtr(new xmlrpc::Method(
                                 [this, fn](const xmlrpc_c::paramList& p) { return (this->*fn)(p); }, "S:,S:S", help)));
  }
};

RigService::RigService(RigEndpoints endpoints, RigServiceOptions options) : impl_(std::make_unique<Impl>()) {
  if (const std::string e = endpoints.Check(); !e.empty()) ThrowError("", "rig endpoints", e);
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "rig service options", e);
  impl_->rig = std::move(endpoints);
  impl_->options = options;
  xmlrpc_limit_set(XMLRPC_NESTING_LIMIT_ID, xmlrpc::kMaxValueNesting);
  impl_->Add("rig.info", &Impl::Info, "the protocol's format, the rig's name, its cameras and who places objects");
  impl_->Add("robot.move_to", &Impl::MoveTo, "moves the flange to T_base_flange (16 numbers, row-major, mm); returns the reported pose");
  impl_->Add("robot.pose", &Impl::RobotPose, "the flange pose the controller reports");
  impl_->Add("turntable.rotate_to", &Impl::RotateTo, "turns the disc to angle_rad; returns the encoder reading");
  impl_->Add("turntable.angle", &Impl::TableAngle, "the encoder reading, rad");
  impl_->Add("camera.capture", &Impl::Capture, "one RGB-D frame of the named camera");
  impl_->Add("scene.place", &Impl::Place, "object obj_id is placed on the disc");
  impl_->Add("shutdown", &Impl::Shutdown, "stops the server after this call");
}

RigService::~RigService() = default;

std::string RigService::HandleXml(const std::string& request_xml) {
  return xmlrpc::HandleGuardedCall(impl_->registry, request_xml);
}
void RigService::Stop() {}
void RigService::set_shutdown_callback(std::function<void()> callback) { impl_->on_shutdown = std::move(callback); }
int RigService::calls() const { return impl_->calls; }

}  // namespace dlppf
