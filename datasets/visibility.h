// Visibility masks and GT info as bop_toolkit computes them (visibility.py, calc_gt_info.py, misc.py).
#ifndef DLPPF_DATASETS_VISIBILITY_H_
#define DLPPF_DATASETS_VISIBILITY_H_

#include <array>

#include "datasets/bop.h"
#include "src/core/camera.h"
#include "src/core/image.h"

namespace dlppf {

// Euclidean distance from the camera centre per pixel (misc.depth_im_to_dist_im_fast):
// dist = sqrt(((u - cx) Z / fx)^2 + ((v - cy) Z / fy)^2 + Z^2); 0 stays 0.
DepthImage DepthToDistance(const DepthImage& depth_mm, const PinholeIntrinsics& K);

enum class VisibilityMode { kBop18, kBop19 };

// visibility._estimate_visib_mask on distance images:
//  bop19: visib = (d_model > 0) & ((d_model - d_test <= delta) | (d_test == 0))
//  bop18: visib = (d_test > 0) & (d_model > 0) & (d_model - d_test <= delta)
MaskImage EstimateVisibMask(const DepthImage& dist_test, const DepthImage& dist_model, double delta_mm,
                            VisibilityMode mode = VisibilityMode::kBop19);

// [x, y, w, h] of the non-zero pixels with w = x_max - x_min, h = y_max - y_min (misc.calc_2d_bbox,
// no +1); [-1, -1, -1, -1] for an empty mask. `offset` is added to x and y (for the 3x canvas).
std::array<int, 4> MaskBbox(const MaskImage& mask, int offset_x = 0, int offset_y = 0);

// GT info of one instance (calc_gt_info.py). Inputs:
//  depth_test      measured depth (mm) of the image, W x H;
//  depth_model_big the instance rendered alone on the 3x canvas (3W x 3H, principal point + (W, H));
//  K               intrinsics of the image.
// Outputs px counts, visib_fract, bbox_obj (on the big canvas, shifted back by (W, H)) and bbox_visib;
// `mask` and `mask_visib` (W x H, 0/255) are filled if non-null. delta_mm: 15 (5 for ITODD and PBR).
GtInfo ComputeGtInfo(const DepthImage& depth_test, const DepthImage& depth_model_big,
                     const PinholeIntrinsics& K, double delta_mm, MaskImage* mask = nullptr,
                     MaskImage* mask_visib = nullptr);

// The intrinsics of the 3x canvas used by ComputeGtInfo: size (3W, 3H), principal point + (W, H).
PinholeIntrinsics BigCanvasIntrinsics(const PinholeIntrinsics& K);

}  // namespace dlppf

#endif  // DLPPF_DATASETS_VISIBILITY_H_
