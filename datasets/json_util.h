// JSON helpers shared by the BOP readers and writers (internal to datasets/; nlohmann-json stays out of
// the public headers).
//
// Writers reproduce bop_toolkit's inout.save_json byte for byte: a top-level dict is written one key per
// line ("{\n  \"k\": v,\n ...\n}") with keys sorted (numerically for image/object ids), a top-level list
// one element per line, and every value as Python's json.dumps(v, sort_keys=True) would (", " and ": "
// separators, floats in Python's repr, integers without a decimal point).
#ifndef DLPPF_DATASETS_JSON_UTIL_H_
#define DLPPF_DATASETS_JSON_UTIL_H_

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace dlppf {
namespace json_util {

using Json = nlohmann::json;

// Parses a JSON file; a missing file or a syntax error becomes dlppf::Error naming the file and offset.
Json ParseFile(const std::string& path);
Json ParseString(const std::string& text, const std::string& name);

// Python-compatible formatting (see file comment).
std::string FormatDouble(double v);
std::string DumpValue(const Json& j);  // json.dumps(j, sort_keys=True)
// save_json: `numeric_keys` sorts a top-level dict's keys as integers (bop_toolkit uses int keys).
std::string DumpBop(const Json& j, bool numeric_keys = true);

// Typed field access with errors "FILE: FIELD: expected ...". `field` is the full path for the message.
const Json& Member(const Json& obj, const char* key, const std::string& file, const std::string& field);
double Number(const Json& j, const std::string& file, const std::string& field);
int Int(const Json& j, const std::string& file, const std::string& field);
std::vector<double> Numbers(const Json& j, size_t n, const std::string& file, const std::string& field);
Eigen::Matrix3d Matrix3RowMajor(const Json& j, const std::string& file, const std::string& field);
Eigen::Vector3d Vector3(const Json& j, const std::string& file, const std::string& field);
// A top-level key that must be a non-negative integer written as a string ("0", "12").
int IdKey(const std::string& key, const std::string& file);

// Row-major list of a 3x3 matrix / list of a vector (non-finite values are rejected).
Json ToJson(const Eigen::Matrix3d& M, const std::string& file, const std::string& field);
Json ToJson(const Eigen::Vector3d& v, const std::string& file, const std::string& field);
double Finite(double v, const std::string& file, const std::string& field);

}  // namespace json_util
}  // namespace dlppf

#endif  // DLPPF_DATASETS_JSON_UTIL_H_
