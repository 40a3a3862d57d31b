// A small command-line parser for dlppf's subcommands: --name VALUE and --flag options, with typed,
// validated getters that throw dlppf::Error("--name: expected ...") so every bad option value ends as
// one line on stderr and exit code 2.
#ifndef DLPPF_TOOLS_DLPPF_ARGS_H_
#define DLPPF_TOOLS_DLPPF_ARGS_H_

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace dlppf {

class ObjectSet;

// Prints `help` and returns true when the command should stop there: on stderr with *exit_code = 2 when
// there are no arguments, on stdout with *exit_code = 0 when --help or -h is among them.
bool HelpRequested(const std::vector<std::string>& argv, const char* help, int* exit_code);

class Args {
 public:
  // `value_options` take a value, `flag_options` do not; anything else is an error.
  Args(const std::vector<std::string>& argv, const std::set<std::string>& value_options,
       const std::set<std::string>& flag_options);

  bool Has(const std::string& name) const;
  bool Flag(const std::string& name) const { return Has(name); }
  std::string String(const std::string& name, const std::string& fallback) const;
  std::string RequiredString(const std::string& name) const;
  double Double(const std::string& name, double fallback) const;  // finite values only
  int Int(const std::string& name, int fallback) const;           // whole numbers within +-1e9
  // A seed (--seed): a non-negative integer that a double holds exactly (up to 9e15).
  uint64_t Seed(const std::string& name = "seed", uint64_t fallback = 1) const;
  std::vector<int> IntList(const std::string& name) const;        // "1,2,3"
  std::vector<double> DoubleList(const std::string& name) const;  // "0.2,0.85", finite; empty when absent
  // A shard "K/N" with integers 0 <= K < N; false (k, n untouched) when the option is absent.
  bool Shard(const std::string& name, int* k, int* n) const;

 private:
  std::map<std::string, std::string> values_;
};

// The ids of a comma-separated list of `set`'s object names or ids ("duck,banana"), as ObjectSet::Lookup
// reads them; an unknown name or an empty list is an error naming `option`.
std::vector<int> ObjectIdsFromList(const std::string& list, const ObjectSet& set, const std::string& option = "--objects");

// Throws dlppf::Error("--method: ...") unless `method` names a pose estimator (MakePoseEstimator).
void CheckMethod(const std::string& method);

}  // namespace dlppf

#endif  // DLPPF_TOOLS_DLPPF_ARGS_H_
