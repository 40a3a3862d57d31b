#include "datasets/json_util.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>

#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace json_util {

Json ParseString(const std::string& text, const std::string& name) {
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    // parse_error, and out_of_range for a number beyond double's range (e.g. 1E999; found by fuzzing).
    ThrowError(name, "", std::string("invalid JSON: ") + e.what());
  }
}

Json ParseFile(const std::string& path) { return ParseString(ReadFileToString(path), path); }

std::string FormatDouble(double v) {
  if (!std::isfinite(v)) throw Error("cannot write a non-finite number to JSON");
  if (v == 0.0) return std::signbit(v) ? "-0.0" : "0.0";
  // Shortest round-trip digits, then laid out as Python's float.__repr__ does: positional notation
  // for decimal exponents -4 <= e < 16, else d.ddde+XX.
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::scientific);
  std::string s(buf, res.ptr);
  const bool neg = s[0] == '-';
  if (neg) s.erase(0, 1);
  const size_t epos = s.find('e');
  std::string mant = s.substr(0, epos);
  const int exp = std::atoi(s.c_str() + epos + 1);
  std::string digits;
  for (char c : mant) if (c != '.') digits += c;
  std::string out;
  if (exp >= -4 && exp < 16) {
    if (exp < 0) {
      out = "0." + std::string(-exp - 1, '0') + digits;
    } else if (static_cast<int>(digits.size()) <= exp + 1) {
      out = digits + std::string(exp + 1 - digits.size(), '0') + ".0";
    } else {
      out = digits.substr(0, exp + 1) + "." + digits.substr(exp + 1);
    }
  } else {
    out = digits.substr(0, 1);
    if (digits.size() > 1) out += "." + digits.substr(1);
    char e[16];
    std::snprintf(e, sizeof(e), "e%c%02d", exp < 0 ? '-' : '+', std::abs(exp));
    out += e;
  }
  return neg ? "-" + out : out;
}

std::string DumpValue(const Json& j) {
  switch (j.type()) {
    case Json::value_t::object: {
      std::string s = "{";
      bool first = true;
      for (auto it = j.begin(); it != j.end(); ++it) {  // nlohmann objects iterate in key order
        if (!first) s += ", ";
        first = false;
        s += Json(it.key()).dump() + ": " + DumpValue(it.value());
      }
      return s + "}";
    }
    case Json::value_t::array: {
      std::string s = "[";
      for (size_t i = 0; i < j.size(); ++i) {
        if (i) s += ", ";
        s += DumpValue(j[i]);
      }
      return s + "]";
    }
    case Json::value_t::number_float:
      return FormatDouble(j.get<double>());
    case Json::value_t::string:
      return j.dump(-1, ' ', true);  // ensure_ascii, as json.dumps
    default:
      return j.dump();
  }
}

std::string DumpBop(const Json& j, bool numeric_keys) {
  std::string s;
  if (j.is_object()) {
    std::vector<std::string> keys;
    for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
    if (numeric_keys) {
      std::stable_sort(keys.begin(), keys.end(), [](const std::string& a, const std::string& b) {
        return std::atoll(a.c_str()) < std::atoll(b.c_str());
      });
    }
    s = "{\n";
    for (size_t i = 0; i < keys.size(); ++i) {
      s += "  " + Json(keys[i]).dump() + ": " + DumpValue(j.at(keys[i]));
      if (i + 1 != keys.size()) s += ",";
      s += "\n";
    }
    s += "}";
  } else if (j.is_array()) {
    s = "[\n";
    for (size_t i = 0; i < j.size(); ++i) {
      s += "  " + DumpValue(j[i]);
      if (i + 1 != j.size()) s += ",";
      s += "\n";
    }
    s += "]";
  } else {
    s = DumpValue(j);
  }
  return s;
}

const Json& Member(const Json& obj, const char* key, const std::string& file, const std::string& field) {
  if (!obj.is_object()) ThrowError(file, field, "expected a JSON object");
  auto it = obj.find(key);
  if (it == obj.end()) ThrowError(file, field.empty() ? key : field + "." + key, "missing field");
  return *it;
}

double Number(const Json& j, const std::string& file, const std::string& field) {
  if (!j.is_number()) ThrowError(file, field, "expected a number, got " + std::string(j.type_name()));
  const double v = j.get<double>();
  if (!std::isfinite(v)) ThrowError(file, field, "expected a finite number");
  return v;
}

int Int(const Json& j, const std::string& file, const std::string& field) {
  if (j.is_number_integer()) {
    const long long v = j.get<long long>();
    if (v < INT32_MIN || v > INT32_MAX) ThrowError(file, field, "integer out of range");
    return static_cast<int>(v);
  }
  // Python may write an integral float (e.g. 3.0) where an int is meant; accept it exactly.
  if (j.is_number_float()) {
    const double v = j.get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 2147483647.0) return static_cast<int>(v);
  }
  ThrowError(file, field, "expected an integer, got " + (j.is_number() ? j.dump() : std::string(j.type_name())));
}

std::vector<double> Numbers(const Json& j, size_t n, const std::string& file, const std::string& field) {
  if (!j.is_array()) ThrowError(file, field, "expected a list of " + std::to_string(n) + " numbers, got " + j.type_name());
  if (j.size() != n) {
    ThrowError(file, field, "expected " + std::to_string(n) + " numbers, got " + std::to_string(j.size()));
  }
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = Number(j[i], file, field + "[" + std::to_string(i) + "]");
  return v;
}

Eigen::Matrix3d Matrix3RowMajor(const Json& j, const std::string& file, const std::string& field) {
  const std::vector<double> v = Numbers(j, 9, file, field);
  Eigen::Matrix3d M;
  M << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  return M;
}

Eigen::Vector3d Vector3(const Json& j, const std::string& file, const std::string& field) {
  const std::vector<double> v = Numbers(j, 3, file, field);
  return {v[0], v[1], v[2]};
}

int IdKey(const std::string& key, const std::string& file) {
  if (key.empty() || key.size() > 9 || !std::all_of(key.begin(), key.end(), ::isdigit)) {
    ThrowError(file, "key \"" + key.substr(0, 32) + "\"", "expected a non-negative integer id");
  }
  return std::atoi(key.c_str());
}

double Finite(double v, const std::string& file, const std::string& field) {
  if (!std::isfinite(v)) ThrowError(file, field, "non-finite value cannot be written");
  return v;
}

Json ToJson(const Eigen::Matrix3d& M, const std::string& file, const std::string& field) {
  Json a = Json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.push_back(Finite(M(r, c), file, field));
  return a;
}

Json ToJson(const Eigen::Vector3d& v, const std::string& file, const std::string& field) {
  return Json::array({Finite(v[0], file, field), Finite(v[1], file, field), Finite(v[2], file, field)});
}

}  // namespace json_util
}  // namespace dlppf
