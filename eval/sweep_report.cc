// The sweep's reports: per-sample scores against the calibrated GT (the paper's) and the simulator's
// true GT, the paper's Tables 3, 4 and 5 with its published rows beside ours, the ablations, the
// distance curve's data, the estimator and detector comparisons, the worst cases with overlays, and
// summary.json. Figures are drawn by tools/python (python3 -m dlppf.plots sweep DIR) from the CSVs.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <numeric>
#include <set>
#include <thread>

#include "calibration/calibration.h"
#include "datasets/bop.h"
#include "datasets/bop_images.h"
#include "datasets/objects/catalogue.h"
#include "datasets/objects/object_set.h"
#include "eval/metrics.h"
#include "eval/sweep_internal.h"
#include "src/core/error.h"
#include "src/core/provenance.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"
#include "src/pipeline/working_distance.h"

namespace dlppf {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

// Le et al., Tables 3, 4 and 5 (per object Teapot .. Phone, then Average), as published; NaN: "-"
// (the method found no pose).
constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
struct PaperRow {
  const char* label;
  const char* ours;  // the configuration it compares with
  double v[10];
};
const PaperRow kTable3_5cm5deg[] = {
    {"Vidal et al. [22] (1.0m)", "vidal_1000", {2.67, 36.0, kNone, 39.0, kNone, 0.33, 51.67, 27.0, kNone, 17.41}},
    {"Vidal et al. [22] (0.85m)", "vidal_850", {7.00, 7.67, 0.33, 70.67, kNone, 10.0, 100, 46.67, 4.00, 35.37}},
    {"Proposed method (0.2m)", "proposed_200", {99.67, 100, 99.3, 99.0, 86.0, 100, 100, 98.0, 94.3, 97.37}}};
const PaperRow kTable3_add[] = {
    {"Vidal et al. [22] (1.0m)", "vidal_1000", {4.67, 93.67, kNone, 56.33, kNone, 2.67, 77.67, 55.33, 15.0, 33.93}},
    {"Vidal et al. [22] (0.85m)", "vidal_850", {7.67, 100, 1.33, 62.0, 0.33, 33.67, 100, 88.0, 29.0, 46.89}},
    {"Proposed method (0.2m)", "proposed_200", {100, 100, 100, 99.0, 97.33, 100, 100, 98.0, 100, 99.37}}};
const PaperRow kTable4 = {"Proposed method (0.2m)", "proposed_200", {85.0, 67.0, 91.3, 99.0, 50.3, 99.6, 99.3, 98.0, 70.7, 84.47}};
const PaperRow kTable5[] = {
    {"Vidal et al. [22] (ms)", "vidal_1000", {1044, 1315, 933, 2394, 831, 1220, 3018, 1257, 1322, 1482}},
    {"Proposed method (ms)", "proposed_200", {757, 848, 657, 731, 614, 682, 788, 1150, 760, 776}}};

// One configuration's score on one sample.
struct Scored {
  const SweepSample* s = nullptr;
  const SweepResult* r = nullptr;
  bool estimated = false;
  double te = 0, re = 0, add = 0;              // vs calibrated GT (mm, deg, mm)
  Eigen::Vector3d t_axis = Eigen::Vector3d::Zero(), r_axis = Eigen::Vector3d::Zero();
  bool p5 = false, p3 = false, padd = false;   // 5cm5deg, 3cm3deg, ADD(-S) < 0.1 d
  bool p5s = false, p3s = false;               // n cm n deg modulo the object's symmetries (BOP's S_M)
  double te_true = 0, re_true = 0;
  bool p5_true = false, p3_true = false, padd_true = false;
};

double Percent(size_t n, size_t d) { return d ? 100.0 * n / d : kNone; }
std::string Cell(double v, int prec = 1) {
  if (std::isnan(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof(b), "%.*f", prec, v);
  return b;
}
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return kNone;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}
double Mean(const std::vector<double>& v) {
  return v.empty() ? kNone : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}

double IoU(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  const double x0 = std::max(a[0], b[0]), y0 = std::max(a[1], b[1]);
  const double x1 = std::min(a[0] + a[2], b[0] + b[2]), y1 = std::min(a[1] + a[3], b[1] + b[3]);
  const double inter = std::max(0.0, x1 - x0) * std::max(0.0, y1 - y0);
  const double uni = a[2] * a[3] + b[2] * b[3] - inter;
  return uni > 0 ? inter / uni : 0.0;
}

// The configurations whose failures the report shows.
constexpr const char* kFailureConfigs[] = {"proposed_200", "vidal_1000", "vidal_850"};

class Writer {
 public:
  explicit Writer(const SweepReportInput& in) : in_(in), dir_(in.options->out_dir) {
    stamp_ = "Made by `" + (in.options->command.empty() ? std::string("dlppf sweep") : in.options->command) +
             "` · config `" + in.config->path + "` (hash " + in.config->hash + ") · git " + GitRevision() + " · " +
             TodayUtc() + (in.options->quick ? " · quick mode" : " · full protocol");
    for (int obj : in.config->objects) {
      const CatalogueEntry& e = ObjectSet::Get(in.config->object_set).Lookup(obj);
      names_[obj] = e.display_name;
      symmetric_[obj] = !e.symmetries_discrete.empty() || !e.symmetries_continuous.empty();
    }
    const ModelsInfo info = ReadModelsInfo((fs::path(in.models_dir) / "models_info.json").string());
    for (int obj : in.config->objects) {
      diameter_[obj] = info.at(obj).diameter;
      char name[32];
      std::snprintf(name, sizeof(name), "obj_%06d.ply", obj);
      syms_[obj] = GetSymmetryTransformations(info.at(obj), 0.05);
      const TriangleMesh mesh = ReadPly((fs::path(in.models_dir).parent_path() / "models_eval" / name).string());
      std::vector<Eigen::Vector3d> pts;
      for (const Eigen::Vector3f& v : mesh.vertices) pts.push_back(v.cast<double>());
      points_.emplace(obj, std::make_unique<ModelPoints>(std::move(pts)));
    }
    for (const SweepConfiguration* c : in.active) Score(*c);
  }

