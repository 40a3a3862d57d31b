// Errors raised by dlppf's parsers, writers and option checks.
//
// Every error a user can cause (a missing file, a malformed PLY, a JSON field of the wrong type) is
// reported as one dlppf::Error whose message names the file, the field and what was expected, so the CLI
// can print it on one line and exit with code 2.
#ifndef DLPPF_SRC_CORE_ERROR_H_
#define DLPPF_SRC_CORE_ERROR_H_

#include <stdexcept>
#include <string>

namespace dlppf {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Formats "FILE: FIELD: MESSAGE" (parts left empty are skipped) and throws it as a dlppf::Error.
[[noreturn]] void ThrowError(const std::string& file, const std::string& field,
                             const std::string& message);

// Throws ThrowError(file, field, message) unless `condition` holds.
inline void Require(bool condition, const std::string& file, const std::string& field,
                    const std::string& message) {
  if (!condition) ThrowError(file, field, message);
}

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_ERROR_H_
