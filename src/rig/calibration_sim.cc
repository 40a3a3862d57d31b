#include "src/rig/calibration_sim.h"

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include "calibration/io.h"
#include "datasets/bop_images.h"
#include "src/core/error.h"
#include "src/core/pose_json.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"
#include "src/core/seed.h"
#include "src/rig/protocol_rig.h"
#include "src/rig/recording_dataset.h"
#include "src/rig/sim_session.h"

namespace dlppf {
namespace fs = std::filesystem;
using Json = nlohmann::json;

std::string CalibrationSimOptions::Check() const {
  std::string p = layout.Check();
  if (p.empty()) p = noise.Check();
  if (p.empty()) p = board.Check();
  if (!p.empty()) return p;
  if (pivot_poses < 3 || turntable_steps < 3 || hand_eye_views < 3 || top_camera_views < 3 || placement_views < 1)
    return "need at least 3 pivot poses, turntable steps, hand-eye and top-camera views, and 1 placement view";
  if (!(touch_sigma_mm >= 0) || !(image_noise_sigma >= 0) || !(placement_sigma_mm >= 0) || !(placement_sigma_deg >= 0))
    return "noise levels must be >= 0";
  if (marks_table.empty()) return "no turntable marks";
  if (placement_object < 1 || placement_object > 9) return "placement_object must be a catalogue id (1-9)";
  return "";
}

std::vector<uint8_t> RenderBoardView(const std::vector<uint8_t>& board, int bw, int bh, const Eigen::Matrix<double, 2, 3>& A,
                                     const PinholeIntrinsics& K, const Pose& T_cam_board, double brightness, double noise_sigma,
                                     uint64_t seed) {
  std::vector<uint8_t> out(static_cast<size_t>(K.width) * K.height);
  const Eigen::Matrix3d R = T_cam_board.linear();
  const Eigen::Vector3d t = T_cam_board.translation(), n = R.col(2);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, noise_sigma);
  auto sample = [&](double x, double y) {  // bilinear, board image pixels
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    auto at = [&](int u, int v) { return static_cast<double>(board[std::clamp(v, 0, bh - 1) * bw + std::clamp(u, 0, bw - 1)]); };
    return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) + fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
  };
  constexpr int kSub = 3;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      double sum = 0;
      for (int sy = 0; sy < kSub; ++sy)
        for (int sx = 0; sx < kSub; ++sx) {
          const Eigen::Vector3d d((u + (sx + 0.5) / kSub - 0.5 - K.cx) / K.fx, (v + (sy + 0.5) / kSub - 0.5 - K.cy) / K.fy, 1.0);
          const double den = n.dot(d);
          double value = 60.0;  // nothing: dark
          if (std::abs(den) > 1e-9) {
            const double s = n.dot(t) / den;
            if (s > 0) {
              const Eigen::Vector3d X = R.transpose() * (s * d - t);
              const Eigen::Vector2d p = A * Eigen::Vector3d(X.x(), X.y(), 1.0);
              if (p.x() >= 0 && p.y() >= 0 && p.x() < bw - 1 && p.y() < bh - 1) {
                value = sample(p.x(), p.y());
              } else {  // the surface around the board: a coarse grey checker
                value = 110.0 + 25.0 * ((static_cast<int>(std::floor(X.x() / 40.0)) + static_cast<int>(std::floor(X.y() / 40.0))) & 1);
              }
            }
          }
          sum += value;
        }
      const double value = brightness * sum / (kSub * kSub) + (noise_sigma > 0 ? g(rng) : 0.0);
      out[static_cast<size_t>(v) * K.width + u] = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
    }
  return out;
}

namespace {

Eigen::Matrix3d RandomTilt(std::mt19937_64* rng, double max_deg) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(g(*rng), g(*rng), g(*rng)).normalized();
  return Eigen::AngleAxisd(max_deg * M_PI / 180.0 * u(*rng), axis).toRotationMatrix();
}

