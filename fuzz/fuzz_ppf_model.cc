// The PPF model file (src/ppf/ppf_model.cc: versioned binary, hash table of point pair features). A
// model that loads must save and load again to the same size.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "src/ppf/ppf.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dlppf;
  const std::string path = fuzz::WriteInput(data, size, "model.ppf");
  fuzz::RoundTrip(path, LoadPpfModel, SavePpfModel, [](const PpfModel& a, const PpfModel& b) {
    return a.entries.size() == b.entries.size();
  });
  return 0;
}