  std::vector<std::string> WriteAll() {
    for (const SweepConfiguration* c : in_.active) WriteResults(*c);
    WriteTable3();
    WriteTable4();
    WriteTable5();
    WriteAblations();
    WriteEstimators();
    WriteDetectors();
    WriteFailures();
    WriteSummary();
    return files_;
  }

  // The views the failure report draws on: per overlaid configuration and object, its worst sample's
  // eye-in-hand view when the target was located.
  std::vector<SweepViewKey> FailureViews() const {
    std::vector<SweepViewKey> keys;
    for (const char* cname : kFailureConfigs) {
      if (!Has(cname)) continue;
      for (int obj : in_.config->objects) {
        const std::vector<const Scored*> rows = Worst(cname, obj);
        if (!rows.empty() && rows[0]->r->located) keys.push_back({rows[0]->s->index, cname});
      }
    }
    return keys;
  }

 private:
  Pose GtCalibrated(const SweepSample& s) const {
    return TableToBase(in_.calibration.T_base_table, s.reading_rad, in_.calibration.encoder_offset_rad) *
           in_.gt.at(s.obj).T_table_obj_calibrated;
  }

  void Score(const SweepConfiguration& c) {
    std::vector<Scored>& rows = scored_[c.name];
    for (const SweepSample& s : in_.samples) {
      const auto it = s.results.find(c.name);
      if (it == s.results.end()) continue;
      Scored x;
      x.s = &s;
      x.r = &it->second;
      x.estimated = it->second.estimated;
      if (x.estimated) {
        const Pose& T = it->second.T_base_obj;
        const Pose G = GtCalibrated(s);
        const double d = diameter_.at(s.obj);
        x.te = TranslationErrorMm(T.translation(), G.translation());
        x.re = RotationErrorDeg(T.linear(), G.linear());
        x.t_axis = TranslationErrorPerAxisMm(T, G);
        x.r_axis = RotationErrorPerAxisDeg(T, G);
        x.add = AddOrAdds(T, G, *points_.at(s.obj), symmetric_.at(s.obj));
        x.p5 = CmDegCorrect(T, G, 5, 5);
        x.p3 = CmDegCorrect(T, G, 3, 3);
        for (const Pose& S : syms_.at(s.obj)) {
          x.p5s |= CmDegCorrect(T, G * S, 5, 5);
          x.p3s |= CmDegCorrect(T, G * S, 3, 3);
        }
        x.padd = x.add < 0.1 * d;
        x.te_true = TranslationErrorMm(T.translation(), s.T_base_obj_true.translation());
        x.re_true = RotationErrorDeg(T.linear(), s.T_base_obj_true.linear());
        x.p5_true = CmDegCorrect(T, s.T_base_obj_true, 5, 5);
        x.p3_true = CmDegCorrect(T, s.T_base_obj_true, 3, 3);
        x.padd_true = AddOrAdds(T, s.T_base_obj_true, *points_.at(s.obj), symmetric_.at(s.obj)) < 0.1 * d;
      }
      rows.push_back(x);
    }
  }

  void Write(const std::string& rel, const std::string& text) {
    const fs::path p = fs::path(dir_) / rel;
    MakeDirectories(p.parent_path().string());
    WriteFileAtomic(p.string(), text);
    files_.push_back(rel);
  }

  // Recall (%) of a pass flag per object (config order of objects) and the mean over objects.
  std::vector<double> PerObject(const std::string& config, bool Scored::*flag) const {
    std::vector<double> out;
    const auto it = scored_.find(config);
    for (int obj : in_.config->objects) {
      size_t n = 0, k = 0;
      if (it != scored_.end())
        for (const Scored& x : it->second)
          if (x.s->obj == obj) {
            ++n;
            k += x.*flag;
          }
      out.push_back(Percent(k, n));
    }
    std::vector<double> valid;
    for (double v : out)
      if (!std::isnan(v)) valid.push_back(v);
    out.push_back(valid.size() == in_.config->objects.size() ? Mean(valid) : kNone);
    return out;
  }
  std::vector<double> MsPerObject(const std::string& config, double SweepResult::*field, bool median = false) const {
    std::vector<double> out, all;
    const auto it = scored_.find(config);
    for (int obj : in_.config->objects) {
      std::vector<double> v;
      if (it != scored_.end())
        for (const Scored& x : it->second)
          if (x.s->obj == obj && x.r->located) v.push_back(x.r->*field);
      out.push_back(median ? Quantile(v, 0.5) : Mean(v));
    }
    std::vector<double> valid;
    for (double v : out)
      if (!std::isnan(v)) valid.push_back(v);
    out.push_back(valid.size() == in_.config->objects.size() ? Mean(valid) : kNone);
    return out;
  }
  bool Has(const std::string& config) const { return scored_.count(config) > 0; }
  // The three samples of `obj` with the largest ADD(-S) error under `config` (no pose: first).
  std::vector<const Scored*> Worst(const std::string& config, int obj) const {
    std::vector<const Scored*> rows;
    for (const Scored& x : scored_.at(config))
      if (x.s->obj == obj) rows.push_back(&x);
    std::stable_sort(rows.begin(), rows.end(), [](const Scored* a, const Scored* b) {
      if (a->estimated != b->estimated) return !a->estimated;
      return a->add > b->add;
    });
    rows.resize(std::min<size_t>(3, rows.size()));
    return rows;
  }
  size_t Count(const std::string& config) const { return Has(config) ? scored_.at(config).size() : 0; }
  // The working distance (mm) the active distance chooses per object and the mean over objects: the
  // `"distance_mm": "auto"` configurations' moves (computed from models_info's diameters, as the pipeline
  // does).
  std::vector<double> AutoDistances() const {
    const ActiveDistanceOptions o = AutoDistanceOptions(*in_.config);
    std::vector<double> out;
    for (int obj : in_.config->objects) out.push_back(ActiveWorkingDistance(diameter_.at(obj), o).distance_mm);
    out.push_back(Mean(out));
    return out;
  }

