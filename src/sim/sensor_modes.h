// The sensors' modes by name (sensors.h models them): what configs and command lines say, without the
// models' headers.
#ifndef DLPPF_SRC_SIM_SENSOR_MODES_H_
#define DLPPF_SRC_SIM_SENSOR_MODES_H_

#include <string>

namespace dlppf {

// Intel RealSense D435 depth modes. The stereo imagers' 16:9 modes have the depth HFOV of 87 deg
// (848x480: f = 424 / tan(43.5 deg) = 447 px); the 4:3 modes crop the same pixels horizontally (same
// focal length per image height), so 640x480 has HFOV 71 deg. The D435 has no 320x240 depth mode: the
// paper's 320x240 (k320x240) is 640x480 measured (its noise) and decimated by 2 in librealsense.
enum class D435Mode { k848x480, k640x480, k424x240, k320x240 };
// "848x480", "640x480", "424x240", "320x240" (the paper's); false for any other name.
bool D435ModeFromName(const std::string& name, D435Mode* mode);
const char* D435ModeName(D435Mode mode);

// Roboception rc_visard 65 disparity modes: 640x480 ("High") or 320x240 ("Medium").
enum class RcVisardMode { k640x480, k320x240 };

}  // namespace dlppf

#endif  // DLPPF_SRC_SIM_SENSOR_MODES_H_