// The robot's repeatability error (SimRobot's model): true = commanded * noise.
Pose RobotNoise(std::mt19937_64* rng, const SimNoiseOptions& n) {
  std::normal_distribution<double> g(0.0, 1.0);
  const double rs = n.robot_rotation_sigma_deg * M_PI / 180.0, ts = n.robot_translation_sigma_mm;
  return MakePose(AxisAngleToRotation(Eigen::Vector3d(rs * g(*rng), rs * g(*rng), rs * g(*rng))),
                  Eigen::Vector3d(ts * g(*rng), ts * g(*rng), ts * g(*rng)));
}

const Eigen::Matrix3d kToolDown = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();

void WriteGray(const std::string& path, const std::vector<uint8_t>& gray, int w, int h) {
  RgbImage img(w, h, 3);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      for (int c = 0; c < 3; ++c) img.at(u, v, c) = gray[static_cast<size_t>(v) * w + u];
  WriteRgb(path, img);
}

// The board views' sensor-noise streams (SeedOf(seed, {stream, view})); the placement's views use the
// protocol rig's streams (ProtocolSeed).
enum BoardViewStream : uint64_t { kHandEyeViews = 101, kTopCameraViews = 102, kTurntableBoardViews = 103 };

// The random draws of one simulation, in one stream (the measurements' order fixes the draws: a
// normal_distribution caches every second value, so it travels with its generator).
struct Draws {
  explicit Draws(uint64_t seed) : rng(seed) {}
  std::mt19937_64 rng;
  std::normal_distribution<double> g{0.0, 1.0};
  std::uniform_real_distribution<double> u{0.0, 1.0};
  double G() { return g(rng); }
  double U() { return u(rng); }
};

// Pivot: the tip rests on one point, the flange tilts about random axes.
void SimulatePivot(const std::string& dir, const CalibrationSimOptions& o, const CalibrationTruth& truth, Draws* d) {
  std::vector<Pose> pivot;
  for (int i = 0; i < o.pivot_poses; ++i) {
    const Eigen::Matrix3d R = RandomTilt(&d->rng, o.pivot_tilt_deg) * kToolDown;
    Eigen::Vector3d touch;
    for (int k = 0; k < 3; ++k) touch[k] = o.touch_sigma_mm * d->G();
    const Eigen::Vector3d tip = truth.p_base_pivot + touch;
    const Pose T_true = MakePose(R, tip - R * o.t_flange_tip);
    pivot.push_back(T_true * RobotNoise(&d->rng, o.noise).inverse());  // what the controller reports
  }
  WritePivotMeasurements(dir + "/pivot.json", pivot);
}

// Turntable: the tip touches each mark at every step.
void SimulateTurntableTouches(const std::string& dir, const CalibrationSimOptions& o, const CalibrationTruth& truth, Draws* d) {
  TurntableMeasurements tm;
  tm.marks_table = o.marks_table;
  for (int k = 0; k < o.turntable_steps; ++k) {
    const double reading = 2 * M_PI * k / o.turntable_steps;
    const double angle = reading + truth.encoder_offset_rad + o.noise.turntable_sigma_deg * M_PI / 180.0 * d->G();
    for (size_t j = 0; j < o.marks_table.size(); ++j) {
      Eigen::Vector3d touch;
      for (int c = 0; c < 3; ++c) touch[c] = o.touch_sigma_mm * d->G();
      const Eigen::Vector3d p = TableToBase(truth.T_base_table, angle, 0.0) * o.marks_table[j] + touch;
      const Eigen::Matrix3d R = RandomTilt(&d->rng, 10.0) * kToolDown;
      const Pose T_true = MakePose(R, p - R * o.t_flange_tip);
      tm.touches.push_back({static_cast<int>(j), reading, T_true * RobotNoise(&d->rng, o.noise).inverse()});
    }
  }
  WriteTurntableMeasurements(dir + "/turntable.json", tm);
}

// The board image and its board-mm -> image-px map (fitted to the corners detected in it).
struct BoardImage {
  std::vector<uint8_t> pixels;
  int width = 0, height = 0;
  Eigen::Matrix<double, 2, 3> A;  // board mm (x, y, 1) -> image px
  Eigen::Vector3d centre;         // the board's centre, board frame
};

