// BOP / COCO 2D detections JSON with RLE masks (datasets/results.cc). Every accepted mask is
// decoded as the pipeline does (RleToMask) and re-encoded to the same counts' area.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets/results.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dlppf;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<Detection2D> detections;
  try {
    detections = ParseDetections(text, "detections.json");
  } catch (const Error&) {
    return 0;
  }
  for (const Detection2D& d : detections) {
    if (!d.segmentation) continue;
    const MaskImage mask = RleToMask(*d.segmentation);
    if (RleArea(MaskToRle(mask)) != RleArea(*d.segmentation)) __builtin_trap();
  }
  if (ParseDetections(SerializeDetections(detections), "again.json").size() != detections.size())
    __builtin_trap();
  return 0;
}
