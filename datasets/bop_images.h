// Image files of a BOP scene: depth (16-bit PNG scaled by depth_scale, or 32-bit float OpenEXR), masks
// (8-bit PNG, 0/255) and colour images (PNG/JPEG). Writes are atomic; reads validate type and size.
#ifndef DLPPF_DATASETS_BOP_IMAGES_H_
#define DLPPF_DATASETS_BOP_IMAGES_H_

#include <string>

#include "src/core/image.h"

namespace dlppf {

// depth_mm = png_value * depth_scale (inout.load_depth); 0 = no measurement.
DepthImage ReadDepthPng(const std::string& path, double depth_scale);
// png_value = round(depth_mm / depth_scale) as uint16 (inout.save_depth); throws if a depth does not fit
// in 16 bits at this scale (a larger depth_scale is needed then) or is negative/NaN.
void WriteDepthPng(const std::string& path, const DepthImage& depth_mm, double depth_scale);

// Float depth in mm in an OpenEXR file (single FLOAT channel "Z"; "Y" or "R" accepted when reading).
DepthImage ReadDepthExr(const std::string& path);

// A depth image in any format BOP datasets and BlenderProc write, chosen by the extension: 16-bit PNG,
// TIFF (16-bit or 32-bit float, as ITODD's) or OpenEXR; depth_mm = value * depth_scale for all of them,
// as bop_toolkit's inout.load_depth followed by the scene camera's depth_scale. Non-finite or negative
// values read as 0 (no measurement).
DepthImage ReadDepth(const std::string& path, double depth_scale);
void WriteDepthExr(const std::string& path, const DepthImage& depth_mm);

// Masks: any non-zero pixel is foreground on reading; written as 0/255 (calc_gt_masks.py).
MaskImage ReadMask(const std::string& path);
void WriteMask(const std::string& path, const MaskImage& mask);

// Colour images as RGB (3 channels); grey files are expanded. The format follows the extension
// (.png, .jpg/.jpeg; JPEG quality 95).
RgbImage ReadRgb(const std::string& path);
void WriteRgb(const std::string& path, const RgbImage& rgb);

}  // namespace dlppf

#endif  // DLPPF_DATASETS_BOP_IMAGES_H_
