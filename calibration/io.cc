#include "calibration/io.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "src/core/error.h"
#include "src/core/pose_json.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace {
using Json = nlohmann::json;

Json Parse(const std::string& path, const std::string& format) {
  Json j;
  try {
    j = Json::parse(ReadFileToString(path));
  } catch (const Json::exception& e) {
    ThrowError(path, "", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) ThrowError(path, "", "expected a JSON object");
  if (!j.contains("format") || !j["format"].is_string() || j["format"].get<std::string>() != format)
    ThrowError(path, "format", "expected \"" + format + "\"");
  return j;
}

const Json& Field(const std::string& path, const Json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) ThrowError(path, where + key, "missing");
  return j[key];
}

double Number(const std::string& path, const Json& j, const std::string& key, const std::string& where = "") {
  const Json& v = Field(path, j, key, where);
  if (!v.is_number() || !std::isfinite(v.get<double>())) ThrowError(path, where + key, "expected a finite number");
  return v.get<double>();
}

std::vector<double> Numbers(const std::string& path, const Json& v, size_t n, const std::string& field) {
  if (!v.is_array() || v.size() != n) ThrowError(path, field, "expected " + std::to_string(n) + " numbers");
  std::vector<double> out;
  for (const Json& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) ThrowError(path, field, "expected finite numbers");
    out.push_back(x.get<double>());
  }
  return out;
}

Json VecJson(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }
Json MatrixJson(const Eigen::MatrixXd& M) {
  Json a = Json::array();
  for (int r = 0; r < M.rows(); ++r)
    for (int c = 0; c < M.cols(); ++c) a.push_back(M(r, c));
  return a;
}
// A row-major matrix field; absent -> zero (results written before covariances were recorded).
Eigen::MatrixXd MatrixFrom(const std::string& path, const Json& j, const std::string& key, int rows, int cols) {
  if (!j.contains(key)) return Eigen::MatrixXd::Zero(rows, cols);
  const std::vector<double> a = Numbers(path, j[key], static_cast<size_t>(rows) * cols, key);
  Eigen::MatrixXd M(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) M(r, c) = a[static_cast<size_t>(r) * cols + c];
  return M;
}
constexpr const char* kPoseCovarianceOrder = "omega_x omega_y omega_z (rad, about the outer frame's axes), dt_x dt_y dt_z (mm)";
constexpr const char* kTurntableCovarianceOrder =
    "dc_x dc_y dc_z (mm), alpha beta (rad: the axis turned about the table frame's x and y), d_offset (rad)";

Eigen::Vector3d Vec3(const std::string& path, const Json& v, const std::string& field) {
  const std::vector<double> a = Numbers(path, v, 3, field);
  return Eigen::Vector3d(a[0], a[1], a[2]);
}

const Json& Array(const std::string& path, const Json& j, const std::string& key) {
  const Json& v = Field(path, j, key, "");
  if (!v.is_array() || v.empty()) ThrowError(path, key, "expected a non-empty array");
  return v;
}

void Write(const std::string& path, const Json& j) { WriteFileAtomic(path, j.dump(1) + "\n"); }

Json StatsJson(const CalibrationStats& s) {
  return {{"observations", s.observations}, {"rms", s.rms}, {"units", s.units}, {"condition_number", s.condition_number},
          {"solver_summary", s.solver_summary}};
}
Json Result(const std::string& kind, const CalibrationStats& s) {
  return {{"format", "dlppf-calibration-1"}, {"kind", kind}, {"stats", StatsJson(s)}};
}
Json ResultOf(const std::string& path, const std::string& kind) {
  Json j = Parse(path, "dlppf-calibration-1");
  if (!j.contains("kind") || j["kind"] != kind) ThrowError(path, "kind", "expected \"" + kind + "\" (a " + kind + " calibration result)");
  return j;
}
}  // namespace

