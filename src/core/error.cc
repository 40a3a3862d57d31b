#include "src/core/error.h"

namespace dlppf {

void ThrowError(const std::string& file, const std::string& field, const std::string& message) {
  std::string text;
  if (!file.empty()) text += file + ": ";
  if (!field.empty()) text += field + ": ";
  text += message;
  throw Error(text);
}

}  // namespace dlppf