BoardImage DrawBoard(const CharucoBoardSpec& board) {
  const double ppm = 8.0;
  BoardImage b;
  b.pixels = DrawCharucoBoard(board, ppm, &b.width, &b.height);
  PinholeIntrinsics none;
  none.fx = 0;
  const ChessboardCorners drawn = DetectCharucoCorners(board, b.pixels, b.width, b.height, none);
  if (static_cast<int>(drawn.ids.size()) != board.NumCorners()) ThrowError("", "board", "OpenCV does not find every corner of the drawn board");
  // OpenCV draws the squares on whole pixels (a one-square margin): board point X (mm) lies at pixel
  // margin + X ppm - 1/2 (pixel centres at integers), with y possibly running upwards. Which way is
  // decided by the corners detected in the drawn image (the detector itself is not used for the map:
  // on a perfectly sharp drawing its corners sit half a pixel off, and that bias would carry over).
  const double margin = std::lround(board.square_mm * ppm);
  Eigen::Matrix<double, 2, 3> A;
  A << ppm, 0, margin - 0.5, 0, ppm, margin - 0.5;
  Eigen::Matrix<double, 2, 3> A_flip;
  A_flip << ppm, 0, margin - 0.5, 0, -ppm, b.height - margin - 0.5;
  double err = 0, err_flip = 0;
  for (size_t i = 0; i < drawn.ids.size(); ++i) {
    const Eigen::Vector3d c = board.Corner(drawn.ids[i]);
    err += (A * Eigen::Vector3d(c.x(), c.y(), 1) - drawn.pixels[i]).norm();
    err_flip += (A_flip * Eigen::Vector3d(c.x(), c.y(), 1) - drawn.pixels[i]).norm();
  }
  b.A = err_flip < err ? A_flip : A;
  if (std::min(err, err_flip) / drawn.ids.size() > 2.0) ThrowError("", "board", "the drawn board does not match OpenCV's layout");
  b.centre = Eigen::Vector3d(0.5 * board.squares_x * board.square_mm, 0.5 * board.squares_y * board.square_mm, 0);
  return b;
}

// One rendered board view written as DIR/<folder>/<index>.png; returns its name relative to DIR.
std::string WriteBoardView(const std::string& dir, const char* folder, int index, const BoardImage& b,
                           const PinholeIntrinsics& K, const Pose& T_cam_board, double brightness,
                           const CalibrationSimOptions& o, uint64_t noise_seed) {
  const std::vector<uint8_t> img =
      RenderBoardView(b.pixels, b.width, b.height, b.A, K, T_cam_board, brightness, o.image_noise_sigma, noise_seed);
  char name[64];
  std::snprintf(name, sizeof(name), "%s/%06d.png", folder, index);
  WriteGray(dir + "/" + name, img, K.width, K.height);
  return name;
}

// Hand-eye: the eye-in-hand camera (D435 colour, 640 x 480) looks at the board on the table.
BoardMeasurements SimulateHandEye(const std::string& dir, const CalibrationSimOptions& o, const CalibrationTruth& truth,
                                  const BoardImage& b, Draws* d) {
  const PinholeIntrinsics K_hand = D435Depth(D435Mode::k320x240).RegisteredRgb(2);
  BoardMeasurements he;
  he.camera = "hand";
  he.board = o.board;
  he.K = K_hand;
  fs::create_directories(dir + "/hand_eye");
  for (int i = 0; i < o.hand_eye_views; ++i) {
    const Eigen::Vector3d target = o.T_base_board * b.centre + Eigen::Vector3d(40 * (d->U() - 0.5), 40 * (d->U() - 0.5), 0);
    const double elevation = (50 + 40 * d->U()) * M_PI / 180.0, azimuth = 2 * M_PI * d->U(), dist = 320 + 120 * d->U();
    const Eigen::Vector3d eye = target + dist * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                                                  std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
    const Pose T_base_cam = LookAt(eye, target, Eigen::Vector3d(std::cos(azimuth + 2.0 * (d->U() - 0.5)), std::sin(azimuth), 0).normalized());
    const Pose commanded = T_base_cam * truth.T_flange_cam.inverse();
    const Pose T_cam_board = (commanded * RobotNoise(&d->rng, o.noise) * truth.T_flange_cam).inverse() * o.T_base_board;
    const std::string name = WriteBoardView(dir, "hand_eye", i, b, K_hand, T_cam_board, 0.8 + 0.3 * d->U(), o, SeedOf(o.seed, {kHandEyeViews, uint64_t(i)}));
    he.views.push_back({commanded, name, std::nullopt, std::nullopt});
  }
  WriteBoardMeasurements(dir + "/hand_eye.json", he);
  return he;
}

