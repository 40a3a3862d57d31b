// Masks and scene_gt_info.json for a BOP split that has scene_gt but lacks them (a recording turned
// into a dataset, a dataset shipped without them), as bop_toolkit's calc_gt_info.py and
// calc_gt_masks.py compute them.
#ifndef DLPPF_EVAL_GT_INFO_H_
#define DLPPF_EVAL_GT_INFO_H_

#include <cstddef>
#include <memory>
#include <string>

#include "src/core/camera.h"
#include "src/core/image.h"
#include "src/core/pose.h"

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

// A dataset's models (models/) as render scenes, each read on first use: the depth of one model alone at
// a pose, as bop_toolkit renders it (BopDepthRenderer: its pixel centres). For gt-info and vis.
class ModelDepthCache {
 public:
  explicit ModelDepthCache(const std::string& dataset_dir);
  ~ModelDepthCache();
  // Throws dlppf::Error naming `where` for an object models_info.json lacks.
  DepthImage Render(int obj_id, const Pose& T_cam_obj, const PinholeIntrinsics& K, const std::string& where) const;
  bool Has(int obj_id) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// For every scene and image of `split`: each GT instance's full model (models/, as calc_gt_info.py
// renders it) rendered alone on the 3x canvas at bop_toolkit's pixel centres (eval/scoring.h's
// BopDepthRenderer) and compared with the image's depth (any BOP depth format) by the bop19 visibility
// rule (datasets/visibility.h's ComputeGtInfo). Each scene's files are written atomically.
GtInfoReport WriteSplitGtInfo(const std::string& dataset_dir, const std::string& split,
                              const GtInfoOptions& options = {});

}  // namespace dlppf

#endif  // DLPPF_EVAL_GT_INFO_H_
