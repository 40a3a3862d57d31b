// Masks and scene_gt_info.json for a BOP split that has scene_gt but lacks them (a recording turned
// into a dataset, a dataset shipped without them), as bop_toolkit's calc_gt_info.py and
// calc_gt_masks.py compute them.
#ifndef DLPPF_EVAL_GT_INFO_H_
#define DLPPF_EVAL_GT_INFO_H_

#include <cstddef>
#include <string>

namespace dlppf {

struct GtInfoOptions {
  double delta_mm = 15.0;   // calc_gt_info.py's visibility tolerance (5 for ITODD and the PBR splits)
  bool write_masks = true;  // mask/ and mask_visib/ beside scene_gt_info.json (calc_gt_masks.py)
  bool overwrite = false;   // replace an existing scene_gt_info.json (else it is an error)
  std::string Check() const;
};

struct GtInfoReport {
  size_t scenes = 0, images = 0, instances = 0;
  double mean_visib_fract = 0.0;
};

// For every scene and image of `split`: each GT instance's full model (models/, as calc_gt_info.py
// renders it) rendered alone on the 3x canvas at bop_toolkit's pixel centres (eval/scoring.h's
// BopDepthRenderer) and compared with the image's depth (any BOP depth format) by the bop19 visibility
// rule (datasets/visibility.h's ComputeGtInfo). Each scene's files are written atomically.
GtInfoReport WriteSplitGtInfo(const std::string& dataset_dir, const std::string& split,
                              const GtInfoOptions& options = {});

}  // namespace dlppf

#endif  // DLPPF_EVAL_GT_INFO_H_
