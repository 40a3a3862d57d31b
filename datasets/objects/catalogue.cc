#include "datasets/objects/catalogue.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>

#include "datasets/bop_dataset.h"
#include "datasets/model_info.h"
#include "datasets/objects/mesher.h"
#include "datasets/objects/shapes.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"

namespace dlppf {
namespace {

std::vector<CatalogueEntry> MakeCatalogue() {
  auto entry = [](int id, const char* name, const char* display, Eigen::Vector3d size,
                  std::array<uint8_t, 3> color, const char* note) {
    CatalogueEntry e;
    e.obj_id = id;
    e.name = name;
    e.display_name = display;
    e.size_mm = size;
    e.color = color;
    e.symmetry_note = note;
    return e;
  };
  std::vector<CatalogueEntry> c = {
      entry(1, "teapot", "Teapot", {153, 92, 114}, {235, 232, 222}, "none (spout and handle)"),
      entry(2, "drill", "Drill", {203, 54, 169}, {40, 140, 60}, "none (clamshell housing: not round about its axis)"),
      entry(3, "duck", "Duck", {101, 91, 90}, {245, 200, 30}, "none (mirror-symmetric only)"),
      entry(4, "box", "Box", {145, 85, 216}, {190, 150, 100},
            "none (the carton's joint, tuck flap and bottom flap break the cuboid's half turns)"),
      entry(5, "glue", "Glue", {53, 93, 33}, {240, 240, 235},
            "none (the embossed KS on one side breaks the half turn about the bottle axis y)"),
      entry(6, "holep", "Holep", {125, 83, 111}, {25, 25, 28}, "none (finger lip at the front, hinge block at the back)"),
      entry(7, "iron", "Iron", {241, 116, 160}, {30, 110, 200}, "none (mirror-symmetric only)"),
      entry(8, "lamp", "Lamp", {163, 182, 230}, {200, 30, 40}, "none"),
      entry(9, "phone", "Phone", {95, 191, 231}, {45, 45, 50}, "none"),
  };
  return c;
}

// Objects beyond Table 1: the banana of the grasp experiment (Section 4.3, Table 2). The duck of
// Table 2 (100.61 x 91.06 x 89.58 mm) is Table 1's duck.
std::vector<CatalogueEntry> MakeExtras() {
  CatalogueEntry banana;
  banana.obj_id = kBananaId;
  banana.name = "banana";
  banana.display_name = "Banana";
  banana.size_mm = {186.20, 35.03, 115.83};
  banana.color = {235, 205, 45};
  banana.symmetry_note = "none (stem at one end)";
  return {banana};
}

std::string Lower(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

}  // namespace

const std::vector<CatalogueEntry>& Catalogue() {
  static const std::vector<CatalogueEntry> catalogue = MakeCatalogue();
  return catalogue;
}

const std::vector<CatalogueEntry>& ExtraCatalogue() {
  static const std::vector<CatalogueEntry> extras = MakeExtras();
  return extras;
}

const CatalogueEntry& CatalogueLookup(int obj_id) {
  for (const auto* list : {&Catalogue(), &ExtraCatalogue()})
    for (const CatalogueEntry& e : *list)
      if (e.obj_id == obj_id) return e;
  ThrowError("", "obj_id", "no catalogue object " + std::to_string(obj_id) + ", expected 1..10");
}

const CatalogueEntry& CatalogueLookup(const std::string& name) {
  std::string names;
  for (const auto* list : {&Catalogue(), &ExtraCatalogue()})
    for (const CatalogueEntry& e : *list) {
      if (e.name == Lower(name) || std::to_string(e.obj_id) == name) return e;
      names += (names.empty() ? "" : ", ") + e.name;
    }
  ThrowError("", "object", "unknown object '" + name + "', expected one of " + names + " or 1..10");
}

std::string CatalogueOptions::Check() const {
  if (!(cell_size_mm >= 0.5 && cell_size_mm <= 10.0)) return "cell_size_mm must be in [0.5, 10]";
  if (!(eval_cell_size_mm >= 0.5 && eval_cell_size_mm <= 10.0)) return "eval_cell_size_mm must be in [0.5, 10]";
  return "";
}

ObjectModel BuildCatalogueObject(int obj_id, double cell_size_mm) {
  ObjectModel model;
  model.entry = CatalogueLookup(obj_id);
  const ShapeDesign design = DesignShape(obj_id);
  MesherOptions mo;
  mo.cell_size = cell_size_mm;
  TriangleMesh mesh = MeshSdf(*design.field, design.lo, design.hi, mo);
  // Scale each axis so the bounding box is exactly Table 1's, centred on the box centre (BOP's
  // model origin). Normals transform with the inverse transpose, diag(1 / s).
  const Aabb box = ComputeAabb(mesh.vertices);
  const Eigen::Vector3d s = model.entry.size_mm.cwiseQuotient(box.Size());
  const Eigen::Vector3d c = box.Center();
  for (Eigen::Vector3f& v : mesh.vertices) v = (v.cast<double>() - c).cwiseProduct(s).cast<float>();
  for (Eigen::Vector3f& n : mesh.normals) n = n.cast<double>().cwiseQuotient(s).normalized().cast<float>();
  model.design_scale = s;
  model.design_center = c;
  // Tell-tales into the model frame: the region's corners move with the scaling (positive per axis, so
  // the box stays a box); each turn about a coordinate axis through a design point becomes the same
  // turn about that axis through the point's model-frame image.
  for (const DesignTellTale& t : design.tell_tales) {
    TellTale tt;
    tt.name = t.name;
    tt.region.min = model.FromDesign(t.lo);
    tt.region.max = model.FromDesign(t.hi);
    for (const DesignTellTale::Turn& turn : t.breaks) {
      const Eigen::Matrix3d R = Eigen::AngleAxisd(turn.angle_rad, Eigen::Vector3d::Unit(turn.axis)).toRotationMatrix();
      const Eigen::Vector3d p = model.FromDesign(turn.point);
      tt.near_symmetries.push_back(MakePose(R, p - R * p));
    }
    model.tell_tales.push_back(std::move(tt));
  }
  model.info = ComputeModelInfo(mesh, model.entry.symmetries_discrete, model.entry.symmetries_continuous);
  model.mesh = std::move(mesh);
  return model;
}

void ExportCatalogue(const std::string& dir, const CatalogueOptions& options, const std::vector<int>& ids_in) {
  const std::string problem = options.Check();
  if (!problem.empty()) ThrowError("", "CatalogueOptions", problem);
  std::vector<int> ids = ids_in;
  if (ids.empty()) {
    for (const CatalogueEntry& e : Catalogue()) ids.push_back(e.obj_id);
  }
  const BopPaths paths(dir);
  ModelsInfo info, info_eval;
  for (int id : ids) {
    const ObjectModel m = BuildCatalogueObject(id, options.cell_size_mm);
    WritePly(paths.ModelPly(id), m.mesh, PlyFormat::kBinaryLittleEndian,
             "dlppf catalogue object " + std::to_string(id) + " (" + m.entry.name + ")");
    info[id] = m.info;
    const ObjectModel e = BuildCatalogueObject(id, options.eval_cell_size_mm);
    WritePly(paths.ModelPly(id, "eval"), e.mesh, PlyFormat::kBinaryLittleEndian,
             "dlppf catalogue object " + std::to_string(id) + " (" + e.entry.name + "), evaluation model");
    info_eval[id] = e.info;
  }
  WriteModelsInfo(paths.ModelsInfo(), info);
  WriteModelsInfo(paths.ModelsInfo("eval"), info_eval);
  std::vector<std::pair<int, std::string>> names;
  for (int id : ids) names.emplace_back(id, CatalogueLookup(id).display_name);
  WriteObjectNames(dir, names);
}

void WriteObjectNames(const std::string& dir, const std::vector<std::pair<int, std::string>>& names) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [id, name] : names) list.push_back({{"obj_id", id}, {"name", name}});
  WriteFileAtomic(dir + "/objects.json", nlohmann::json({{"format", "dlppf-objects-1"}, {"objects", list}}).dump(1) + "\n");
}

}  // namespace dlppf
