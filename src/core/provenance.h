// Where a report came from: the git revision the binary was built from and today's date, for the stamps
// of generated tables and the provenance checks of sharded runs.
#ifndef DLPPF_SRC_CORE_PROVENANCE_H_
#define DLPPF_SRC_CORE_PROVENANCE_H_

#include <string>

namespace dlppf {

// The checkout's `git rev-parse --short=12 HEAD` at build time ("-dirty" with uncommitted changes,
// "unknown" when built outside a checkout): committing after the build does not change it.
std::string GitRevision();
// YYYY-MM-DD (UTC).
std::string TodayUtc();

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_PROVENANCE_H_
