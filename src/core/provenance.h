// Where a report came from: the git revision of the working directory's checkout and today's date,
// for the stamps of generated tables.
#ifndef DLPPF_SRC_CORE_PROVENANCE_H_
#define DLPPF_SRC_CORE_PROVENANCE_H_

#include <string>

namespace dlppf {

// `git rev-parse --short=12 HEAD` in the current directory, or "unknown" outside a checkout.
std::string GitRevision();
// YYYY-MM-DD (UTC).
std::string TodayUtc();

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_PROVENANCE_H_
