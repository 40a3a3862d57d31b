// Helpers shared by the test suites: fresh temporary directories, raw file writes and the path of
// the shared reference data.
#ifndef DLPPF_TESTS_CORE_TEST_UTIL_H_
#define DLPPF_TESTS_CORE_TEST_UTIL_H_

#include <gtest/gtest.h>
#include <stdlib.h>

#include <fstream>
#include <string>
#include <vector>

namespace dlppf {
namespace testing_util {

// A new, empty directory under GoogleTest's temporary directory (unique per call).
inline std::string MakeTempDir() {
  std::string base = ::testing::TempDir();
  if (base.empty() || base.back() != '/') base += '/';
  std::string pattern = base + "dlppf_test_XXXXXX";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const char* dir = mkdtemp(buf.data());
  EXPECT_NE(dir, nullptr) << "mkdtemp failed for " << pattern;
  return dir ? std::string(dir) : base;
}

// Writes `bytes` to `path` verbatim (no atomic rename: tests use it to plant broken files).
inline void WriteRaw(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << "cannot write " << path;
}

inline std::string SharedDir() { return DLPPF_SHARED_DIR; }
inline std::string LmoDir() { return SharedDir() + "/data/lmo"; }

}  // namespace testing_util
}  // namespace dlppf

#endif  // DLPPF_TESTS_CORE_TEST_UTIL_H_
