// dlppf objects export|show
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "datasets/objects/catalogue.h"
#include "src/core/error.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf objects export --out DIR [--ids 1,2,...] [--cell-size MM] [--eval-cell-size MM]\n"
    "       dlppf objects show [--cell-size MM]\n\n"
    "The paper's nine objects (Table 1), generated procedurally (watertight meshes whose bounding boxes\n"
    "equal Table 1's). export writes DIR/models/ and DIR/models_eval/ (obj_XXXXXX.ply, models_info.json)\n"
    "in the BOP layout; show prints id, name, size, diameter, symmetries and vertex count.\n\n"
    "  --out DIR             output dataset root (export)\n"
    "  --ids LIST            object ids to export (default: 1..9)\n"
    "  --cell-size MM        marching-tetrahedra grid of models/ (default 2.0)\n"
    "  --eval-cell-size MM   grid of models_eval/ (default 3.0)\n";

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

}  // namespace

int RunObjects(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] == "show") return Show(Args(rest, {"cell-size"}, {}));
  if (argv[0] == "export") return Export(Args(rest, {"out", "ids", "cell-size", "eval-cell-size"}, {}));
  ThrowError("", argv[0], "unknown objects action, expected export or show");
}

}  // namespace dlppf
