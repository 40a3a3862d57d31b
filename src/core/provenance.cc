#include "src/core/provenance.h"

#include <ctime>

#include "dlppf_revision.h"  // generated in the build tree by cmake/Revision.cmake

namespace dlppf {

std::string GitRevision() { return DLPPF_GIT_REVISION; }

std::string TodayUtc() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[16];
  std::strftime(b, sizeof(b), "%Y-%m-%d", &tm);
  return b;
}

}  // namespace dlppf
