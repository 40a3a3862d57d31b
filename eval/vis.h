// Estimated poses drawn over a BOP split's images, as bop_toolkit's vis_est_poses.py shows them: each
// estimate's model rendered at its pose (the image's K and bop_toolkit's pixel centres), tinted and
// outlined in its own colour over the image, the GT's outline beside it, and a legend naming object,
// score and colour. For a person to see what an estimator did, not for scoring.
#ifndef DLPPF_EVAL_VIS_H_
#define DLPPF_EVAL_VIS_H_

#include <string>
#include <vector>

#include "datasets/results.h"

namespace dlppf {

struct VisOptions {
  int max_images = 50;   // images drawn: those with estimates, in (scene, image) order
  int top_n = 1;         // per object and image, the best-scored estimates drawn; 0: all
  bool draw_gt = true;   // the GT's outline (white), where scene_gt.json has the image
  std::string Check() const;
};

struct VisSummary {
  int images = 0;      // written
  int estimates = 0;   // drawn
  std::vector<std::string> files;
};

// Writes OUT_DIR/<split>_<scene:06d>_<im:06d>.png per drawn image (each atomically; OUT_DIR is made).
// Estimates of images the split lacks are an error naming them; objects not in models_info.json too.
VisSummary WriteEstimateVisualisations(const std::string& dataset_dir, const std::string& split,
                                       const std::vector<PoseEstimate>& results, const std::string& out_dir,
                                       const VisOptions& options = {});

}  // namespace dlppf

#endif  // DLPPF_EVAL_VIS_H_
