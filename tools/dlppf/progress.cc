#include "tools/dlppf/progress.h"

#include <unistd.h>

#include <cstdio>

namespace dlppf {

ProgressBar::ProgressBar(std::string label, bool quiet)
    : label_(std::move(label)), enabled_(!quiet && isatty(fileno(stderr))), start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

void ProgressBar::Update(size_t done, size_t total) {
  if (!enabled_ || total == 0) return;
  const auto now = std::chrono::steady_clock::now();
  if (done < total && drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  drawn_ = true;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double frac = static_cast<double>(done) / total;
  const int eta = done > 0 ? static_cast<int>(elapsed * (1.0 - frac) / frac + 0.5) : 0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(frac * kWidth);
  std::string bar(filled, '#');
  bar += std::string(kWidth - filled, '.');
  std::fprintf(stderr, "\r%s [%s] %3d%% %zu/%zu  ETA %d:%02d ", label_.c_str(), bar.c_str(),
               static_cast<int>(frac * 100), done, total, eta / 60, eta % 60);
  std::fflush(stderr);
}

void ProgressBar::Finish() {
  if (enabled_ && drawn_) std::fprintf(stderr, "\n");
}

}  // namespace dlppf
