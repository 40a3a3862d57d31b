#include "src/core/provenance.h"

#include <cstdio>
#include <ctime>

namespace dlppf {

std::string GitRevision() {
  std::string rev = "unknown";
  if (FILE* p = ::popen("git rev-parse --short=12 HEAD 2>/dev/null", "r")) {
    char b[64] = {0};
    if (std::fgets(b, sizeof(b), p)) {
      rev = b;
      while (!rev.empty() && (rev.back() == '\n' || rev.back() == '\r')) rev.pop_back();
    }
    ::pclose(p);
  }
  return rev.empty() ? "unknown" : rev;
}

std::string TodayUtc() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[16];
  std::strftime(b, sizeof(b), "%Y-%m-%d", &tm);
  return b;
}

}  // namespace dlppf
