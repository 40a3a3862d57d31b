// dlppf calibrate: the rig's ground-truth calibration from measurement files (calibration/io.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "calibration/calibration.h"
#include "calibration/io.h"
#include "datasets/bop_images.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/mesh.h"
#include "src/core/ply.h"
#include "src/rig/calibration_sim.h"
#include "src/rig/recording_dataset.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/server_args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace fs = std::filesystem;
namespace {

constexpr const char* kHelp =
    "usage: dlppf calibrate pivot      --input pivot.json --out RESULT.json\n"
    "       dlppf calibrate turntable  --input turntable.json --pivot PIVOT_RESULT.json --out RESULT.json\n"
    "       dlppf calibrate turntable  --input turntable_board.json --top-camera TOP_RESULT.json --out RESULT.json\n"
    "       dlppf calibrate hand-eye   --input hand_eye.json --out RESULT.json\n"
    "       dlppf calibrate top-camera --input top_camera.json --out RESULT.json\n"
    "       dlppf calibrate placement  --input placement.json --hand-eye RESULT.json --turntable RESULT.json\n"
    "                                  --out RESULT.json\n"
    "       dlppf calibrate placement  --recording DIR --calibration DIR --models DIR --out DIR\n"
    "       dlppf calibrate all        --input DIR --out DIR\n\n"
    "Ground-truth calibration of the turntable rig with Ceres (closed-form initialisation, robust\n"
    "refinement, covariance): the tool-tip pivot, the turntable axis, centre and encoder offset (tip\n"
    "touches; or a ChArUco board on the disc seen by the calibrated top camera at every step, the axis from\n"
    "the relative rotations, then reprojection), the eye-in-hand camera (hand-eye, from ChArUco images; OpenCV's five calibrateHandEye\n"
    "methods reported too), the top-view camera (camera-to-robot; OpenCV's robot-world methods), and an\n"
    "object's placement on the disc (point-to-plane over every view). Measurement formats: calibration/io.h;\n"
    "`dlppf simulate calibration` writes them from the simulated rig. Results are JSON: transforms T_a_b\n"
    "(16 numbers, mm), 1-sigma from the covariance, residual RMS, condition number, solver summary.\n"
    "`all` runs whatever DIR holds of pivot.json, turntable.json, turntable_board.json, hand_eye.json,\n"
    "top_camera.json and placement.json (each with what it needs: the touches the pivot, the board the top\n"
    "camera, the placement the hand-eye and a turntable measurement; without touches the board's result is\n"
    "turntable_result.json) and, with all five and DIR/truth.json (simulated rig), writes report.md: every\n"
    "quantity's true value, estimate, error, 1-sigma and OpenCV's estimate.\n"
    "The 1-sigmas are honest (tools/calibration_study.py checks them over seeds against the simulator's\n"
    "truth): views are independent measurements, not their corners or points (a cluster jackknife by view),\n"
    "and each calibration carries what it inherits: the tip's error into the touches' turntable, the top\n"
    "camera's into the board's, the hand-eye's and turntable's into the placement. Result files hold the\n"
    "full covariances (\"covariance\", with \"covariance_order\").\n"
    "placement --recording: every object of a `dlppf collect` recording, from its own eye-in-hand views\n"
    "(--calibration: the folder of `calibrate all`, --models: the objects' BOP models folder); writes\n"
    "DIR/placement_result_obj_NNNNNN.json per object, as from-recording calibrates them.\n";

std::string Dir(const std::string& file) { return fs::path(file).parent_path().string(); }
std::string Resolve(const std::string& file, const std::string& rel) {
  return fs::path(rel).is_absolute() ? rel : (fs::path(Dir(file)) / rel).string();
}

// Board views with corners: given in the file, or detected in its images.
std::vector<BoardView> LoadBoardViews(const std::string& input, const BoardMeasurements& m) {
  std::vector<BoardView> views;
  for (const auto& v : m.views) {
    BoardView bv;
    bv.T_base_flange = v.T_base_flange;
    if (v.corners) {
      bv.corners = *v.corners;
    } else {
      const RgbImage rgb = ReadRgb(Resolve(input, v.image));
      if (rgb.width != m.K.width || rgb.height != m.K.height)
        ThrowError(Resolve(input, v.image), "size", "image size differs from the file's width x height");
      std::vector<uint8_t> gray(static_cast<size_t>(rgb.width) * rgb.height);
      for (size_t i = 0; i < gray.size(); ++i)
        gray[i] = static_cast<uint8_t>((rgb.data[3 * i] + rgb.data[3 * i + 1] + rgb.data[3 * i + 2]) / 3);
      bv.corners = DetectCharucoCorners(m.board, gray, rgb.width, rgb.height, m.K);
    }
    views.push_back(bv);
  }
  return views;
}

PivotResult DoPivot(const std::string& in, const std::string& out) {
  const PivotResult r = CalibratePivot(ReadPivotMeasurements(in));
  WritePivotResult(out, r);
  std::printf("pivot: tip (%.3f, %.3f, %.3f) mm in the flange, rms %.3f mm over %d poses -> %s\n", r.t_flange_tip.x(),
              r.t_flange_tip.y(), r.t_flange_tip.z(), r.stats.rms, r.stats.observations, out.c_str());
  return r;
}

TurntableResult DoTurntableBoard(const std::string& in, const std::string& top_camera, const std::string& out) {
  const BoardMeasurements m = ReadBoardMeasurements(in);
  const std::vector<BoardView> bv = LoadBoardViews(in, m);
  std::vector<TurntableBoardView> views;
  for (size_t i = 0; i < bv.size(); ++i) {
    if (!m.views[i].reading_rad) ThrowError(in, "views[" + std::to_string(i) + "].reading_deg", "missing (the turntable's reading)");
    views.push_back({*m.views[i].reading_rad, bv[i].corners});
  }
  const TurntableResult r = CalibrateTurntableFromBoard(views, m.board, m.K, ReadTopCameraCalibration(top_camera),
                                                        ReadCalibrationCovariance(top_camera, "top-camera"));
  WriteTurntableResult(out, r);
  const Eigen::Vector3d c = r.T_base_table.translation();
  std::printf("turntable (board): centre (%.3f, %.3f, %.3f) mm, rms %.3f px over %d corners -> %s\n", c.x(), c.y(), c.z(),
              r.stats.rms, r.stats.observations, out.c_str());
  return r;
}

TurntableResult DoTurntable(const std::string& in, const std::string& pivot, const std::string& out) {
  const TurntableMeasurements m = ReadTurntableMeasurements(in);
  std::vector<TurntableFlangeTouch> touches;
  for (const auto& t : m.touches) touches.push_back({t.mark, t.reading_rad, t.T_base_flange});
  const TurntableResult r =
      CalibrateTurntableWithTip(touches, m.marks_table, ReadPivotTip(pivot), ReadPivotTipCovariance(pivot));
  WriteTurntableResult(out, r);
  const Eigen::Vector3d c = r.T_base_table.translation();
  std::printf("turntable: centre (%.3f, %.3f, %.3f) mm, offset %.4f deg, rms %.3f mm over %d touches -> %s\n", c.x(), c.y(),
              c.z(), r.encoder_offset_rad * 180 / M_PI, r.stats.rms, r.stats.observations, out.c_str());
  return r;
}

HandEyeResult DoHandEye(const std::string& in, const std::string& out) {
  const BoardMeasurements m = ReadBoardMeasurements(in);
  const HandEyeResult r = CalibrateHandEye(LoadBoardViews(in, m), m.board, m.K);
  WriteHandEyeResult(out, r);
  std::printf("hand-eye: rms %.3f px over %d corners -> %s\n", r.stats.rms, r.stats.observations, out.c_str());
  return r;
}

TopCameraResult DoTopCamera(const std::string& in, const std::string& out) {
  const BoardMeasurements m = ReadBoardMeasurements(in);
  const TopCameraResult r = CalibrateTopCamera(LoadBoardViews(in, m), m.board, m.K);
  WriteTopCameraResult(out, r);
  std::printf("top-camera: rms %.3f px over %d corners -> %s\n", r.stats.rms, r.stats.observations, out.c_str());
  return r;
}

PlacementResult DoPlacement(const std::string& in, const std::string& hand_eye, const std::string& turntable,
                            const std::string& out) {
  const PlacementMeasurements m = ReadPlacementMeasurements(in);
  const Pose T_flange_cam = ReadHandEyeCalibration(hand_eye);
  Pose T_base_table;
  double offset = 0;
  ReadTurntableCalibration(turntable, &T_base_table, &offset);
  const TriangleMesh mesh = ReadPly(Resolve(in, m.model));
  const PointCloud model = SampleSurfaceUniform(mesh, 20000, 1);
  std::vector<PlacementView> views;
  for (const auto& v : m.views) {
    PlacementView pv;
    pv.T_base_flange = v.T_base_flange;
    pv.reading_rad = v.reading_rad;
    pv.cloud_cam.points = ReadPly(Resolve(in, v.cloud)).vertices;
    views.push_back(pv);
  }
  const PlacementResult r = CalibratePlacement(
      views, model, m.T_table_obj_nominal, T_flange_cam, T_base_table, offset, 20.0,
      PlacementUpstreamCovariance(ReadCalibrationCovariance(hand_eye, "hand-eye"), ReadCalibrationCovariance(turntable, "turntable")));
  WritePlacementResult(out, r);
  std::printf("placement: rms %.3f mm over %d points -> %s\n", r.stats.rms, r.stats.observations, out.c_str());
  return r;
}

std::string Fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), f, a, b, c);
  return buf;
}