  std::string Header() const {
    std::string h = "| |";
    std::string rule = "|---|";
    for (int obj : in_.config->objects) {
      h += " " + names_.at(obj) + " |";
      rule += "---:|";
    }
    return h + " Average |\n" + rule + "---:|\n";
  }
  // The paper's row, restricted to the objects of this sweep (its Average is the paper's own).
  std::string PaperLine(const PaperRow& row, int prec = 2) const {
    std::string l = std::string("| paper: ") + row.label + " |";
    const ObjectSet& set = ObjectSet::Get(in_.config->object_set);
    for (int obj : in_.config->objects) {
      const int paper = set.PaperCounterpart(obj);
      l += " " + Cell(paper ? row.v[paper - 1] : std::nan(""), prec) + " |";
    }
    return l + " " + Cell(row.v[9], prec) + " |\n";
  }
  // "ours: `config` what (n=samples)" and the values.
  std::string OursLine(const std::string& config, const std::vector<double>& v, int prec = 1,
                       const std::string& what = "") const {
    std::string l = "| ours: `" + config + "`" + (what.empty() ? "" : " " + what) + " (n=" + std::to_string(Count(config)) + ") |";
    for (double x : v) l += " " + Cell(x, prec) + " |";
    return l + "\n";
  }

  void WriteResults(const SweepConfiguration& c) {
    std::string csv = "# " + stamp_ + "\n";
    csv +=
        "obj_id,step,rep,located,estimated,te_mm,re_deg,te_x_mm,te_y_mm,te_z_mm,re_x_deg,re_y_deg,re_z_deg,add_mm,"
        "pass_5cm5deg,pass_3cm3deg,pass_add,te_true_mm,re_true_deg,pass_5cm5deg_true,pass_3cm3deg_true,pass_add_true,"
        "pass_5cm5deg_sym,pass_3cm3deg_sym,score,kept_points,error\n";
    std::string tcsv = "# " + stamp_ + "\nobj_id,step,rep,detect_ms,mapping_ms,capture_ms,removal_ms,ppf_ms,total_ms\n";
    char b[1024];
    for (const Scored& x : scored_.at(c.name)) {
      std::string err = x.r->error;
      std::replace(err.begin(), err.end(), ',', ';');
      std::replace(err.begin(), err.end(), '"', '\'');
      std::snprintf(b, sizeof(b),
                    "%d,%d,%d,%d,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%d,%.4f,%.4f,%d,%d,%d,%d,%d,%.5f,%zu,%s\n",
                    x.s->obj, x.s->step, x.s->rep, x.r->located, x.estimated, x.te, x.re, x.t_axis.x(), x.t_axis.y(),
                    x.t_axis.z(), x.r_axis.x(), x.r_axis.y(), x.r_axis.z(), x.add, x.p5, x.p3, x.padd, x.te_true,
                    x.re_true, x.p5_true, x.p3_true, x.padd_true, x.p5s, x.p3s, x.r->score, x.r->kept_points, err.c_str());
      csv += b;
      std::snprintf(b, sizeof(b), "%d,%d,%d,%.2f,%.3f,%.2f,%.2f,%.2f,%.2f\n", x.s->obj, x.s->step, x.s->rep,
                    x.r->detect_ms, x.r->mapping_ms, x.r->capture_ms, x.r->removal_ms, x.r->ppf_ms, x.r->total_ms);
      tcsv += b;
    }
    Write("results/" + c.name + ".csv", csv);
    Write("timings/" + c.name + ".csv", tcsv);
  }