// Top camera: the robot presents the board on its flange to the rc_visard (1280 x 960 colour).
BoardMeasurements SimulateTopCamera(const std::string& dir, const CalibrationSimOptions& o, const CalibrationTruth& truth,
                                    const BoardImage& b, const BoardMeasurements& hand_eye, Draws* d) {
  const PinholeIntrinsics K_top = RcVisardColor();
  BoardMeasurements top = hand_eye;
  top.camera = "top";
  top.K = K_top;
  top.views.clear();
  fs::create_directories(dir + "/top_camera");
  const Eigen::Vector3d table_c = truth.T_base_table.translation();
  for (int i = 0; i < o.top_camera_views; ++i) {
    const Eigen::Vector3d c = table_c + Eigen::Vector3d(200 * (d->U() - 0.5), 200 * (d->U() - 0.5), 150 + 300 * d->U());
    // The board faces the camera above it (board z down), tilted and turned at random.
    const Eigen::Matrix3d R = RandomTilt(&d->rng, 25.0) * kToolDown *
                              Eigen::AngleAxisd(2 * M_PI * d->U(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Pose T_base_board = MakePose(R, c - R * b.centre);
    const Pose commanded = T_base_board * o.T_flange_board.inverse();
    const Pose T_cam_board = truth.T_base_cam_top.inverse() * commanded * RobotNoise(&d->rng, o.noise) * o.T_flange_board;
    const std::string name = WriteBoardView(dir, "top_camera", i, b, K_top, T_cam_board, 0.8 + 0.3 * d->U(), o, SeedOf(o.seed, {kTopCameraViews, uint64_t(i)}));
    top.views.push_back({commanded, name, std::nullopt, std::nullopt});
  }
  WriteBoardMeasurements(dir + "/top_camera.json", top);
  return top;
}

// The turntable again, without touches: the board lies on the disc (printed side up) and the top camera
// sees it at every step.
void SimulateTurntableBoard(const std::string& dir, const CalibrationSimOptions& o, const CalibrationTruth& truth,
                            const BoardImage& b, const BoardMeasurements& top, Draws* d) {
  BoardMeasurements tb = top;
  tb.views.clear();
  fs::create_directories(dir + "/turntable_board");
  const Eigen::Matrix3d R_tb = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                               Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Pose T_table_board = MakePose(R_tb, Eigen::Vector3d(12, -8, 0) - R_tb * b.centre);
  for (int k = 0; k < o.turntable_steps; ++k) {
    const double reading = 2 * M_PI * k / o.turntable_steps;
    const double angle = reading + truth.encoder_offset_rad + o.noise.turntable_sigma_deg * M_PI / 180.0 * d->G();
    const Pose T_cam_board = truth.T_base_cam_top.inverse() * TableToBase(truth.T_base_table, angle, 0.0) * T_table_board;
    BoardMeasurements::View v;
    v.image = WriteBoardView(dir, "turntable_board", k, b, top.K, T_cam_board, 0.8 + 0.3 * d->U(), o, SeedOf(o.seed, {kTurntableBoardViews, uint64_t(k)}));
    v.reading_rad = reading;
    tb.views.push_back(v);
  }
  WriteBoardMeasurements(dir + "/turntable_board.json", tb);
}

// Placement: the object stands near the disc's centre, turned a little; the eye-in-hand D435 sees it
// obliquely at every step. Sets truth->T_table_obj.
void SimulatePlacement(const std::string& dir, const CalibrationSimOptions& o, CalibrationTruth* truth, Draws* d) {
  // The protocol's hardware (its eye-in-hand D435 at the layout's hand-eye, the truth's).
  SimRigOptions ro;
  ro.layout = o.layout;
  ro.noise = o.noise;
  ro.seed = o.seed;
  SimulatedRig rig(ro);
  SimWorld& world = rig.world();
  SimRobot& robot = rig.sim_robot();
  SimTurntable& turntable = rig.sim_turntable();
  SimStereoCamera& hand = rig.sim_hand();
  const Pose T_flange_cam = truth->T_flange_cam;
  const ObjectModel& obj = world.Model(o.placement_object);
  const Pose nominal = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0.5 * obj.entry.size_mm.z()});
  truth->T_table_obj = nominal * MakePose(Eigen::AngleAxisd(o.placement_sigma_deg * M_PI / 180.0 * d->G(), Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                          Eigen::Vector3d(o.placement_sigma_mm * d->G(), o.placement_sigma_mm * d->G(), 0));
  world.AddObject(o.placement_object, truth->T_table_obj, true, 0);
  fs::create_directories(dir + "/placement");
  fs::create_directories(dir + "/models");
  char model_name[64];
  std::snprintf(model_name, sizeof(model_name), "models/obj_%06d.ply", o.placement_object);
  WritePly(dir + "/" + model_name, obj.mesh);
  PlacementMeasurements pm;
  pm.model = model_name;
  pm.T_table_obj_nominal = nominal;
  const Eigen::Vector3d table_c = truth->T_base_table.translation();
  for (int k = 0; k < o.placement_views; ++k) {
    const double reading = 2 * M_PI * k / o.placement_views;
    turntable.Reseed(ProtocolSeed(o.seed, RigStream::kTurntable, o.placement_object, k));
    turntable.RotateTo(reading);
    const double tilt = 35.0 * M_PI / 180.0;
    const Eigen::Vector3d target = table_c + Eigen::Vector3d(0, 0, 0.5 * obj.entry.size_mm.z());
    const Pose T_base_cam = LookAt(target + 380.0 * Eigen::Vector3d(-std::sin(tilt), 0, std::cos(tilt)), target, {1, 0, 0});
    robot.Reseed(ProtocolSeed(o.seed, RigStream::kRobot, o.placement_object, k));
    robot.MoveTo(T_base_cam * T_flange_cam.inverse());
    hand.SetSeed(ProtocolSeed(o.seed, RigStream::kHandCamera, o.placement_object, k));
    const RgbdFrame f = hand.Capture();
    // The clouds as a lab should make them: without librealsense's quarter-pixel decimation shift.
    const PointCloud cloud = DepthToPointCloud(f.depth, UnshiftedDepthIntrinsics(f), /*organized=*/false);
    // Only what is near the turntable (a lab crops its clouds the same way, with its nominal poses).
    const Pose T_base_cam_cmd = robot.CurrentPose() * T_flange_cam;
    TriangleMesh points;
    for (const Eigen::Vector3f& p : cloud.points) {
      const Eigen::Vector3d b = T_base_cam_cmd * p.cast<double>();
      if ((b - table_c).head<2>().norm() < o.layout.turntable_radius_mm && b.z() > table_c.z() + 1.0) points.vertices.push_back(p);
    }
    char name[64];
    std::snprintf(name, sizeof(name), "placement/%06d.ply", k);
    WritePly(dir + "/" + name, points);
    pm.views.push_back({robot.CurrentPose(), turntable.Angle(), name});
  }
  WritePlacementMeasurements(dir + "/placement.json", pm);
}

CalibrationTruth SimulateInto(const std::string& dir, const CalibrationSimOptions& o) {
  CalibrationTruth truth;
  truth.t_flange_tip = o.t_flange_tip;
  truth.p_base_pivot = Eigen::Vector3d(520, 180, 0);
  truth.T_base_table = o.layout.T_base_table;
  truth.encoder_offset_rad = o.noise.turntable_offset_deg * M_PI / 180.0;
  truth.T_flange_cam = o.layout.T_flange_cam_hand;
  truth.T_base_cam_top = o.layout.T_base_cam_top;
  Draws d(o.seed);
  SimulatePivot(dir, o, truth, &d);
  SimulateTurntableTouches(dir, o, truth, &d);
  const BoardImage board = DrawBoard(o.board);
  const BoardMeasurements hand_eye = SimulateHandEye(dir, o, truth, board, &d);
  const BoardMeasurements top = SimulateTopCamera(dir, o, truth, board, hand_eye, &d);
  SimulateTurntableBoard(dir, o, truth, board, top, &d);
  SimulatePlacement(dir, o, &truth, &d);
  WriteCalibrationTruth(dir + "/truth.json", truth);
  return truth;
}

}  // namespace

