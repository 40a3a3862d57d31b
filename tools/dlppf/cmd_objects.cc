// dlppf objects export|show
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "datasets/objects/catalogue.h"
#include "datasets/objects/import.h"
#include "src/core/mesh_io.h"
#include "src/core/error.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf objects export --out DIR [--ids 1,2,...] [--cell-size MM] [--eval-cell-size MM]\n"
    "       dlppf objects show [--cell-size MM]\n"
    "       dlppf objects import --out DIR --units mm|cm|m|in [--ids 1,2,...] [--symmetry-tolerance MM]\n"
    "                            [--eval-spacing MM] MESH...\n\n"
    "The paper's nine objects (Table 1), generated procedurally (watertight meshes whose bounding boxes\n"
    "equal Table 1's). export writes DIR/models/ and DIR/models_eval/ (obj_XXXXXX.ply, models_info.json)\n"
    "in the BOP layout; show prints id, name, size, diameter, symmetries and vertex count.\n\n"
    "  --out DIR             output dataset root (export)\n"
    "  --ids LIST            object ids to export (default: 1..9)\n"
    "  --cell-size MM        marching-tetrahedra grid of models/ (default 2.0)\n"
    "  --eval-cell-size MM   grid of models_eval/ (default 3.0)\n\n"
    "import makes your own objects a BOP models folder: each MESH (.ply, .obj or .stl; z up as it stands on\n"
    "the turntable) in mm as DIR/models/obj_NNNNNN.ply, DIR/models_eval/ resampled to a uniform vertex spacing\n"
    "(BOP scores MSSD and MSPD over the eval models' vertices), models_info.json in both with diameter, box\n"
    "and the symmetries detected from the geometry (discrete: n-fold turns and flips about the principal\n"
    "axes; continuous: an axis of revolution), and DIR/objects.json (id, name = the file's stem, source).\n"
    "Edit models_info.json by hand to change a symmetry. Written whole (DIR.partial, then renamed).\n"
    "  --units U             the meshes' length unit: mm, cm, m or in (required: OBJ and STL carry none)\n"
    "  --ids LIST            obj ids in the meshes' order (default 1, 2, ...)\n"
    "  --symmetry-tolerance MM  surface deviation a symmetry may have (default 1 % of the diameter)\n"
    "  --eval-spacing MM     vertex spacing of models_eval/ (default 1.0)\n";

int Show(const Args& a) {
  const double cell = a.Double("cell-size", 2.0);
  CatalogueOptions o;
  o.cell_size_mm = cell;
  const std::string problem = o.Check();
  if (!problem.empty()) ThrowError("", "--cell-size", problem);
  std::printf("| id | name | size x*y*z (mm) | diameter (mm) | symmetries | vertices | faces |\n");
  std::printf("|---:|---|---|---:|---|---:|---:|\n");
  for (const CatalogueEntry& e : Catalogue()) {
    const ObjectModel m = BuildCatalogueObject(e.obj_id, cell);
    std::printf("| %d | %s | %.1f x %.1f x %.1f | %.2f | %s | %zu | %zu |\n", e.obj_id, e.display_name.c_str(),
                m.info.size.x(), m.info.size.y(), m.info.size.z(), m.info.diameter, e.symmetry_note.c_str(),
                m.mesh.vertices.size(), m.mesh.faces.size());
  }
  return 0;
}

int Export(const Args& a) {
  CatalogueOptions o;
  o.cell_size_mm = a.Double("cell-size", o.cell_size_mm);
  o.eval_cell_size_mm = a.Double("eval-cell-size", o.eval_cell_size_mm);
  const std::string problem = o.Check();
  if (!problem.empty()) ThrowError("", "--cell-size", problem);
  const std::string out = a.RequiredString("out");
  const std::vector<int> ids = a.IntList("ids");
  for (int id : ids) CatalogueLookup(id);  // validate before writing anything
  ExportCatalogue(out, o, ids);
  std::printf("wrote %zu objects to %s/models and %s/models_eval\n", ids.empty() ? Catalogue().size() : ids.size(),
              out.c_str(), out.c_str());
  return 0;
}