std::vector<Pose> ReadPivotMeasurements(const std::string& path) {
  const Json j = Parse(path, "dlppf-pivot-1");
  std::vector<Pose> out;
  const Json& a = Array(path, j, "T_base_flange");
  for (size_t i = 0; i < a.size(); ++i) out.push_back(PoseFromJson(a[i], path, "T_base_flange[" + std::to_string(i) + "]"));
  return out;
}

void WritePivotMeasurements(const std::string& path, const std::vector<Pose>& poses) {
  Json a = Json::array();
  for (const Pose& T : poses) a.push_back(PoseToJson(T));
  Write(path, {{"format", "dlppf-pivot-1"}, {"T_base_flange", a}});
}

TurntableMeasurements ReadTurntableMeasurements(const std::string& path) {
  const Json j = Parse(path, "dlppf-turntable-touch-1");
  TurntableMeasurements m;
  const Json& marks = Array(path, j, "marks_table_mm");
  for (size_t i = 0; i < marks.size(); ++i) m.marks_table.push_back(Vec3(path, marks[i], "marks_table_mm[" + std::to_string(i) + "]"));
  const Json& touches = Array(path, j, "touches");
  for (size_t i = 0; i < touches.size(); ++i) {
    const std::string w = "touches[" + std::to_string(i) + "].";
    TurntableMeasurements::Touch t;
    const double mark = Number(path, touches[i], "mark", w);
    if (mark < 0 || mark >= m.marks_table.size() || mark != std::floor(mark)) ThrowError(path, w + "mark", "not an index into marks_table_mm");
    t.mark = static_cast<int>(mark);
    t.reading_rad = Number(path, touches[i], "reading_deg", w) * M_PI / 180.0;
    t.T_base_flange = PoseFromJson(Field(path, touches[i], "T_base_flange", w), path, w + "T_base_flange");
    m.touches.push_back(t);
  }
  return m;
}

void WriteTurntableMeasurements(const std::string& path, const TurntableMeasurements& m) {
  Json marks = Json::array(), touches = Json::array();
  for (const Eigen::Vector3d& p : m.marks_table) marks.push_back(VecJson(p));
  for (const auto& t : m.touches)
    touches.push_back({{"mark", t.mark}, {"reading_deg", t.reading_rad * 180.0 / M_PI}, {"T_base_flange", PoseToJson(t.T_base_flange)}});
  Write(path, {{"format", "dlppf-turntable-touch-1"}, {"marks_table_mm", marks}, {"touches", touches}});
}

