// Numbers as the reports print them.
#ifndef DLPPF_SRC_CORE_FORMAT_H_
#define DLPPF_SRC_CORE_FORMAT_H_

#include <cstdio>
#include <string>

namespace dlppf {

// `v` with `digits` digits after the point ("%.Nf", the C locale's point): 76.666 -> "76.67" for 2.
inline std::string FormatFixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_FORMAT_H_