CalibrationTruth SimulateCalibration(const std::string& out_dir, const CalibrationSimOptions& o) {
  const std::string problem = o.Check();
  if (!problem.empty()) ThrowError("", "CalibrationSimOptions", problem);
  const std::string work = out_dir + ".partial";
  std::error_code ec;
  fs::remove_all(work, ec);
  fs::create_directories(work);
  try {
    const CalibrationTruth t = SimulateInto(work, o);
    fs::remove_all(out_dir, ec);
    fs::rename(work, out_dir);
    return t;
  } catch (...) {
    fs::remove_all(work, ec);
    throw;
  }
}

void WriteCalibrationTruth(const std::string& path, const CalibrationTruth& t) {
  Json j = {{"format", "dlppf-calibration-truth-1"},
            {"t_flange_tip_mm", {t.t_flange_tip.x(), t.t_flange_tip.y(), t.t_flange_tip.z()}},
            {"p_base_pivot_mm", {t.p_base_pivot.x(), t.p_base_pivot.y(), t.p_base_pivot.z()}},
            {"T_base_table", PoseToJson(t.T_base_table)},
            {"encoder_offset_deg", t.encoder_offset_rad * 180.0 / M_PI},
            {"T_flange_cam", PoseToJson(t.T_flange_cam)},
            {"T_base_cam_top", PoseToJson(t.T_base_cam_top)},
            {"T_table_obj", PoseToJson(t.T_table_obj)}};
  WriteFileAtomic(path, j.dump(1) + "\n");
}