  void WriteTable3() {
    std::string md = "# Table 3: pose estimation accuracy per object (5cm5deg and ADD, %)\n\n" + stamp_ + "\n\n";
    md += "Ours: the sweep on the simulated rig, scored against the calibrated GT (as the paper does: the turntable's\n"
          "calibrated axis and encoder reading x the target's placement calibrated from eye-in-hand views). ADD for\n"
          "objects without a symmetry annotation, ADD-S for the others (threshold 10 % of the diameter); \"mod symmetry\":\n"
          "5cm5deg against the nearest symmetric equivalent of the GT (the symmetries of models_info.json). The paper's\n"
          "rows are quoted from its Table 3 (2700 detections per method on the real rig); \"-\" = no pose found.\n\n";
    for (int m = 0; m < 2; ++m) {
      md += m == 0 ? "## 5cm5deg\n\n" : "\n## ADD\n\n";
      md += Header();
      const PaperRow* rows = m == 0 ? kTable3_5cm5deg : kTable3_add;
      for (int i = 0; i < 3; ++i) {
        md += PaperLine(rows[i]);
        if (Has(rows[i].ours)) md += OursLine(rows[i].ours, PerObject(rows[i].ours, m == 0 ? &Scored::p5 : &Scored::padd));
        if (Has(rows[i].ours) && m == 0)
          md += OursLine(rows[i].ours, PerObject(rows[i].ours, &Scored::p5s), 1, "mod symmetry");
      }
      // Beyond the paper (its future work #1): the move to a distance chosen from the class's size.
      if (Has("proposed_auto")) {
        if (m == 0) md += OursLine("proposed_auto", AutoDistances(), 0, "working distance mm");
        md += OursLine("proposed_auto", PerObject("proposed_auto", m == 0 ? &Scored::p5 : &Scored::padd));
        if (m == 0) md += OursLine("proposed_auto", PerObject("proposed_auto", &Scored::p5s), 1, "mod symmetry");
      }
    }
    md += "\n## Against the simulator's true GT (what calibration hides)\n\n" + Header();
    for (const char* c : {"vidal_1000", "vidal_850", "proposed_200", "proposed_auto"}) {
      if (!Has(c)) continue;
      md += OursLine(c, PerObject(c, &Scored::p5_true), 1, "5cm5deg true");
      md += OursLine(c, PerObject(c, &Scored::padd_true), 1, "ADD true");
    }
    md += "\n## GT error: calibrated GT vs true GT of the target, per object\n\n";
    md += "| object | samples | te mean mm | te p90 mm | te max mm | re mean deg | re p90 deg | re max deg |\n"
          "|---|---:|---:|---:|---:|---:|---:|---:|\n";
    for (int obj : in_.config->objects) {
      std::vector<double> te, re;
      for (const SweepSample& s : in_.samples) {
        if (s.obj != obj) continue;
        const PoseError e = ComparePoses(GtCalibrated(s), s.T_base_obj_true);
        te.push_back(e.translation_mm);
        re.push_back(e.rotation_deg);
      }
      gt_error_[obj] = {Mean(te), Quantile(te, 0.9), Quantile(te, 1.0), Mean(re), Quantile(re, 0.9), Quantile(re, 1.0)};
      md += "| " + names_.at(obj) + " | " + std::to_string(te.size());
      for (double v : gt_error_[obj]) md += " | " + Cell(v, 2);
      md += " |\n";
    }
    Write("table3.md", md);
  }

  void WriteTable4() {
    std::string md = "# Table 4: pose estimation accuracy at 0.2 m, 3cm3deg (%)\n\n" + stamp_ + "\n\n" + Header();
    md += PaperLine(kTable4);
    for (const char* c : {"proposed_200", "oracle_200", "vidal_850", "vidal_1000", "proposed_auto"})
      if (Has(c)) md += OursLine(c, PerObject(c, &Scored::p3));
    if (Has("proposed_200")) md += OursLine("proposed_200", PerObject("proposed_200", &Scored::p3s), 1, "mod symmetry");
    if (Has("proposed_200")) md += OursLine("proposed_200", PerObject("proposed_200", &Scored::p3_true), 1, "true GT");
    Write("table4.md", md);
  }

  void WriteTable5() {
    std::string md = "# Table 5: run-time per object (ms)\n\n" + stamp_ + "\n\n";
    md += "The paper times PPF without the move (Vidal et al. at 1.0 m, whole scene) and with it (after the point-cloud\n"
          "removal, 0.2 m). Ours: the mean over the sweep's samples on this machine (" +
          std::to_string(std::thread::hardware_concurrency()) +
          " hardware threads; one sample per worker thread), PPF alone and the whole vision part of a query\n"
          "(detection + eq. 2 mapping + cloud removal + PPF; the simulated capture and move are not counted).\n\n";
    md += Header();
    md += PaperLine(kTable5[0], 0);
    md += PaperLine(kTable5[1], 0);
    std::vector<double> vidal, prop;
    if (Has("vidal_1000")) md += OursLine("vidal_1000", vidal = MsPerObject("vidal_1000", &SweepResult::ppf_ms), 0, "PPF");
    if (Has("proposed_200")) {
      md += OursLine("proposed_200", prop = MsPerObject("proposed_200", &SweepResult::ppf_ms), 0, "PPF");
      md += OursLine("proposed_200", MsPerObject("proposed_200", &SweepResult::detect_ms), 1, "detection");
      md += OursLine("proposed_200", MsPerObject("proposed_200", &SweepResult::mapping_ms), 2, "mapping (eq. 2)");
      md += OursLine("proposed_200", MsPerObject("proposed_200", &SweepResult::removal_ms), 1, "cloud removal");
      md += OursLine("proposed_200", MsPerObject("proposed_200", &SweepResult::total_ms), 0, "total");
    }
    if (Has("proposed_auto")) {
      md += OursLine("proposed_auto", MsPerObject("proposed_auto", &SweepResult::ppf_ms), 0, "PPF");
      md += OursLine("proposed_auto", MsPerObject("proposed_auto", &SweepResult::total_ms), 0, "total");
    }
    if (!vidal.empty() && !prop.empty()) {
      std::vector<double> imp;
      for (size_t i = 0; i < vidal.size(); ++i) imp.push_back(100.0 * (1.0 - prop[i] / vidal[i]));
      std::string ours = "| ours: improvement of PPF (1 - `proposed_200` / `vidal_1000`, %) |";
      for (double x : imp) ours += " " + Cell(x, 1) + " |";
      md += ours + "\n";
      std::string l = "| paper: improvement (%) |";
      for (int obj : in_.config->objects) l += " " + Cell(100.0 * (1.0 - kTable5[1].v[obj - 1] / kTable5[0].v[obj - 1]), 1) + " |";
      md += l + " 47.6 |\n";
      improvement_ = imp;
    }
    Write("table5.md", md);
  }