std::string V3(const Eigen::Vector3d& v, int prec = 3) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), "(%.*f, %.*f, %.*f)", prec, v.x(), prec, v.y(), prec, v.z());
  return buf;
}

// report.md: each quantity against the simulator's truth.
std::string Report(const CalibrationTruth& t, const PivotResult& pv, const TurntableResult& tt, const HandEyeResult& he,
                   const TopCameraResult& tc, const PlacementResult& pl, const std::optional<TurntableResult>& tb) {
  std::ostringstream md;
  md << "| quantity | true | estimate | error | 1-sigma | OpenCV's estimate (error) |\n|---|---|---|---|---|---|\n";
  md << "| TCP t_flange_tip (mm) | " << V3(t.t_flange_tip) << " | " << V3(pv.t_flange_tip) << " | "
     << Fmt("%.3f mm", (pv.t_flange_tip - t.t_flange_tip).norm()) << " | " << V3(pv.sigma_tip_mm) << " | linear LS "
     << Fmt("(%.3f mm)", (pv.linear_t_flange_tip - t.t_flange_tip).norm()) << " |\n";
  const Eigen::Vector3d a_true = t.T_base_table.linear().col(2), a_est = tt.T_base_table.linear().col(2);
  md << "| turntable centre (mm) | " << V3(t.T_base_table.translation()) << " | " << V3(tt.T_base_table.translation()) << " | "
     << Fmt("%.3f mm", (tt.T_base_table.translation() - t.T_base_table.translation()).norm()) << " | " << V3(tt.sigma_centre_mm)
     << " | plane + circle fit " << Fmt("(%.3f mm)", (tt.linear_T_base_table.translation() - t.T_base_table.translation()).norm())
     << " |\n";
  md << "| turntable axis | " << V3(a_true, 5) << " | " << V3(a_est, 5) << " | "
     << Fmt("%.4f deg", std::acos(std::min(1.0, a_true.dot(a_est))) * 180 / M_PI) << " | "
     << Fmt("%.4f deg", tt.sigma_axis_rad * 180 / M_PI) << " | plane fit "
     << Fmt("(%.4f deg)", std::acos(std::min(1.0, a_true.dot(tt.linear_T_base_table.linear().col(2)))) * 180 / M_PI) << " |\n";
  md << "| encoder offset (deg) | " << Fmt("%.4f", t.encoder_offset_rad * 180 / M_PI) << " | "
     << Fmt("%.4f", tt.encoder_offset_rad * 180 / M_PI) << " | "
     << Fmt("%.4f deg", std::abs(tt.encoder_offset_rad - t.encoder_offset_rad) * 180 / M_PI) << " | "
     << Fmt("%.4f deg", tt.sigma_offset_rad * 180 / M_PI) << " | circular mean "
     << Fmt("(%.4f deg)", std::abs(tt.linear_encoder_offset_rad - t.encoder_offset_rad) * 180 / M_PI) << " |\n";
  if (tb) {
    const Eigen::Vector3d a_b = tb->T_base_table.linear().col(2);
    md << "| turntable centre, board on the disc (mm) | " << V3(t.T_base_table.translation()) << " | "
       << V3(tb->T_base_table.translation()) << " | "
       << Fmt("%.3f mm", (tb->T_base_table.translation() - t.T_base_table.translation()).norm()) << " | "
       << V3(tb->sigma_centre_mm) << " | relative rotations "
       << Fmt("(%.3f mm)", (tb->linear_T_base_table.translation() - t.T_base_table.translation()).norm()) << " |\n";
    md << "| turntable axis, board on the disc | " << V3(a_true, 5) << " | " << V3(a_b, 5) << " | "
       << Fmt("%.4f deg", std::acos(std::min(1.0, a_true.dot(a_b))) * 180 / M_PI) << " | "
       << Fmt("%.4f deg", tb->sigma_axis_rad * 180 / M_PI) << " | relative rotations "
       << Fmt("(%.4f deg)", std::acos(std::min(1.0, a_true.dot(tb->linear_T_base_table.linear().col(2)))) * 180 / M_PI) << " |\n";
  }
  auto pose_row = [&](const std::string& name, const Pose& truth, const Pose& est, const Eigen::Vector3d& sr,
                      const Eigen::Vector3d& st, const std::vector<OpencvHandEye>& opencv) {
    const PoseError e = ComparePoses(est, truth);
    md << "| " << name << " | t " << V3(truth.translation(), 2) << " | t " << V3(est.translation(), 2) << " | "
       << Fmt("%.4f deg, %.3f mm", e.rotation_deg, e.translation_mm) << " | " << Fmt("%.4f deg, ", sr.maxCoeff())
       << Fmt("%.3f mm", st.norm()) << " | ";
    for (size_t i = 0; i < opencv.size(); ++i) {
      const PoseError eo = ComparePoses(opencv[i].T, truth);
      md << (i ? "; " : "") << opencv[i].method << Fmt(" (%.3f deg, %.2f mm)", eo.rotation_deg, eo.translation_mm);
    }
    md << " |\n";
  };
  pose_row("hand-eye T_flange_cam", t.T_flange_cam, he.T_flange_cam, he.sigma_rotation_deg, he.sigma_translation_mm, he.opencv);
  pose_row("top camera T_base_cam", t.T_base_cam_top, tc.T_base_cam, tc.sigma_rotation_deg, tc.sigma_translation_mm, tc.opencv);
  pose_row("placement T_table_obj", t.T_table_obj, pl.T_table_obj, pl.sigma_rotation_deg, pl.sigma_translation_mm, {});
  return md.str();
}

