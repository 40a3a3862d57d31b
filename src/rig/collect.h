// `dlppf collect`: the paper's turntable protocol (Le et al., Section 4.2: objects x R steps x P
// repeats; a top view and eye-in-hand views at the working distances) run on any rig behind the
// Robot / Turntable / Camera interfaces (the simulator in process, a served simulator or a lab's
// adapter through the remote backend), written as a recording (recorded.h, dlppf-recording-1):
// images, the flange poses the controller reported, the encoder readings, timestamps and the object
// on the disc for every frame. `dlppf dataset from-recording` turns it into a calibrated BOP dataset.
#ifndef DLPPF_SRC_RIG_COLLECT_H_
#define DLPPF_SRC_RIG_COLLECT_H_

#include <cstddef>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "src/core/pose.h"
#include "src/rig/interfaces.h"
#include "src/rig/recorded.h"

namespace dlppf {

// The eye-in-hand camera's pose (T_base_cam) of the protocol's view at `distance_mm` (Le et al.,
// Section 4.2), camera x along the base's +x. Far views (distance > close_distance_mm) look at
// `axis_point` (the disc's axis at the target's top) from `far_view_tilt_deg` off the vertical,
// towards the robot; close ones look straight down at `top_point` (the target's highest point).
Pose ProtocolHandView(const Eigen::Vector3d& axis_point, const Eigen::Vector3d& top_point, double distance_mm,
                      double far_view_tilt_deg, double close_distance_mm);

struct CollectOptions {
  RecordingProtocol protocol;  // objects, steps, step_deg, repeats, distances_mm, top_view, view geometry
  // Where the views aim: the disc's frame (T_base_table: origin on the disc's centre, z up) and each
  // object's height above the disc (models_info's size in z), from the calibration (or the nominal
  // layout); and the hand-eye transform the flange poses are planned with.
  Pose T_base_table = Pose::Identity();
  std::map<int, double> object_height_mm;
  Pose T_flange_cam_hand = Pose::Identity();
  double depth_scale = 0.1;  // of the recording's depth PNGs (mm per unit)
  std::string Check() const;
};

// The rig collect drives. Nothing owned.
struct CollectRig {
  Robot* robot = nullptr;
  Turntable* turntable = nullptr;
  Camera* top = nullptr;   // needed when protocol.top_view
  Camera* hand = nullptr;  // needed when there are distances
  // Returns once object obj_id stands upright at the disc's centre: the simulator or a lab's adapter
  // places it, or the operator is asked (dlppf collect prompts).
  std::function<void(int obj_id)> place;
  std::string name = "rig";
};

struct CollectProgress {
  size_t done = 0, total = 0;  // frames
  int obj_id = 0;
};

struct CollectSummary {
  size_t frames = 0;          // in the recording
  size_t resumed_frames = 0;  // of them, kept from an interrupted run
  std::vector<int> objects_collected;  // in this run
  double seconds = 0.0;
};

// Runs the protocol and writes the recording into `dir`: per object, place it; per step, turn the
// disc to step x step_deg; per repeat, the top view (when asked) and the eye-in-hand view at every
// distance. captures.json is rewritten (atomically) after each object, with protocol.complete false
// until the last. With `resume`, a folder holding an interrupted recording of the same protocol keeps
// its finished objects and continues with the next: an object is the unit, because an object placed
// again is a new placement (its GT is calibrated from its own views). Without `resume` an existing
// recording is an error.
CollectSummary CollectRecording(const std::string& dir, const CollectOptions& options, const CollectRig& rig,
                                bool resume, const std::function<void(const CollectProgress&)>& progress = {});

}  // namespace dlppf

#endif  // DLPPF_SRC_RIG_COLLECT_H_
