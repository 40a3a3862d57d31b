// The hardware ends of the rig (Le et al., Fig. 1 and Section 4.2): a robot arm with an eye-in-hand
// camera, a turntable, and a fixed top-view camera. The pipeline and the dataset protocol talk only to
// these interfaces; the simulated backends (sim_rig.h) and the recorded backend (recorded.h) implement
// them, and a lab with the hardware implements them on its drivers.
#ifndef DLPPF_SRC_RIG_INTERFACES_H_
#define DLPPF_SRC_RIG_INTERFACES_H_

#include <string>

#include "src/core/camera.h"
#include "src/core/image.h"
#include "src/core/pose.h"

namespace dlppf {

// One RGB-D capture. `rgb` and `depth` are registered: same size, same intrinsics K.
struct RgbdFrame {
  RgbImage rgb;
  DepthImage depth;              // mm, 0 = invalid
  PinholeIntrinsics K;
  // The stereo camera's native disparity image (px, 0 = invalid) and its intrinsics, where the camera
  // provides one (the rc_visard; eq. 2 of the paper); empty otherwise.
  Image<float> disparity;
  PinholeIntrinsics K_disparity;
  double baseline_mm = 0.0;
  double timestamp_s = 0.0;
};

class Robot {
 public:
  virtual ~Robot() = default;
  // Moves the flange to T_base_flange (Cartesian, mm/rad); blocks until the motion ends.
  virtual void MoveTo(const Pose& T_base_flange) = 0;
  // The flange pose the controller reports (T_base_flange).
  virtual Pose CurrentPose() const = 0;
};

class Turntable {
 public:
  virtual ~Turntable() = default;
  // Rotates to `angle_rad` (about the turntable axis, counter-clockwise seen from above).
  virtual void RotateTo(double angle_rad) = 0;
  // The encoder reading, rad.
  virtual double Angle() const = 0;
};

class Camera {
 public:
  virtual ~Camera() = default;
  virtual RgbdFrame Capture() = 0;
  virtual std::string Name() const = 0;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_RIG_INTERFACES_H_
