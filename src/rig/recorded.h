// The recorded backend: a lab's own captures played back through the Robot / Turntable / Camera
// interfaces, so real data flows through the same code as the simulator.
//
// A recording is a folder with `captures.json`:
//   {"format": "dlppf-recording-1",
//    "frames": [{"camera": "hand", "rgb": "hand/rgb/000000.png", "depth": "hand/depth/000000.png",
//                "depth_scale": 0.1, "width": 640, "height": 480, "cam_K": [9 numbers, row-major],
//                "T_base_flange": [16 numbers, row-major, mm] (optional),
//                "turntable_angle_deg": 30.0 (optional), "timestamp_s": 12.5,
//                "obj_id": 3, "step": 0, "repeat": 0, "distance_mm": 200 (optional: the protocol's)}, ...],
//    "protocol": {...} (optional: what `dlppf collect` ran, RecordingProtocol)}
// RGB and depth share an optical centre; depth is on the colour grid (same K) unless the frame gives
// "depth_cam_K", "depth_width" and "depth_height" (a decimated depth stream); depth is a 16-bit PNG (value * depth_scale = mm). Frames of
// each camera are played in file order.
#ifndef DLPPF_SRC_RIG_RECORDED_H_
#define DLPPF_SRC_RIG_RECORDED_H_

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "src/rig/interfaces.h"

namespace dlppf {

struct RecordedFrameInfo {
  std::string camera;
  std::string rgb;    // relative to the recording folder
  std::string depth;
  double depth_scale = 1.0;
  PinholeIntrinsics K;
  // Of the depth image where it is on a grid of its own (the D435's decimated 320x240 beside 640x480
  // colour, same optical centre): "depth_cam_K", "depth_width", "depth_height"; else K.
  std::optional<PinholeIntrinsics> K_depth;
  std::optional<Pose> T_base_flange;
  std::optional<double> turntable_angle_rad;
  double timestamp_s = 0.0;
  // Where the frame sits in the turntable protocol (`dlppf collect` writes them): the object on the
  // disc, the turntable step, the repeat and, for an eye-in-hand frame, the working distance.
  std::optional<int> obj_id, step, repeat;
  std::optional<double> distance_mm;
};

// The turntable protocol a recording was collected with (Le et al., Section 4.2: objects x steps x
// repeats, a top view and eye-in-hand views at the working distances), as `dlppf collect` ran it.
struct RecordingProtocol {
  std::vector<int> objects;
  int steps = 0;
  double step_deg = 0.0;
  int repeats = 0;
  std::vector<double> distances_mm;
  bool top_view = true;
  double far_view_tilt_deg = 35.0;
  double close_distance_mm = 400.0;
  std::string rig;             // the backend's name
  bool complete = false;       // false while the collection runs (or after it was interrupted)
  bool operator==(const RecordingProtocol& o) const;  // the same protocol (rig and complete aside)
};

class RecordedSession {
 public:
  // Reads and validates captures.json (every field; files are opened when frames are loaded).
  static std::shared_ptr<RecordedSession> Open(const std::string& dir);
  const std::string& dir() const { return dir_; }
  const std::vector<RecordedFrameInfo>& frames() const { return frames_; }
  const std::optional<RecordingProtocol>& protocol() const { return protocol_; }
  RgbdFrame LoadFrame(size_t index) const;

 private:
  std::string dir_;
  std::vector<RecordedFrameInfo> frames_;
  std::optional<RecordingProtocol> protocol_;
};

// Writes frames as a recording (images + captures.json), e.g. to hand a simulated session to the same
// tools, or as a template of the format. `infos[i]` describes `frames[i]`; its rgb/depth paths are set.
void WriteRecording(const std::string& dir, std::vector<RecordedFrameInfo> infos, const std::vector<RgbdFrame>& frames);
// The two halves of WriteRecording, for a recording written as it is collected: one frame's images
// (`<camera>/rgb/<index>.png`, `<camera>/depth/<index>.png`), which set info's paths and intrinsics;
// and captures.json (atomically) from the frames written so far.
void WriteRecordedFrameImages(const std::string& dir, int index, const RgbdFrame& frame, RecordedFrameInfo* info);
void WriteCapturesJson(const std::string& dir, const std::vector<RecordedFrameInfo>& infos,
                       const std::optional<RecordingProtocol>& protocol = std::nullopt);

// Plays back one camera's frames in order; Capture() throws dlppf::Error when they run out.
class RecordedCamera : public Camera {
 public:
  RecordedCamera(std::shared_ptr<const RecordedSession> session, std::string name);
  RgbdFrame Capture() override;
  std::string Name() const override { return name_; }
  size_t remaining() const { return indices_.size() - next_; }

 private:
  std::shared_ptr<const RecordedSession> session_;
  std::string name_;
  std::vector<size_t> indices_;
  size_t next_ = 0;
};

// The robot of a recording: each MoveTo advances to the next frame that has a recorded flange pose; its
// CurrentPose is the recorded pose (what the real controller reported), not the commanded one.
class RecordedRobot : public Robot {
 public:
  explicit RecordedRobot(std::shared_ptr<const RecordedSession> session);
  void MoveTo(const Pose& T_base_flange) override;
  Pose CurrentPose() const override { return current_; }
  const Pose& LastCommanded() const { return commanded_; }

 private:
  std::shared_ptr<const RecordedSession> session_;
  std::vector<size_t> indices_;
  size_t next_ = 0;
  Pose current_ = Pose::Identity();
  Pose commanded_ = Pose::Identity();
};

// The turntable of a recording: RotateTo advances to the next recorded angle.
class RecordedTurntable : public Turntable {
 public:
  explicit RecordedTurntable(std::shared_ptr<const RecordedSession> session);
  void RotateTo(double angle_rad) override;
  double Angle() const override { return angle_; }

 private:
  std::vector<double> angles_;
  size_t next_ = 0;
  double angle_ = 0.0;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_RIG_RECORDED_H_
