#include "src/server/xmlrpc_values.h"

#include <xmlrpc-c/base.h>
#include <xmlrpc-c/girerr.hpp>
#include <xmlrpc-c/xml.hpp>

#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "src/core/error.h"
#include "src/server/xml_guard.h"

namespace dlppf {
namespace xmlrpc {

void Fault(const std::string& message, xmlrpc_c::fault::code_t code) {
  throw xmlrpc_c::fault(message, code);
}

value Array(const double* v, int n) {
  std::vector<value> a;
  for (int i = 0; i < n; ++i) a.push_back(xmlrpc_c::value_double(v[i]));
  return xmlrpc_c::value_array(a);
}
value Vec3(const Eigen::Vector3d& v) { return Array(v.data(), 3); }
value Pose16(const Pose& T) {
  const std::array<double, 16> m = PoseToRowMajor(T);
  return Array(m.data(), 16);
}

Struct Params(const xmlrpc_c::paramList& params, const char* method) {
  if (params.size() == 0) return {};
  if (params.size() != 1) Fault(std::string(method) + ": expected one struct parameter", xmlrpc_c::fault::CODE_TYPE);
  if (params[0].type() != value::TYPE_STRUCT)
    Fault(std::string(method) + ": the parameter must be a struct", xmlrpc_c::fault::CODE_TYPE);
  return static_cast<Struct>(xmlrpc_c::value_struct(params[0]));
}

bool Has(const Struct& s, const std::string& k) { return s.count(k) > 0; }

double Number(const Struct& s, const std::string& k, const char* method) {
  const auto it = s.find(k);
  if (it == s.end()) Fault(std::string(method) + ": missing member '" + k + "'", xmlrpc_c::fault::CODE_TYPE);
  double v;
  if (it->second.type() == value::TYPE_INT) v = static_cast<int>(xmlrpc_c::value_int(it->second));
  else if (it->second.type() == value::TYPE_DOUBLE) v = static_cast<double>(xmlrpc_c::value_double(it->second));
  else Fault(std::string(method) + ": member '" + k + "' must be a number", xmlrpc_c::fault::CODE_TYPE);
  if (!std::isfinite(v)) Fault(std::string(method) + ": member '" + k + "' must be finite", xmlrpc_c::fault::CODE_TYPE);
  return v;
}

int Integer(const Struct& s, const std::string& k, const char* method) {
  const auto it = s.find(k);
  if (it == s.end()) Fault(std::string(method) + ": missing member '" + k + "'", xmlrpc_c::fault::CODE_TYPE);
  if (it->second.type() != value::TYPE_INT)
    Fault(std::string(method) + ": member '" + k + "' must be an int", xmlrpc_c::fault::CODE_TYPE);
  return static_cast<int>(xmlrpc_c::value_int(it->second));
}

std::string String(const Struct& s, const std::string& k, const char* method) {
  const auto it = s.find(k);
  if (it == s.end()) return "";
  if (it->second.type() != value::TYPE_STRING)
    Fault(std::string(method) + ": member '" + k + "' must be a string", xmlrpc_c::fault::CODE_TYPE);
  return static_cast<std::string>(xmlrpc_c::value_string(it->second));
}

Pose PoseMember(const Struct& s, const std::string& k, const char* method) {
  const auto it = s.find(k);
  if (it == s.end() || it->second.type() != value::TYPE_ARRAY)
    Fault(std::string(method) + ": member '" + k + "' must be an array of 16 numbers", xmlrpc_c::fault::CODE_TYPE);
  const std::vector<value> a = xmlrpc_c::value_array(it->second).vectorValueValue();
  if (a.size() != 16) Fault(std::string(method) + ": member '" + k + "' must have 16 numbers", xmlrpc_c::fault::CODE_TYPE);
  Eigen::Matrix4d M;
  for (int i = 0; i < 16; ++i) {
    double v;
    if (a[i].type() == value::TYPE_DOUBLE) v = xmlrpc_c::value_double(a[i]);
    else if (a[i].type() == value::TYPE_INT) v = static_cast<int>(xmlrpc_c::value_int(a[i]));
    else Fault(std::string(method) + ": member '" + k + "' must hold numbers", xmlrpc_c::fault::CODE_TYPE);
    if (!std::isfinite(v)) Fault(std::string(method) + ": member '" + k + "' must be finite", xmlrpc_c::fault::CODE_TYPE);
    M(i / 4, i % 4) = v;
  }
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if (!IsRotation(R, 1e-4) || M.row(3).cwiseAbs().sum() - 1.0 > 1e-9 || std::abs(M(3, 3) - 1.0) > 1e-9)
    Fault(std::string(method) + ": member '" + k + "' is not a rigid transform (rotation + translation, last row 0 0 0 1)",
          xmlrpc_c::fault::CODE_TYPE);
  return MakePose(ProjectToRotation(R), M.topRightCorner<3, 1>());
}

Method::Method(Fn fn, std::string signature, std::string help) : fn_(std::move(fn)) {
  _signature = std::move(signature);
  _help = std::move(help);
}

void Method::execute(const xmlrpc_c::paramList& params, value* result) {
  try {
    *result = fn_(params);
  } catch (const xmlrpc_c::fault&) {
    throw;
  } catch (const girerr::error& e) {
    Fault(e.what(), xmlrpc_c::fault::CODE_TYPE);
  } catch (const Error& e) {
    Fault(e.what(), xmlrpc_c::fault::CODE_REQUEST_REFUSED);
  } catch (const std::exception& e) {
    Fault(std::string("internal error: ") + e.what(), xmlrpc_c::fault::CODE_INTERNAL);
  }
}

std::string HandleGuardedCall(const xmlrpc_c::registry& registry, const std::string& request_xml) {
  std::string response;
  // Refused before any parser sees it: DOCTYPE / entity declarations and deep nesting (xml_guard.h).
  XmlGuardLimits limits;
  limits.max_element_depth = kMaxElementDepth;
  if (const std::string why = CheckXmlRpcRequest(request_xml, limits); !why.empty()) {
    xmlrpc_c::rpcOutcome outcome(xmlrpc_c::fault("request refused: " + why, xmlrpc_c::fault::CODE_PARSE));
    xmlrpc_c::xml::generateResponse(outcome, &response);
    return response;
  }
  try {
    registry.processCall(request_xml, &response);
  } catch (const std::exception& e) {
    // processCall reports malformed XML as a fault response; anything else becomes one here.
    xmlrpc_c::rpcOutcome outcome(xmlrpc_c::fault(std::string("request not processed: ") + e.what(), xmlrpc_c::fault::CODE_PARSE));
    response.clear();
    xmlrpc_c::xml::generateResponse(outcome, &response);
  }
  return response;
}

}  // namespace xmlrpc
}  // namespace dlppf