int Import(const std::vector<std::string>& argv) {
  // Options and their values, then the meshes (any token that is neither).
  const std::set<std::string> value_options = {"out", "units", "ids", "symmetry-tolerance", "eval-spacing"};
  std::vector<std::string> options, meshes;
  for (size_t i = 0; i < argv.size(); ++i) {
    if (argv[i].rfind("--", 0) == 0) {
      options.push_back(argv[i]);
      if (value_options.count(argv[i].substr(2)) && i + 1 < argv.size()) options.push_back(argv[++i]);
    } else {
      meshes.push_back(argv[i]);
    }
  }
  const Args a(options, value_options, {});
  const std::string out = a.RequiredString("out");
  if (meshes.empty()) ThrowError("", "MESH", "no mesh files given: dlppf objects import --out DIR --units mm a.ply b.obj ...");
  ImportOptions o;
  const std::map<std::string, double> units = {{"mm", 1.0}, {"cm", 10.0}, {"m", 1000.0}, {"in", 25.4}};
  if (!a.Has("units")) {
    // Asked for: what each mesh spans in its own units, to tell mm from m.
    std::string spans;
    for (const std::string& m : meshes) {
      const Eigen::Vector3d s = ComputeAabb(ReadMesh(m).vertices).Size();
      char buf[160];
      std::snprintf(buf, sizeof(buf), "%s%s spans %.4g x %.4g x %.4g", spans.empty() ? "" : "; ", m.c_str(), s.x(), s.y(), s.z());
      spans += buf;
    }
    ThrowError("", "--units", "required (mm, cm, m or in): " + spans);
  }
  const auto u = units.find(a.String("units", ""));
  if (u == units.end()) ThrowError("", "--units", "expected mm, cm, m or in, got '" + a.String("units", "") + "'");
  o.units_to_mm = u->second;
  o.symmetry_tolerance_mm = a.Double("symmetry-tolerance", 0.0);
  o.eval_spacing_mm = a.Double("eval-spacing", o.eval_spacing_mm);
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "--symmetry-tolerance/--eval-spacing", e);
  std::vector<int> ids = a.IntList("ids");
  if (ids.empty())
    for (size_t i = 0; i < meshes.size(); ++i) ids.push_back(static_cast<int>(i) + 1);
  if (ids.size() != meshes.size()) ThrowError("", "--ids", "one id per mesh: " + std::to_string(meshes.size()) + " meshes");
  if (std::set<int>(ids.begin(), ids.end()).size() != ids.size()) ThrowError("", "--ids", "ids must differ");
  std::vector<ImportedObject> objects;
  for (size_t i = 0; i < meshes.size(); ++i) objects.push_back(ImportObject(meshes[i], ids[i], o));
  WriteImportedObjects(out, objects, o.units_to_mm);
  std::printf("| id | name | size x*y*z (mm) | diameter (mm) | symmetries (discrete, continuous) | eval vertices |\n");
  std::printf("|---:|---|---|---:|---|---:|\n");
  for (const ImportedObject& m : objects)
    std::printf("| %d | %s | %.1f x %.1f x %.1f | %.2f | %zu, %zu (tolerance %.2f mm) | %zu |\n", m.obj_id, m.name.c_str(),
                m.info.size.x(), m.info.size.y(), m.info.size.z(), m.info.diameter, m.info.symmetries_discrete.size(),
                m.info.symmetries_continuous.size(), m.symmetry_tolerance_mm, m.eval_mesh.vertices.size());
  std::printf("wrote %zu objects to %s/models and %s/models_eval\n", objects.size(), out.c_str(), out.c_str());
  return 0;
}

}  // namespace

int RunObjects(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] == "show") return Show(Args(rest, {"cell-size"}, {}));
  if (argv[0] == "export") return Export(Args(rest, {"out", "ids", "cell-size", "eval-cell-size"}, {}));
  if (argv[0] == "import") return Import(rest);
  ThrowError("", argv[0], "unknown objects action, expected export, show or import");
}

}  // namespace dlppf
