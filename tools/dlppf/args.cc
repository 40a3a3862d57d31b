#include "tools/dlppf/args.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "datasets/objects/object_set.h"
#include "src/core/error.h"
#include "src/ppf/estimator.h"

namespace dlppf {

bool HelpRequested(const std::vector<std::string>& argv, const char* help, int* exit_code) {
  if (argv.empty()) {
    std::fputs(help, stderr);
    *exit_code = 2;
    return true;
  }
  for (const std::string& a : argv) {
    if (a == "--help" || a == "-h") {
      std::fputs(help, stdout);
      *exit_code = 0;
      return true;
    }
  }
  return false;
}

Args::Args(const std::vector<std::string>& argv, const std::set<std::string>& value_options,
           const std::set<std::string>& flag_options) {
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a.rfind("--", 0) != 0) ThrowError("", a, "unexpected argument (options start with --)");
    std::string name = a.substr(2), value;
    const size_t eq = name.find('=');
    bool has_inline = false;
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_inline = true;
    }
    if (flag_options.count(name)) {
      if (has_inline) ThrowError("", "--" + name, "takes no value");
      values_[name] = "";
    } else if (value_options.count(name)) {
      if (!has_inline) {
        if (i + 1 >= argv.size()) ThrowError("", "--" + name, "expects a value");
        value = argv[++i];
      }
      values_[name] = value;
    } else {
      ThrowError("", "--" + name, "unknown option (see --help)");
    }
  }
}

bool Args::Has(const std::string& name) const { return values_.count(name) > 0; }

std::string Args::String(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::string Args::RequiredString(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end() || it->second.empty()) ThrowError("", "--" + name, "is required");
  return it->second;
}

double Args::Double(const std::string& name, double fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (it->second.empty() || *end != '\0' || !std::isfinite(v)) {
    ThrowError("", "--" + name, "expected a finite number, got '" + it->second + "'");
  }
  return v;
}

std::vector<int> ObjectIdsFromList(const std::string& list, const ObjectSet& set, const std::string& option) {
  std::vector<int> ids;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) ids.push_back(set.Lookup(item).obj_id);
  if (ids.empty()) ThrowError("", option, "expected a comma-separated list of objects, e.g. duck,banana");
  return ids;
}

uint64_t Args::Seed(const std::string& name, uint64_t fallback) const {
  const double v = Double(name, static_cast<double>(fallback));
  if (v < 0 || v != std::floor(v) || v > 9e15) ThrowError("", "--" + name, "expected a non-negative integer");
  return static_cast<uint64_t>(v);
}

int Args::Int(const std::string& name, int fallback) const {
  const double v = Double(name, fallback);
  if (v != std::floor(v) || std::abs(v) > 1e9) ThrowError("", "--" + name, "expected an integer");
  return static_cast<int>(v);
}

bool Args::Shard(const std::string& name, int* k, int* n) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return false;
  const std::string& text = it->second;
  const std::string what = "expected K/N with integers 0 <= K < N, got '" + text + "'";
  const size_t slash = text.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == text.size()) ThrowError("", "--" + name, what);
  char* end = nullptr;
  const long kk = std::strtol(text.c_str(), &end, 10);
  if (end != text.c_str() + slash) ThrowError("", "--" + name, what);
  const long nn = std::strtol(text.c_str() + slash + 1, &end, 10);
  if (*end != '\0' || nn < 1 || nn > 100000 || kk < 0 || kk >= nn) ThrowError("", "--" + name, what);
  *k = static_cast<int>(kk);
  *n = static_cast<int>(nn);
  return true;
}

std::vector<int> Args::IntList(const std::string& name) const {
  std::vector<int> out;
  auto it = values_.find(name);
  if (it == values_.end()) return out;
  std::stringstream ss(it->second);
  for (std::string tok; std::getline(ss, tok, ',');) {
    char* end = nullptr;
    const long v = std::strtol(tok.c_str(), &end, 10);
    if (tok.empty() || *end != '\0') ThrowError("", "--" + name, "expected comma-separated integers, got '" + it->second + "'");
    out.push_back(static_cast<int>(v));
  }
  return out;
}

std::vector<double> Args::DoubleList(const std::string& name) const {
  std::vector<double> out;
  auto it = values_.find(name);
  if (it == values_.end()) return out;
  std::stringstream ss(it->second);
  for (std::string tok; std::getline(ss, tok, ',');) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (tok.empty() || *end != '\0' || !std::isfinite(v))
      ThrowError("", "--" + name, "expected comma-separated numbers, got '" + it->second + "'");
    out.push_back(v);
  }
  if (out.empty()) ThrowError("", "--" + name, "expected comma-separated numbers, got nothing");
  return out;
}

void CheckMethod(const std::string& method) {
  const std::vector<std::string> known = PoseEstimatorMethods();
  if (std::find(known.begin(), known.end(), method) != known.end()) return;
  std::string list;
  for (const std::string& m : known) list += (list.empty() ? "" : ", ") + m;
  ThrowError("", "--method", "unknown method '" + method + "', expected one of " + list);
}

}  // namespace dlppf
