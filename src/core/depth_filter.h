// Depth post-processing as a camera SDK applies it before the application sees a frame.
#ifndef DLPPF_SRC_CORE_DEPTH_FILTER_H_
#define DLPPF_SRC_CORE_DEPTH_FILTER_H_

#include "src/core/camera.h"
#include "src/core/image.h"

namespace dlppf {

// librealsense's decimation filter (rs2::decimation_filter; src/proc/decimation-filter.cpp, documented in
// doc/post-processing-filters.md: "for patches sized 2 and 3 the median depth value is selected; for larger
// kernels, 4-8 pixels, the mean depth is used ... the filter uses valid (non-zero) pixels only"). Each
// factor x factor patch becomes one pixel: for factors 2 and 3 the median of its valid pixels, the member
// one below the middle for an even count (2 valid: the nearer; 4: the second nearest), for 4-8 their mean
// (in float: librealsense truncates it to its 16-bit depth unit);
// 0 where the patch has none. The output is floor(w / factor) x floor(h / factor), padded with zeros to a
// multiple of 4 in each dimension as the SDK pads it. `factor` must be in [1, 8] (1: a copy).
DepthImage DecimateDepth(const DepthImage& depth, int factor);

// The intrinsics librealsense reports for the decimated frame: size as DecimateDepth makes it, and every
// parameter divided by the factor (fx / f, ppx / f). That drops the pixel-centre shift the exact rescaling
// has ((ppx + 0.5) / f - 0.5, PinholeIntrinsics::Scaled): a quarter pixel at factor 2, which real decimated
// frames carry and so do ours.
PinholeIntrinsics DecimatedIntrinsics(const PinholeIntrinsics& K, int factor);
// The exact intrinsics of a decimated frame from what librealsense reports for it: ppx and ppy moved
// by -(factor - 1) / (2 factor) px (a quarter pixel at factor 2), as PinholeIntrinsics::Scaled has them.
// For measurements that must not carry the SDK's shift: the GT calibration's clouds (placement), where
// the quarter pixel at 0.38 m moved the calibrated placement by 0.14 mm in height over 8 seeds.
PinholeIntrinsics UndoDecimationShift(const PinholeIntrinsics& reported, int factor);

// Depth registered to a colour camera at the same optical centre and orientation, as librealsense's
// rs2::align to colour makes it (src/proc/align.cpp, align_images with align_z_to_other): each valid depth
// pixel's corners (u -+ 0.5, v -+ 0.5) are projected into the colour image, rounded as the SDK rounds them
// (int(x + 0.5)), and the depth fills that rectangle, the nearer value winning where rectangles overlap;
// a rectangle that leaves the image is dropped. What BOP files and recordings hold (one K per image).
// Depth already on the colour grid (K_depth == K_color) is returned as it is.
DepthImage AlignDepthToColor(const DepthImage& depth, const PinholeIntrinsics& K_depth,
                             const PinholeIntrinsics& K_color);

// The decimated grid back from AlignDepthToColor's output: with co-located cameras and
// DecimatedIntrinsics(K_color, factor), depth pixel (u, v) maps to colour (factor u, factor v) and no other
// pixel's rectangle reaches it, so every factor-th pixel is one measurement, exactly. Its intrinsics are
// DecimatedIntrinsics(K_color, factor). For BOP files written from a decimated stream (depth_decimation).
DepthImage SubsampleAlignedDepth(const DepthImage& aligned, int factor);

// A mask on the colour grid (K_mask) read at the centre of each pixel of the depth grid (K_depth), through
// the optical centre both share (nearest colour pixel; 0 outside): the mask of each measured point. For
// DecimatedIntrinsics(K_mask, f) it reads colour pixel (f u, f v), as SubsampleAlignedDepth does.
MaskImage MaskOnDepthGrid(const MaskImage& mask, const PinholeIntrinsics& K_mask, const PinholeIntrinsics& K_depth);

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_DEPTH_FILTER_H_