BoardMeasurements ReadBoardMeasurements(const std::string& path) {
  const Json j = Parse(path, "dlppf-board-views-1");
  BoardMeasurements m;
  const Json& cam = Field(path, j, "camera", "");
  if (!cam.is_string()) ThrowError(path, "camera", "expected a string");
  m.camera = cam.get<std::string>();
  const Json& b = Field(path, j, "board", "");
  auto integer = [&](const std::string& k) {
    const double v = Number(path, b, k, "board.");
    if (v != std::floor(v)) ThrowError(path, "board." + k, "expected an integer");
    return static_cast<int>(v);
  };
  m.board.squares_x = integer("squares_x");
  m.board.squares_y = integer("squares_y");
  m.board.square_mm = Number(path, b, "square_mm", "board.");
  m.board.marker_mm = Number(path, b, "marker_mm", "board.");
  m.board.dictionary = integer("dictionary");
  const std::string problem = m.board.Check();
  if (!problem.empty()) ThrowError(path, "board", problem);
  const std::vector<double> K = Numbers(path, Field(path, j, "cam_K", ""), 9, "cam_K");
  Eigen::Matrix3d Km;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Km(r, c) = K[3 * r + c];
  const double w = Number(path, j, "width"), h = Number(path, j, "height");
  if (!(w >= 1 && h >= 1 && w == std::floor(w) && h == std::floor(h))) ThrowError(path, "width", "expected positive integer width and height");
  m.K = PinholeIntrinsics::FromK(Km, static_cast<int>(w), static_cast<int>(h));
  const std::string kp = m.K.Check();
  if (!kp.empty()) ThrowError(path, "cam_K", kp);
  const Json& views = Array(path, j, "views");
  for (size_t i = 0; i < views.size(); ++i) {
    const std::string wv = "views[" + std::to_string(i) + "].";
    BoardMeasurements::View v;
    v.T_base_flange = PoseFromJson(Field(path, views[i], "T_base_flange", wv), path, wv + "T_base_flange");
    if (views[i].contains("corners")) {
      const Json& c = views[i]["corners"];
      const Json& ids = Field(path, c, "ids", wv + "corners.");
      const Json& px = Field(path, c, "pixels", wv + "corners.");
      if (!ids.is_array() || !px.is_array() || ids.size() != px.size())
        ThrowError(path, wv + "corners", "expected arrays ids and pixels of the same length");
      ChessboardCorners cc;
      for (size_t k = 0; k < ids.size(); ++k) {
        if (!ids[k].is_number_integer() || ids[k].get<int>() < 0 || ids[k].get<int>() >= m.board.NumCorners())
          ThrowError(path, wv + "corners.ids", "not a corner id of the board");
        const std::vector<double> p = Numbers(path, px[k], 2, wv + "corners.pixels");
        cc.ids.push_back(ids[k].get<int>());
        cc.pixels.emplace_back(p[0], p[1]);
      }
      v.corners = cc;
    } else {
      const Json& im = Field(path, views[i], "image", wv);
      if (!im.is_string() || im.get<std::string>().empty()) ThrowError(path, wv + "image", "expected a path (or corners)");
      v.image = im.get<std::string>();
    }
    if (views[i].contains("reading_deg")) v.reading_rad = Number(path, views[i], "reading_deg", wv) * M_PI / 180.0;
    m.views.push_back(v);
  }
  return m;
}

std::string MeasurementFormat(const std::string& path) {
  Json j;
  try {
    j = Json::parse(ReadFileToString(path));
  } catch (const Json::exception& e) {
    ThrowError(path, "", std::string("not valid JSON: ") + e.what());
  }
  return j.is_object() && j.contains("format") && j["format"].is_string() ? j["format"].get<std::string>() : "";
}

void WriteBoardMeasurements(const std::string& path, const BoardMeasurements& m) {
  Json views = Json::array();
  for (const auto& v : m.views) {
    Json jv = {{"T_base_flange", PoseToJson(v.T_base_flange)}};
    if (v.corners) {
      Json px = Json::array();
      for (const Eigen::Vector2d& p : v.corners->pixels) px.push_back({p.x(), p.y()});
      jv["corners"] = {{"ids", v.corners->ids}, {"pixels", px}};
    } else {
      jv["image"] = v.image;
    }
    if (v.reading_rad) jv["reading_deg"] = *v.reading_rad * 180.0 / M_PI;
    views.push_back(jv);
  }
  const Eigen::Matrix3d K = m.K.K();
  Json k = Json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) k.push_back(K(r, c));
  Write(path, {{"format", "dlppf-board-views-1"},
               {"camera", m.camera},
               {"board",
                {{"squares_x", m.board.squares_x}, {"squares_y", m.board.squares_y}, {"square_mm", m.board.square_mm},
                 {"marker_mm", m.board.marker_mm}, {"dictionary", m.board.dictionary}}},
               {"cam_K", k},
               {"width", m.K.width},
               {"height", m.K.height},
               {"views", views}});
}