  void WriteAblations() {
    std::string md = "# Ablations: what the move, the crop and the detector each contribute\n\n" + stamp_ + "\n\n";
    md += "Average over objects (%), the share of samples where Step 4 located the target, and medians of the PPF\n"
          "time and of the points PPF got. `crop_1000`: the detector's crop at 1.0 m without the move;\n"
          "`move_200_nocrop`: the move to 0.2 m without the crop; `oracle_200`: the GT box instead of the detector.\n"
          "The baseline (`vidal_*`, estimator `ppf-scene`) keeps the support planes, as Vidal et al. match the whole\n"
          "range image; `vidal_1000_planes` removes the capture's largest planes first (RANSAC, `crop: planes`);\n"
          "`vidal_1000_cropopts`: the whole scene with the crop's PPF settings (`ppf`: one peak per reference\n"
          "point, 32 clusters).\n\n";
    md += "| configuration | samples | located % | 5cm5deg | 5cm5deg mod sym. | 3cm3deg | ADD | PPF ms (median) | points (median) |\n"
          "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const SweepConfiguration* c : in_.active) {
      if (c->group != "main" && c->group != "ablation") continue;
      md += AblationLine(c->name);
    }
    md += "\n## 5cm5deg per object\n\n" + Header();
    for (const SweepConfiguration* c : in_.active)
      if (c->group == "main" || c->group == "ablation") md += OursLine(c->name, PerObject(c->name, &Scored::p5));
    md += "\n## ADD per object\n\n" + Header();
    for (const SweepConfiguration* c : in_.active)
      if (c->group == "main" || c->group == "ablation") md += OursLine(c->name, PerObject(c->name, &Scored::padd));
    // The working-distance curve (drawn by dlppf.plots as distance_curve.png).
    std::string csv = "# " + stamp_ + "\ndistance_mm,samples,located_pct,pass_5cm5deg_pct,pass_3cm3deg_pct,pass_add_pct,ppf_ms_median,total_ms_median,points_median\n";
    std::string table;
    for (const SweepConfiguration* c : in_.active) {
      if (c->group != "curve") continue;
      const CurveRow r = Curve(c->name);
      char b[256];
      std::snprintf(b, sizeof(b), "%.0f,%zu,%.2f,%.2f,%.2f,%.2f,%.1f,%.1f,%.0f\n", c->distance_mm, Count(c->name), r.located,
                    r.p5, r.p3, r.add, r.ppf, r.total, r.points);
      csv += b;
      curve_.push_back({c->distance_mm, r});
      std::snprintf(b, sizeof(b), "| %.0f | %zu | %.1f | %.1f | %.1f | %.1f | %.0f | %.0f | %.0f |\n", c->distance_mm, Count(c->name),
                    r.located, r.p5, r.p3, r.add, r.ppf, r.total, r.points);
      table += b;
    }
    // The active working distance beside the curve: one distance per class, at their mean.
    for (const SweepConfiguration* c : in_.active) {
      if (!c->auto_distance || table.empty()) continue;
      const CurveRow r = Curve(c->name);
      const std::vector<double> d = AutoDistances();
      const auto [lo, hi] = std::minmax_element(d.begin(), d.end() - 1);
      char b[320];
      std::snprintf(b, sizeof(b), "| `%s`: per class, %.0f-%.0f (mean %.0f) | %zu | %.1f | %.1f | %.1f | %.1f | %.0f | %.0f | %.0f |\n",
                    c->name.c_str(), *lo, *hi, d.back(), Count(c->name), r.located, r.p5, r.p3, r.add, r.ppf, r.total, r.points);
      table += b;
    }
    if (!table.empty()) {
      md += "\n## Working distance (the proposed pipeline, the move to each distance; distance_curve.png)\n\n";
      md += "| distance mm | samples | located % | 5cm5deg | 3cm3deg | ADD | PPF ms (median) | total ms (median) | points (median) |\n"
            "|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n" + table;
      Write("distance_curve.csv", csv);
    }
    if (!in_.skipped.empty()) {
      md += "\nSkipped:\n\n";
      for (const std::string& s : in_.skipped) md += "- " + s + "\n";
    }
    Write("ablations.md", md);
  }