// placement --recording: each object's placement from the recording's own views.
int PlacementFromRecording(const Args& a) {
  const RecordingDatasetOptions o = RecordingOptionsFromArgs(a);
  const std::string out = a.RequiredString("out");
  const std::map<int, PlacementResult> placements = CalibratePlacementsFromRecording(o);
  MakeDirectories(out);
  for (const auto& [obj, r] : placements) {
    char name[64];
    std::snprintf(name, sizeof(name), "placement_result_obj_%06d.json", obj);
    const std::string path = (fs::path(out) / name).string();
    WritePlacementResult(path, r);
    const Eigen::Vector3d t = r.T_table_obj.translation();
    std::printf("placement of object %d: t (%.2f, %.2f, %.2f) mm, 1-sigma %.3f mm / %.4f deg, rms %.3f mm over %d points -> %s\n",
                obj, t.x(), t.y(), t.z(), r.sigma_translation_mm.norm(), r.sigma_rotation_deg.maxCoeff(), r.stats.rms,
                r.stats.observations, path.c_str());
  }
  return 0;
}

}  // namespace

int RunCalibrate(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const std::string action = argv[0];
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  const Args a(rest, {"input", "out", "pivot", "hand-eye", "turntable", "top-camera", "recording", "calibration", "models"}, {});
  if (action == "placement" && a.Has("recording")) return PlacementFromRecording(a);
  const std::string in = a.RequiredString("input"), out = a.RequiredString("out");
  if (action == "pivot") {
    DoPivot(in, out);
  } else if (action == "turntable") {
    if (MeasurementFormat(in) == "dlppf-board-views-1") DoTurntableBoard(in, a.RequiredString("top-camera"), out);
    else DoTurntable(in, a.RequiredString("pivot"), out);
  } else if (action == "hand-eye") {
    DoHandEye(in, out);
  } else if (action == "top-camera") {
    DoTopCamera(in, out);
  } else if (action == "placement") {
    DoPlacement(in, a.RequiredString("hand-eye"), a.RequiredString("turntable"), out);
  } else if (action == "all") {
    if (!DirectoryExists(in)) ThrowError(in, "--input", "not a directory");
    auto f = [](const std::string& d, const std::string& n) { return (fs::path(d) / n).string(); };
    auto has = [&](const char* n) { return fs::exists(f(in, n)); };
    // Whatever subset of the measurements DIR holds, each with what it needs: the touches need the
    // pivot (they are tool tips), the board on the disc the top camera, the placement the hand-eye and
    // a turntable result. Checked before anything runs.
    if (!has("pivot.json") && !has("turntable.json") && !has("turntable_board.json") && !has("hand_eye.json") &&
        !has("top_camera.json") && !has("placement.json"))
      ThrowError(in, "--input",
                 "no measurements: expected any of pivot.json, turntable.json, turntable_board.json, hand_eye.json, "
                 "top_camera.json, placement.json");
    if (has("turntable.json") && !has("pivot.json"))
      ThrowError(f(in, "turntable.json"), "", "the turntable touches need pivot.json (they are tool-tip positions)");
    if (has("turntable_board.json") && !has("top_camera.json"))
      ThrowError(f(in, "turntable_board.json"), "", "the board on the disc needs top_camera.json (its camera's pose)");
    if (has("placement.json") && (!has("hand_eye.json") || (!has("turntable.json") && !has("turntable_board.json"))))
      ThrowError(f(in, "placement.json"), "",
                 "the placement needs hand_eye.json and a turntable measurement (turntable.json or turntable_board.json)");
    MakeDirectories(out);
    std::optional<PivotResult> pv;
    std::optional<TurntableResult> tt, tb;
    std::optional<HandEyeResult> he;
    std::optional<TopCameraResult> tc;
    std::optional<PlacementResult> pl;
    std::vector<std::string> ran;
    if (has("pivot.json")) {
      pv = DoPivot(f(in, "pivot.json"), f(out, "pivot_result.json"));
      ran.push_back("pivot");
    }
    if (has("turntable.json")) {
      tt = DoTurntable(f(in, "turntable.json"), f(out, "pivot_result.json"), f(out, "turntable_result.json"));
      ran.push_back("turntable (touches)");
    }
    if (has("hand_eye.json")) {
      he = DoHandEye(f(in, "hand_eye.json"), f(out, "hand_eye_result.json"));
      ran.push_back("hand-eye");
    }
    if (has("top_camera.json")) {
      tc = DoTopCamera(f(in, "top_camera.json"), f(out, "top_camera_result.json"));
      ran.push_back("top camera");
    }
    if (has("turntable_board.json")) {
      tb = DoTurntableBoard(f(in, "turntable_board.json"), f(out, "top_camera_result.json"),
                            f(out, "turntable_board_result.json"));
      ran.push_back("turntable (board on the disc)");
      // Without touches the board's result is the rig's turntable calibration (what the GT chain reads).
      if (!tt) fs::copy_file(f(out, "turntable_board_result.json"), f(out, "turntable_result.json"),
                             fs::copy_options::overwrite_existing);
    }
    if (has("placement.json")) {
      pl = DoPlacement(f(in, "placement.json"), f(out, "hand_eye_result.json"), f(out, "turntable_result.json"),
                       f(out, "placement_result.json"));
      ran.push_back("placement");
    }
    std::string list;
    for (const std::string& r : ran) list += (list.empty() ? "" : ", ") + r;
    std::printf("dlppf calibrate all: %s -> %s%s\n", list.c_str(), out.c_str(),
                !tt && tb ? " (turntable_result.json from the board on the disc)" : "");
    if (has("truth.json")) {
      if (pv && tt && he && tc && pl) {
        const std::string md = "Calibration of the simulated rig (`dlppf calibrate all --input " + in + " --out " + out +
                               "`), against the simulator's truth.\n\n" +
                               Report(ReadCalibrationTruth(f(in, "truth.json")), *pv, *tt, *he, *tc, *pl, tb);
        WriteFileAtomic(f(out, "report.md"), md);
        std::printf("%s", md.c_str());
      } else {
        std::printf("dlppf calibrate all: no report.md (it compares all five calibrations with truth.json)\n");
      }
    }
  } else {
    ThrowError("", action, "unknown calibrate action, expected pivot, turntable, hand-eye, top-camera, placement or all");
  }
  return 0;
}

}  // namespace dlppf