PlacementMeasurements ReadPlacementMeasurements(const std::string& path) {
  const Json j = Parse(path, "dlppf-placement-1");
  PlacementMeasurements m;
  const Json& model = Field(path, j, "model", "");
  if (!model.is_string() || model.get<std::string>().empty()) ThrowError(path, "model", "expected a path");
  m.model = model.get<std::string>();
  m.T_table_obj_nominal = PoseFromJson(Field(path, j, "T_table_obj_nominal", ""), path, "T_table_obj_nominal");
  const Json& views = Array(path, j, "views");
  for (size_t i = 0; i < views.size(); ++i) {
    const std::string w = "views[" + std::to_string(i) + "].";
    PlacementMeasurements::View v;
    v.T_base_flange = PoseFromJson(Field(path, views[i], "T_base_flange", w), path, w + "T_base_flange");
    v.reading_rad = Number(path, views[i], "reading_deg", w) * M_PI / 180.0;
    const Json& c = Field(path, views[i], "cloud", w);
    if (!c.is_string() || c.get<std::string>().empty()) ThrowError(path, w + "cloud", "expected a path");
    v.cloud = c.get<std::string>();
    m.views.push_back(v);
  }
  return m;
}

void WritePlacementMeasurements(const std::string& path, const PlacementMeasurements& m) {
  Json views = Json::array();
  for (const auto& v : m.views)
    views.push_back({{"T_base_flange", PoseToJson(v.T_base_flange)}, {"reading_deg", v.reading_rad * 180.0 / M_PI}, {"cloud", v.cloud}});
  Write(path, {{"format", "dlppf-placement-1"}, {"model", m.model}, {"T_table_obj_nominal", PoseToJson(m.T_table_obj_nominal)},
               {"views", views}});
}

void WritePivotResult(const std::string& path, const PivotResult& r) {
  Json j = Result("pivot", r.stats);
  j["t_flange_tip_mm"] = VecJson(r.t_flange_tip);
  j["p_base_pivot_mm"] = VecJson(r.p_base_pivot);
  j["sigma_t_flange_tip_mm"] = VecJson(r.sigma_tip_mm);
  j["sigma_p_base_pivot_mm"] = VecJson(r.sigma_pivot_mm);
  j["linear_t_flange_tip_mm"] = VecJson(r.linear_t_flange_tip);
  j["covariance_t_flange_tip_mm2"] = MatrixJson(r.covariance_tip);
  Write(path, j);
}

void WriteTurntableResult(const std::string& path, const TurntableResult& r) {
  Json j = Result("turntable", r.stats);
  j["T_base_table"] = PoseToJson(r.T_base_table);
  j["encoder_offset_deg"] = r.encoder_offset_rad * 180.0 / M_PI;
  j["sigma_centre_mm"] = VecJson(r.sigma_centre_mm);
  j["sigma_axis_deg"] = r.sigma_axis_rad * 180.0 / M_PI;
  j["sigma_encoder_offset_deg"] = r.sigma_offset_rad * 180.0 / M_PI;
  j["linear_T_base_table"] = PoseToJson(r.linear_T_base_table);
  j["linear_encoder_offset_deg"] = r.linear_encoder_offset_rad * 180.0 / M_PI;
  j["covariance"] = MatrixJson(r.covariance);
  j["covariance_order"] = kTurntableCovarianceOrder;
  Write(path, j);
}

namespace {
Json OpencvJson(const std::vector<OpencvHandEye>& o, const std::string& key) {
  Json a = Json::array();
  for (const OpencvHandEye& e : o) a.push_back({{"method", e.method}, {key, PoseToJson(e.T)}, {"reprojection_rms_px", e.reprojection_rms_px}});
  return a;
}
}  // namespace

void WriteHandEyeResult(const std::string& path, const HandEyeResult& r) {
  Json j = Result("hand-eye", r.stats);
  j["T_flange_cam"] = PoseToJson(r.T_flange_cam);
  j["T_base_board"] = PoseToJson(r.T_base_board);
  j["sigma_rotation_deg"] = VecJson(r.sigma_rotation_deg);
  j["sigma_translation_mm"] = VecJson(r.sigma_translation_mm);
  j["covariance"] = MatrixJson(r.covariance);
  j["covariance_order"] = kPoseCovarianceOrder;
  j["opencv"] = OpencvJson(r.opencv, "T_flange_cam");
  Write(path, j);
}

