// Internal to dlppf_server: the XML-RPC value helpers both services (the vision server, service.h, and
// the rig protocol, rig_service.h) read their calls with, the method wrapper that turns exceptions into
// faults, and the guarded call handler. Every reader throws an xmlrpc_c::fault that names the method
// and the member, so a malformed call gets one clear fault and never reaches the rig.
#ifndef DLPPF_SRC_SERVER_XMLRPC_VALUES_H_
#define DLPPF_SRC_SERVER_XMLRPC_VALUES_H_

#include <xmlrpc-c/base.hpp>
#include <xmlrpc-c/registry.hpp>

#include <functional>
#include <map>
#include <string>

#include "src/core/pose.h"

namespace dlppf {
namespace xmlrpc {

using xmlrpc_c::value;
using Struct = std::map<std::string, value>;

// Nesting bounds: dlppf's deepest call (a pose array in a struct) nests 3 values and 11 elements.
constexpr int kMaxValueNesting = 16;
constexpr int kMaxElementDepth = 3 * kMaxValueNesting + 8;

[[noreturn]] void Fault(const std::string& message,
                        xmlrpc_c::fault::code_t code = xmlrpc_c::fault::CODE_UNSPECIFIED);

value Array(const double* v, int n);
value Vec3(const Eigen::Vector3d& v);
value Pose16(const Pose& T);  // row-major, mm

// The one struct parameter of a call (none: an empty struct).
Struct Params(const xmlrpc_c::paramList& params, const char* method);
bool Has(const Struct& s, const std::string& k);
// A finite number (int or double); missing, another type or not finite: a fault.
double Number(const Struct& s, const std::string& k, const char* method);
int Integer(const Struct& s, const std::string& k, const char* method);
// "" when missing.
std::string String(const Struct& s, const std::string& k, const char* method);
// 16 finite numbers, row-major, that make a rigid transform.
Pose PoseMember(const Struct& s, const std::string& k, const char* method);

// An XML-RPC method from a function: dlppf::Error becomes a REQUEST_REFUSED fault, xmlrpc-c's type
// errors a TYPE fault, anything else an INTERNAL one, so no exception leaves a call.
class Method : public xmlrpc_c::method {
 public:
  using Fn = std::function<value(const xmlrpc_c::paramList&)>;
  Method(Fn fn, std::string signature, std::string help);
  void execute(const xmlrpc_c::paramList& params, value* result) override;

 private:
  Fn fn_;
};

// One call through `registry`: the pre-scan (xml_guard.h) first, then xmlrpc-c's parser; the
// response's XML, a result or a fault, never an exception.
std::string HandleGuardedCall(const xmlrpc_c::registry& registry, const std::string& request_xml);

}  // namespace xmlrpc
}  // namespace dlppf

#endif  // DLPPF_SRC_SERVER_XMLRPC_VALUES_H_