  struct CurveRow {
    double located = 0, p5 = 0, p3 = 0, add = 0, ppf = 0, total = 0, points = 0;
  };
  CurveRow Curve(const std::string& name) const {
    CurveRow r;
    const std::vector<Scored>& rows = scored_.at(name);
    size_t loc = 0, p5 = 0, p3 = 0, add = 0;
    std::vector<double> ppf, total, pts;
    for (const Scored& x : rows) {
      loc += x.r->located;
      p5 += x.p5;
      p3 += x.p3;
      add += x.padd;
      if (x.r->located) {
        ppf.push_back(x.r->ppf_ms);
        total.push_back(x.r->total_ms);
        pts.push_back(static_cast<double>(x.r->kept_points));
      }
    }
    r.located = Percent(loc, rows.size());
    r.p5 = Percent(p5, rows.size());
    r.p3 = Percent(p3, rows.size());
    r.add = Percent(add, rows.size());
    r.ppf = Quantile(ppf, 0.5);
    r.total = Quantile(total, 0.5);
    r.points = Quantile(pts, 0.5);
    return r;
  }
  std::string AblationLine(const std::string& name) const {
    const CurveRow r = Curve(name);
    const double p5 = PerObject(name, &Scored::p5).back(), p3 = PerObject(name, &Scored::p3).back(),
                 add = PerObject(name, &Scored::padd).back(), p5s = PerObject(name, &Scored::p5s).back();
    return "| `" + name + "` | " + std::to_string(Count(name)) + " | " + Cell(r.located) + " | " + Cell(p5) + " | " + Cell(p5s) +
           " | " + Cell(p3) +
           " | " + Cell(add) + " | " + Cell(r.ppf, 0) + " | " + Cell(r.points, 0) + " |\n";
  }

  void WriteEstimators() {
    std::string md = "# Pose estimators on the same captures\n\n" + stamp_ + "\n\n";
    md += "Each method gets exactly the cloud the named configuration's PPF got (same capture, same crop). Recall over\n"
          "all its samples (%), the estimator's time per sample.\n\n";
    md += "| method | on | samples | 5cm5deg | 3cm3deg | ADD | median ms | p90 ms |\n|---|---|---:|---:|---:|---:|---:|---:|\n";
    bool any = false;
    for (const SweepConfiguration* c : in_.active) {
      if (c->group != "estimators") continue;
      any = true;
      const std::vector<Scored>& rows = scored_.at(c->name);
      size_t p5 = 0, p3 = 0, add = 0;
      std::vector<double> ms;
      for (const Scored& x : rows) {
        p5 += x.p5;
        p3 += x.p3;
        add += x.padd;
        if (x.r->located) ms.push_back(x.r->ppf_ms);
      }
      const std::string on = c->name.substr(c->name.find('@') + 1);
      estimators_.push_back({c->estimator, on, Percent(p5, rows.size()), Percent(add, rows.size()), Quantile(ms, 0.5), Quantile(ms, 0.9)});
      md += "| " + c->estimator + " | `" + on + "` | " + std::to_string(rows.size()) + " | " + Cell(Percent(p5, rows.size())) +
            " | " + Cell(Percent(p3, rows.size())) + " | " + Cell(Percent(add, rows.size())) + " | " + Cell(Quantile(ms, 0.5), 0) +
            " | " + Cell(Quantile(ms, 0.9), 0) + " |\n";
    }
    if (any) Write("estimators.md", md);
  }

  // AP50 (COCO's 101-point interpolation) of one detector over the sweep's top views, per class then
  // averaged; class accuracy: of the visible targets some detection overlaps (IoU >= 0.5), the share
  // whose best-overlapping detection has the right class.
  void WriteDetectors() {
    std::set<std::string> detectors;
    for (const SweepSample& s : in_.samples)
      for (const auto& [name, boxes] : s.detections) detectors.insert(name);
    std::string md = "# 2D detectors on the sweep's top views\n\n" + stamp_ + "\n\n";
    if (detectors.empty()) md += "No configuration ran a detector (the targets were located by their GT boxes).\n\n";
    md += "Every visible object of every top view (1280x960) is a GT box (its visible mask's box); AP50 by COCO's rule\n"
          "(101-point interpolation, per class, then the mean), class accuracy over the GT boxes some detection\n"
          "overlaps with IoU >= 0.5, ms per image measured in the sweep (C++; a detections file carries its own).\n\n";
    md += "| detector | images | GT boxes | AP50 | recall@0.5 | class accuracy | ms per image (median) |\n|---|---:|---:|---:|---:|---:|---:|\n";
    for (const std::string& det : detectors) {
      std::map<int, std::vector<std::pair<double, bool>>> by_class;  // score, tp
      std::map<int, size_t> gt_count;
      size_t images = 0, overlapped = 0, right_class = 0, found = 0, gts = 0;
      std::vector<double> ms;
      for (const SweepSample& s : in_.samples) {
        const auto it = s.detections.find(det);
        if (it == s.detections.end()) continue;
        ++images;
        ms.push_back(s.detect_ms.at(det));
        std::vector<const Detection2D*> g;
        for (const Detection2D& b : s.gt_boxes)
          if (b.score > 0) {
            g.push_back(&b);
            ++gt_count[b.category_id];
            ++gts;
          }
        std::vector<const Detection2D*> d;
        for (const Detection2D& b : it->second) d.push_back(&b);
        std::stable_sort(d.begin(), d.end(), [](const Detection2D* a, const Detection2D* b) { return a->score > b->score; });
        std::vector<bool> used(g.size(), false);
        for (const Detection2D* x : d) {
          int best = -1;
          double best_iou = 0.5;
          for (size_t k = 0; k < g.size(); ++k) {
            if (used[k] || g[k]->category_id != x->category_id) continue;
            const double iou = IoU(x->bbox, g[k]->bbox);
            if (iou >= best_iou) {
              best_iou = iou;
              best = static_cast<int>(k);
            }
          }
          if (best >= 0) used[best] = true;
          by_class[x->category_id].push_back({x->score, best >= 0});
        }
        for (size_t k = 0; k < g.size(); ++k) {
          found += used[k];
          double best_iou = 0.5;
          int cls = -1;
          for (const Detection2D* x : d) {
            const double iou = IoU(x->bbox, g[k]->bbox);
            if (iou >= best_iou) {
              best_iou = iou;
              cls = x->category_id;
            }
          }
          if (cls >= 0) {
            ++overlapped;
            right_class += cls == g[k]->category_id;
          }
        }
      }
      std::vector<double> aps;
      for (const auto& [cls, n] : gt_count) {
        std::vector<std::pair<double, bool>> v = by_class[cls];
        std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
        std::vector<double> prec, rec;
        size_t tp = 0;
        for (size_t i = 0; i < v.size(); ++i) {
          tp += v[i].second;
          prec.push_back(static_cast<double>(tp) / (i + 1));
          rec.push_back(static_cast<double>(tp) / n);
        }
        for (int i = static_cast<int>(prec.size()) - 2; i >= 0; --i) prec[i] = std::max(prec[i], prec[i + 1]);
        double ap = 0.0;
        for (int t = 0; t <= 100; ++t) {
          const double r = t / 100.0;
          const auto it = std::lower_bound(rec.begin(), rec.end(), r);
          if (it != rec.end()) ap += prec[it - rec.begin()];
        }
        aps.push_back(ap / 101.0);
      }
      const double ap50 = 100.0 * Mean(aps);
      detectors_.push_back({det, ap50, Percent(right_class, overlapped), Quantile(ms, 0.5), Percent(found, gts)});
      md += "| " + det + " | " + std::to_string(images) + " | " + std::to_string(gts) + " | " + Cell(ap50) + " | " +
            Cell(Percent(found, gts)) + " | " + Cell(Percent(right_class, overlapped)) + " | " + Cell(Quantile(ms, 0.5), 1) + " |\n";
    }
    md += "| oracle (GT boxes) | - | - | 100.0 | 100.0 | 100.0 | 0 |\n";
    Write("detectors.md", md);
  }