CalibrationTruth ReadCalibrationTruth(const std::string& path) {
  Json j;
  try {
    j = Json::parse(ReadFileToString(path));
  } catch (const Json::exception& e) {
    ThrowError(path, "", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("format", "") != "dlppf-calibration-truth-1") ThrowError(path, "format", "expected dlppf-calibration-truth-1");
  CalibrationTruth t;
  auto vec = [&](const std::string& k) {
    if (!j.contains(k) || !j[k].is_array() || j[k].size() != 3) ThrowError(path, k, "expected 3 numbers");
    return Eigen::Vector3d(j[k][0].get<double>(), j[k][1].get<double>(), j[k][2].get<double>());
  };
  t.t_flange_tip = vec("t_flange_tip_mm");
  t.p_base_pivot = vec("p_base_pivot_mm");
  t.T_base_table = PoseFromJson(j.value("T_base_table", Json()), path, "T_base_table");
  if (!j.contains("encoder_offset_deg") || !j["encoder_offset_deg"].is_number()) ThrowError(path, "encoder_offset_deg", "expected a number");
  t.encoder_offset_rad = j["encoder_offset_deg"].get<double>() * M_PI / 180.0;
  t.T_flange_cam = PoseFromJson(j.value("T_flange_cam", Json()), path, "T_flange_cam");
  t.T_base_cam_top = PoseFromJson(j.value("T_base_cam_top", Json()), path, "T_base_cam_top");
  t.T_table_obj = PoseFromJson(j.value("T_table_obj", Json()), path, "T_table_obj");
  return t;
}

}  // namespace dlppf