void WriteTopCameraResult(const std::string& path, const TopCameraResult& r) {
  Json j = Result("top-camera", r.stats);
  j["T_base_cam"] = PoseToJson(r.T_base_cam);
  j["T_flange_board"] = PoseToJson(r.T_flange_board);
  j["sigma_rotation_deg"] = VecJson(r.sigma_rotation_deg);
  j["sigma_translation_mm"] = VecJson(r.sigma_translation_mm);
  j["covariance"] = MatrixJson(r.covariance);
  j["covariance_order"] = kPoseCovarianceOrder;
  j["opencv"] = OpencvJson(r.opencv, "T_base_cam");
  Write(path, j);
}

void WritePlacementResult(const std::string& path, const PlacementResult& r) {
  Json j = Result("placement", r.stats);
  j["T_table_obj"] = PoseToJson(r.T_table_obj);
  j["sigma_rotation_deg"] = VecJson(r.sigma_rotation_deg);
  j["sigma_translation_mm"] = VecJson(r.sigma_translation_mm);
  j["covariance"] = MatrixJson(r.covariance);
  j["covariance_measurement"] = MatrixJson(r.covariance_measurement);
  j["covariance_order"] = kPoseCovarianceOrder;
  j["d_upstream"] = MatrixJson(r.d_upstream);
  j["d_upstream_columns"] = "hand-eye (omega, dt), then turntable (dc, alpha, beta, d_offset)";
  Write(path, j);
}

Eigen::Vector3d ReadPivotTip(const std::string& path) {
  const Json j = ResultOf(path, "pivot");
  return Vec3(path, Field(path, j, "t_flange_tip_mm", ""), "t_flange_tip_mm");
}

void ReadTurntableCalibration(const std::string& path, Pose* T_base_table, double* offset) {
  const Json j = ResultOf(path, "turntable");
  *T_base_table = PoseFromJson(Field(path, j, "T_base_table", ""), path, "T_base_table");
  *offset = Number(path, j, "encoder_offset_deg") * M_PI / 180.0;
}

Pose ReadHandEyeCalibration(const std::string& path) {
  const Json j = ResultOf(path, "hand-eye");
  return PoseFromJson(Field(path, j, "T_flange_cam", ""), path, "T_flange_cam");
}

Pose ReadTopCameraCalibration(const std::string& path) {
  const Json j = ResultOf(path, "top-camera");
  return PoseFromJson(Field(path, j, "T_base_cam", ""), path, "T_base_cam");
}

Pose ReadPlacementCalibration(const std::string& path) {
  const Json j = ResultOf(path, "placement");
  return PoseFromJson(Field(path, j, "T_table_obj", ""), path, "T_table_obj");
}

Eigen::Matrix3d ReadPivotTipCovariance(const std::string& path) {
  return MatrixFrom(path, ResultOf(path, "pivot"), "covariance_t_flange_tip_mm2", 3, 3);
}

Matrix6d ReadCalibrationCovariance(const std::string& path, const std::string& kind) {
  return MatrixFrom(path, ResultOf(path, kind), "covariance", 6, 6);
}

PlacementResult ReadPlacementResult(const std::string& path) {
  const Json j = ResultOf(path, "placement");
  PlacementResult r;
  r.T_table_obj = PoseFromJson(Field(path, j, "T_table_obj", ""), path, "T_table_obj");
  r.covariance = MatrixFrom(path, j, "covariance", 6, 6);
  r.covariance_measurement = MatrixFrom(path, j, "covariance_measurement", 6, 6);
  r.d_upstream = MatrixFrom(path, j, "d_upstream", 6, 12);
  r.sigma_rotation_deg = SigmaRotationDeg(r.covariance);
  r.sigma_translation_mm = SigmaTranslationMm(r.covariance);
  return r;
}

}  // namespace dlppf