  // The worst samples per object of the paper's configurations, with an overlay of the worst: the model
  // at the estimate (red) and at the calibrated GT (green) on the eye-in-hand image.
  void WriteFailures() {
    std::string md = "# Failures: the worst samples per object\n\n" + stamp_ + "\n\n";
    md += "Per object and configuration, the three samples with the largest ADD(-S) error (no pose: first), against the\n"
          "calibrated GT. The overlay shows the worst one: the model's points at the estimate in red, at the GT in green,\n"
          "on the eye-in-hand colour image the configuration saw (re-rendered by the runner from the journal's seeds).\n\n";
    for (const char* cname : kFailureConfigs) {
      if (!Has(cname)) continue;
      md += std::string("## `") + cname + "`\n\n| object | step | rep | te mm | re deg | ADD mm | what failed | overlay |\n"
                                            "|---|---:|---:|---:|---:|---:|---|---|\n";
      for (int obj : in_.config->objects) {
        const std::vector<const Scored*> rows = Worst(cname, obj);
        for (size_t i = 0; i < rows.size(); ++i) {
          const Scored& x = *rows[i];
          std::string what = !x.estimated ? x.r->error : x.p5 ? "passes 5cm5deg" : x.te >= 50 ? "translation" : "rotation";
          std::replace(what.begin(), what.end(), '|', '/');
          std::string overlay;
          const auto view = in_.failure_views.find({x.s->index, cname});
          if (i == 0 && x.r->located && view != in_.failure_views.end()) {
            char rel[96];
            std::snprintf(rel, sizeof(rel), "failures/%s_obj%d.png", cname, obj);
            Overlay(x, view->second, rel);
            overlay = std::string("![](") + rel + ")";
          }
          md += "| " + names_.at(obj) + " | " + std::to_string(x.s->step) + " | " + std::to_string(x.s->rep) + " | " +
                (x.estimated ? Cell(x.te) : "-") + " | " + (x.estimated ? Cell(x.re) : "-") + " | " +
                (x.estimated ? Cell(x.add) : "-") + " | " + what + " | " + overlay + " |\n";
        }
      }
      md += "\n";
    }
    Write("failures.md", md);
  }

