// Contact sheets of BOP datasets: one row per split, one column per scene, the first image of each
// scene with the visible masks outlined, so a person can see what was generated.
#ifndef DLPPF_DATASETS_PREVIEW_H_
#define DLPPF_DATASETS_PREVIEW_H_

#include <string>
#include <vector>

namespace dlppf {

struct PreviewOptions {
  std::vector<std::string> splits;  // empty: every split folder of the dataset
  int thumb_width = 256;            // px; height follows the images' aspect ratio
  int im_id = -1;                   // image per scene; -1: the first one listed in scene_camera.json
  std::string Check() const;
};

// Writes the contact sheet as a PNG (atomically). Throws dlppf::Error if the dataset has no split or a
// listed image cannot be read.
void WriteDatasetPreview(const std::string& dataset_dir, const std::string& out_png, const PreviewOptions& options = {});

}  // namespace dlppf

#endif  // DLPPF_DATASETS_PREVIEW_H_
