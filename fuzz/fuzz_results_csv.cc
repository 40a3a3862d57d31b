// BOP pose results CSV (datasets/results.cc: scene_id,im_id,obj_id,score,R,t,time). Accepted rows
// must serialise and parse back to as many rows.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets/results.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dlppf;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<PoseEstimate> rows;
  try {
    rows = ParseBopResults(text, "results.csv");
  } catch (const Error&) {
    return 0;
  }
  if (ParseBopResults(SerializeBopResults(rows), "again.csv").size() != rows.size())
    __builtin_trap();
  return 0;
}