  void Overlay(const Scored& x, const SweepFailureView& view, const std::string& rel) {
    const PinholeIntrinsics& K = view.K;
    const Pose& T_base_cam = view.T_base_cam;
    RgbImage img = view.rgb;
    const std::vector<Eigen::Vector3d>& pts = points_.at(x.s->obj)->pts();
    auto draw = [&](const Pose& T_cam_obj, std::array<uint8_t, 3> col) {
      const size_t stride = std::max<size_t>(1, pts.size() / 3000);
      for (size_t i = 0; i < pts.size(); i += stride) {
        const Eigen::Vector3d p = T_cam_obj * pts[i];
        if (p.z() <= 1.0) continue;
        const Eigen::Vector2d uv = K.Project(p);
        const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx)
            if (img.Contains(u + dx, v + dy))
              for (int ch = 0; ch < 3; ++ch) img.at(u + dx, v + dy, ch) = col[ch];
      }
    };
    draw(T_base_cam.inverse() * GtCalibrated(*x.s), {40, 220, 40});
    if (x.estimated) draw(T_base_cam.inverse() * x.r->T_base_obj, {230, 30, 30});
    const fs::path p = fs::path(dir_) / rel;
    MakeDirectories(p.parent_path().string());
    WriteRgb(p.string(), img);
    files_.push_back(rel);
  }

  void WriteSummary() {
    Json j;
    j["stamp"] = stamp_;
    j["config"] = in_.config->path;
    j["config_hash"] = in_.config->hash;
    j["quick"] = in_.options->quick;
    j["calibration"] = in_.calibration.source;
    j["objects"] = in_.config->objects;
    Json names = Json::object();
    for (int obj : in_.config->objects) names[std::to_string(obj)] = names_.at(obj);
    j["object_names"] = names;
    Json cs = Json::object();
    auto arr = [](const std::vector<double>& v) {
      Json a = Json::array();
      for (double x : v) a.push_back(std::isnan(x) ? Json(nullptr) : Json(x));
      return a;
    };
    for (const SweepConfiguration* c : in_.active) {
      const CurveRow r = Curve(c->name);
      cs[c->name] = {{"group", c->group},
                     {"view", c->view},
                     // auto: the distance per object and their mean
                     {"distance_mm", c->auto_distance ? arr(AutoDistances()) : Json(c->distance_mm)},
                     {"locate", c->locate},
                     {"crop", c->crop},
                     {"estimator", c->estimator},
                     {"samples", Count(c->name)},
                     {"located_pct", r.located},
                     {"pass_5cm5deg_pct", arr(PerObject(c->name, &Scored::p5))},
                     {"pass_3cm3deg_pct", arr(PerObject(c->name, &Scored::p3))},
                     {"pass_add_pct", arr(PerObject(c->name, &Scored::padd))},
                     {"pass_5cm5deg_sym_pct", arr(PerObject(c->name, &Scored::p5s))},
                     {"pass_3cm3deg_sym_pct", arr(PerObject(c->name, &Scored::p3s))},
                     {"pass_5cm5deg_true_pct", arr(PerObject(c->name, &Scored::p5_true))},
                     {"pass_add_true_pct", arr(PerObject(c->name, &Scored::padd_true))},
                     {"ppf_ms_mean", arr(MsPerObject(c->name, &SweepResult::ppf_ms))},
                     {"total_ms_mean", arr(MsPerObject(c->name, &SweepResult::total_ms))},
                     {"ppf_ms_median", r.ppf},
                     {"points_median", r.points}};
    }
    j["configurations"] = cs;
    Json paper = Json::object();
    for (const PaperRow& r : kTable3_5cm5deg) paper["table3_5cm5deg"][r.ours] = arr(std::vector<double>(r.v, r.v + 10));
    for (const PaperRow& r : kTable3_add) paper["table3_add"][r.ours] = arr(std::vector<double>(r.v, r.v + 10));
    paper["table4_3cm3deg"]["proposed_200"] = arr(std::vector<double>(kTable4.v, kTable4.v + 10));
    for (const PaperRow& r : kTable5) paper["table5_ms"][r.ours] = arr(std::vector<double>(r.v, r.v + 10));
    j["paper"] = paper;
    j["per_object_columns"] = "objects in config order, then the average over objects (null: not every object has a value)";
    if (!improvement_.empty()) j["ppf_improvement_pct"] = arr(improvement_);
    Json ge = Json::object();
    for (const auto& [obj, v] : gt_error_)
      ge[std::to_string(obj)] = {{"te_mean_mm", v[0]}, {"te_p90_mm", v[1]}, {"te_max_mm", v[2]},
                                 {"re_mean_deg", v[3]}, {"re_p90_deg", v[4]}, {"re_max_deg", v[5]}};
    j["gt_error"] = ge;
    Json curve = Json::array();
    for (const auto& [d, r] : curve_)
      curve.push_back({{"distance_mm", d}, {"pass_5cm5deg_pct", r.p5}, {"pass_3cm3deg_pct", r.p3}, {"pass_add_pct", r.add},
                       {"ppf_ms_median", r.ppf}, {"total_ms_median", r.total}, {"points_median", r.points}});
    j["distance_curve"] = curve;
    Json est = Json::array();
    for (const auto& e : estimators_)
      est.push_back({{"method", e.method}, {"on", e.on}, {"pass_5cm5deg_pct", e.p5}, {"pass_add_pct", e.add},
                     {"median_ms", e.median}, {"p90_ms", e.p90}});
    j["estimators"] = est;
    Json det = Json::array();
    for (const auto& d : detectors_)
      det.push_back({{"detector", d.name}, {"ap50_pct", d.ap50}, {"class_accuracy_pct", d.class_acc},
                     {"recall50_pct", d.recall}, {"median_ms", d.ms}});
    j["detectors"] = det;
    j["skipped"] = in_.skipped;
    Write("summary.json", j.dump(1) + "\n");
  }

  const SweepReportInput& in_;
  std::string dir_, stamp_;
  std::map<int, std::string> names_;
  std::map<int, bool> symmetric_;
  std::map<int, double> diameter_;
  std::map<int, std::vector<Pose>> syms_;  // S_M per object (identity only for the asymmetric ones)
  std::map<int, std::unique_ptr<ModelPoints>> points_;
  std::map<std::string, std::vector<Scored>> scored_;
  std::map<int, std::array<double, 6>> gt_error_;
  std::vector<double> improvement_;
  std::vector<std::pair<double, CurveRow>> curve_;
  struct EstimatorRow {
    std::string method, on;
    double p5, add, median, p90;
  };
  std::vector<EstimatorRow> estimators_;
  struct DetectorRow {
    std::string name;
    double ap50, class_acc, ms, recall;
  };
  std::vector<DetectorRow> detectors_;
  std::vector<std::string> files_;
};

}  // namespace

std::vector<SweepViewKey> SweepFailureViews(const SweepReportInput& in) { return Writer(in).FailureViews(); }

std::vector<std::string> WriteSweepReports(const SweepReportInput& in) {
  Writer w(in);
  return w.WriteAll();
}

}  // namespace dlppf
