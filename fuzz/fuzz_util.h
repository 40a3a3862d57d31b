// Shared by the fuzz targets: the parsers under test read files, so each input is written to a
// per-process scratch file first (in $TMPDIR, /dev/shm preferred by tools/fuzz.sh).
//
// A parser may refuse an input only with dlppf::Error (the one clear error the CLI prints); any
// other exception escapes LLVMFuzzerTestOneInput and libFuzzer reports it as a crash, as it does
// for a sanitizer finding, a hang or an out-of-memory.
#ifndef DLPPF_FUZZ_FUZZ_UTIL_H_
#define DLPPF_FUZZ_FUZZ_UTIL_H_

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "src/core/error.h"

namespace dlppf {
namespace fuzz {

// A scratch directory for this process, made on first use.
inline const std::string& ScratchDir() {
  static const std::string dir = [] {
    const char* t = std::getenv("TMPDIR");
    std::string d = std::string(t && *t ? t : "/tmp") + "/dlppf_fuzz_" + std::to_string(getpid());
    std::string cmd = "mkdir -p '" + d + "'";
    if (std::system(cmd.c_str()) != 0) std::abort();
    return d;
  }();
  return dir;
}

// Writes the input to ScratchDir()/name and returns the path.
inline std::string WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  const std::string path = ScratchDir() + "/" + name;
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  f.close();
  if (!f) std::abort();
  return path;
}

// Runs fn(); a dlppf::Error is the expected refusal of a bad input and is swallowed.
template <typename Fn>
void Refusable(Fn&& fn) {
  try {
    fn();
  } catch (const Error&) {
  }
}

// Reads `path`; if the reader accepts it, writes what it read and reads that back, neither of which
// may fail (an Error there escapes: the reader accepted what its own writer cannot round-trip).
// Returns whether the input was accepted; `same` compares the two reads.
template <typename Read, typename Write, typename Same>
bool RoundTrip(const std::string& path, Read read, Write write, Same same) {
  decltype(read(path)) first;
  try {
    first = read(path);
  } catch (const Error&) {
    return false;
  }
  write(path + ".out", first);
  if (!same(first, read(path + ".out"))) __builtin_trap();
  return true;
}
template <typename Read, typename Write>
bool RoundTrip(const std::string& path, Read read, Write write) {
  return RoundTrip(path, read, write,
                   [](const auto& a, const auto& b) { return a.size() == b.size(); });
}

}  // namespace fuzz
}  // namespace dlppf

#endif  // DLPPF_FUZZ_FUZZ_UTIL_H_
