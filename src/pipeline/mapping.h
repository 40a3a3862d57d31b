// Step 4 of Le et al. (Section 3.3, eq. 2 and Fig. 5): the 2D bounding-box centre of a detection in the
// top-view image mapped to a 3D location A(X, Y, Zmin) in the top camera, from the stereo camera's
// disparity image.
#ifndef DLPPF_SRC_PIPELINE_MAPPING_H_
#define DLPPF_SRC_PIPELINE_MAPPING_H_

#include <Eigen/Core>
#include <string>

#include "src/core/camera.h"
#include "src/core/image.h"

namespace dlppf {

struct MappingOptions {
  // Fig. 5: the Z-depth sampling region is bounded by the box diameter d (the box's diagonal). It is the
  // disc of diameter region_scale * d around the box centre, on the disparity image.
  double region_scale = 1.0;
  // Zmin is this quantile of the region's valid depths: 0 is the paper's minimum; a small positive value
  // ignores that many stray stereo matches.
  double z_quantile = 0.0;
  std::string Check() const;
};

// The 2D query: the box centre and diameter in the pixels of the image the detector saw (the top
// camera's colour image, intrinsics K_image).
struct BoxQuery {
  double u = 0.0, v = 0.0;   // px
  double diameter_px = 0.0;  // the box's diagonal, px
};

struct TargetLocation {
  bool ok = false;
  std::string error;                  // why not, when !ok (e.g. no valid disparity in the region)
  Eigen::Vector3d A_cam = Eigen::Vector3d::Zero();  // (X, Y, Zmin) in the top camera, mm: the target's
                                                    // highest point along the box centre's ray
  Eigen::Vector3d B_cam = Eigen::Vector3d::Zero();  // eq. 2 at the box centre's own disparity (Fig. 5's B)
  bool has_B = false;                  // the centre pixel had a valid disparity
  double z_min_mm = 0.0;
  int region_pixels = 0, valid_pixels = 0;
};

// Eq. 2: P = (px t / d, py t / d, f t / d) with (px, py) relative to the principal point, t the
// baseline (mm) and f the focal length (px) of the disparity image; then Z is replaced by the minimum
// valid depth f t / d over the sampling region and X, Y follow the centre's ray at that depth. The box
// is mapped from the colour image (K_image) to the disparity image (K_disparity) through the normalised
// image plane, so the two may have different resolutions (the rc_visard: 1280x960 colour, 640x480
// disparity).
TargetLocation LocateTarget(const Image<float>& disparity, const PinholeIntrinsics& K_disparity, double baseline_mm,
                            const PinholeIntrinsics& K_image, const BoxQuery& query, const MappingOptions& options);

// The same from a depth image (mm, 0 = invalid) registered to a camera with intrinsics K_depth: for
// captures that come without the stereo camera's disparity (a lab's recording of the top view). Z is the
// minimum valid depth over the same region; B is the centre pixel's depth.
TargetLocation LocateTargetInDepth(const Image<float>& depth, const PinholeIntrinsics& K_depth, const PinholeIntrinsics& K_image,
                                   const BoxQuery& query, const MappingOptions& options);

}  // namespace dlppf

#endif  // DLPPF_SRC_PIPELINE_MAPPING_H_
