// Calibration measurement and result files (JSON). A lab with the hardware writes the measurement
// files from its own rig; `dlppf simulate calibration` writes them from the simulated one. Poses are
// 16 numbers (4 x 4, row-major, mm) named T_a_b; angles in degrees in the files, radians inside.
//
//   pivot:      {"format": "dlppf-pivot-1", "T_base_flange": [[16], ...]}
//   turntable:  {"format": "dlppf-turntable-touch-1", "marks_table_mm": [[x, y, z], ...],
//                "touches": [{"mark": 0, "reading_deg": 30.0, "T_base_flange": [16]}, ...]}
//   board views (hand-eye, top-camera):
//               {"format": "dlppf-board-views-1", "camera": "hand" | "top",
//                "board": {"squares_x": 7, "squares_y": 5, "square_mm": 30, "marker_mm": 22, "dictionary": 10},
//                "cam_K": [9], "width": 640, "height": 480,
//                "views": [{"T_base_flange": [16], "image": "hand_eye/000000.png"}
//                          or {"T_base_flange": [16], "corners": {"ids": [...], "pixels": [[u, v], ...]}}, ...]}
//               (a board lying on the turntable, seen by the top camera: each view has "reading_deg" too)
//   placement:  {"format": "dlppf-placement-1", "model": "models/obj_000001.ply", "T_table_obj_nominal": [16],
//                "views": [{"T_base_flange": [16], "reading_deg": 0.0, "cloud": "placement/000000.ply"}, ...]}
//               (clouds from a decimated D435 stream: unprojected with the exact rescaled intrinsics, not the
//               SDK's reported ppx / f, whose quarter pixel biases the placement; see UndoDecimationShift)
// Paths are relative to the measurement file's folder. Every reader validates every field and names
// the file and field in its error.
#ifndef DLPPF_CALIBRATION_IO_H_
#define DLPPF_CALIBRATION_IO_H_

#include <optional>
#include <string>
#include <vector>

#include "calibration/calibration.h"

namespace dlppf {

std::vector<Pose> ReadPivotMeasurements(const std::string& path);
void WritePivotMeasurements(const std::string& path, const std::vector<Pose>& T_base_flange);

struct TurntableMeasurements {
  std::vector<Eigen::Vector3d> marks_table;
  struct Touch {
    int mark = 0;
    double reading_rad = 0.0;
    Pose T_base_flange = Pose::Identity();
  };
  std::vector<Touch> touches;
};
TurntableMeasurements ReadTurntableMeasurements(const std::string& path);
void WriteTurntableMeasurements(const std::string& path, const TurntableMeasurements& m);

struct BoardMeasurements {
  std::string camera;
  CharucoBoardSpec board;
  PinholeIntrinsics K;
  struct View {
    Pose T_base_flange = Pose::Identity();
    std::string image;                        // relative path, or empty when corners are given
    std::optional<ChessboardCorners> corners;
    std::optional<double> reading_rad;        // "reading_deg": the turntable's reading (board on the disc)
  };
  std::vector<View> views;
};
BoardMeasurements ReadBoardMeasurements(const std::string& path);
void WriteBoardMeasurements(const std::string& path, const BoardMeasurements& m);

struct PlacementMeasurements {
  std::string model;                          // relative path of the PLY mesh
  Pose T_table_obj_nominal = Pose::Identity();
  struct View {
    Pose T_base_flange = Pose::Identity();
    double reading_rad = 0.0;
    std::string cloud;                        // relative path of a PLY point cloud (camera frame, mm)
  };
  std::vector<View> views;
};
PlacementMeasurements ReadPlacementMeasurements(const std::string& path);
void WritePlacementMeasurements(const std::string& path, const PlacementMeasurements& m);

// The "format" field of a measurement file ("" if it has none).
std::string MeasurementFormat(const std::string& path);

// Result files ({"format": "dlppf-calibration-1", "kind": ..., transforms, sigmas, stats}).
void WritePivotResult(const std::string& path, const PivotResult& r);
void WriteTurntableResult(const std::string& path, const TurntableResult& r);
void WriteHandEyeResult(const std::string& path, const HandEyeResult& r);
void WriteTopCameraResult(const std::string& path, const TopCameraResult& r);
void WritePlacementResult(const std::string& path, const PlacementResult& r);
// Reading back what the next step needs; `kind` must match.
Eigen::Vector3d ReadPivotTip(const std::string& path);                       // t_flange_tip_mm
void ReadTurntableCalibration(const std::string& path, Pose* T_base_table, double* encoder_offset_rad);
Pose ReadHandEyeCalibration(const std::string& path);                        // T_flange_cam
Pose ReadTopCameraCalibration(const std::string& path);                      // T_base_cam
Pose ReadPlacementCalibration(const std::string& path);                      // T_table_obj
// The covariances (calibration.h's conventions); a result written without them reads as zero.
Eigen::Matrix3d ReadPivotTipCovariance(const std::string& path);
Matrix6d ReadCalibrationCovariance(const std::string& path, const std::string& kind);  // turntable, hand-eye, top-camera
PlacementResult ReadPlacementResult(const std::string& path);  // T_table_obj, covariances, d_upstream

}  // namespace dlppf

#endif  // DLPPF_CALIBRATION_IO_H_
