// A terminal progress bar with ETA for long CLI commands (libraries report progress through callbacks;
// drawing is the CLI's job). Draws on stderr when it is a terminal, unless quiet.
#ifndef DLPPF_TOOLS_DLPPF_PROGRESS_H_
#define DLPPF_TOOLS_DLPPF_PROGRESS_H_

#include <chrono>
#include <cstddef>
#include <string>

namespace dlppf {

class ProgressBar {
 public:
  ProgressBar(std::string label, bool quiet);
  void Update(size_t done, size_t total);
  void Finish();

 private:
  std::string label_;
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  bool drawn_ = false;
};

}  // namespace dlppf

#endif  // DLPPF_TOOLS_DLPPF_PROGRESS_H_
