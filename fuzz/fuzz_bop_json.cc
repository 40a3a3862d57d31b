// The BOP JSON files (datasets/bop_json.cc): camera.json, scene_camera.json, scene_gt.json,
// scene_gt_info.json, models_info.json (with the symmetries bop_toolkit expands from it) and the
// two test target lists. The first input byte picks the file kind, the rest is the file. An
// accepted file must write and read back to as many entries.
#include <cstddef>
#include <cstdint>
#include <string>

#include "datasets/bop.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dlppf;
  using fuzz::RoundTrip;
  if (size < 1) return 0;
  const int kind = data[0] % 7;
  const std::string path = fuzz::WriteInput(data + 1, size - 1, "bop.json");
  switch (kind) {
    case 0:
      RoundTrip(path, ReadCameraInfo, WriteCameraInfo,
                [](const CameraInfo& a, const CameraInfo& b) {
                  return a.intrinsics.width == b.intrinsics.width &&
                         a.depth_scale.has_value() == b.depth_scale.has_value();
                });
      break;
    case 1:
      RoundTrip(path, ReadSceneCameras, WriteSceneCameras);
      break;
    case 2:
      RoundTrip(path, ReadSceneGt, WriteSceneGt);
      break;
    case 3:
      RoundTrip(path, ReadSceneGtInfo, WriteSceneGtInfo);
      break;
    case 4:
      if (RoundTrip(path, ReadModelsInfo, WriteModelsInfo)) {
        // What eval does with an accepted file: expand each object's symmetries (may refuse).
        fuzz::Refusable([&] {
          for (const auto& [id, m] : ReadModelsInfo(path)) GetSymmetryTransformations(m);
        });
      }
      break;
    case 5:
      RoundTrip(path, ReadTestTargets, WriteTestTargets);
      break;
    default:
      RoundTrip(path, ReadImageTargets, WriteImageTargets);
      break;
  }
  return 0;
}
