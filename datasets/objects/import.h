// A lab's own objects as a BOP models folder (`dlppf objects import`): each mesh (PLY, OBJ or STL) in mm,
// models_eval/ resampled to a uniform vertex spacing (BOP evaluates MSSD / MSPD over its eval models'
// vertices), and models_info.json with diameter, box and symmetries detected from the geometry within a
// tolerance, as bop_toolkit's models_info carries them: symmetries_discrete (4 x 4, mm) and
// symmetries_continuous (axis through a point), editable by hand afterwards.
#ifndef DLPPF_DATASETS_OBJECTS_IMPORT_H_
#define DLPPF_DATASETS_OBJECTS_IMPORT_H_

#include <string>
#include <vector>

#include "datasets/bop.h"
#include "src/core/mesh.h"

namespace dlppf {

// The symmetries of a mesh about its surface centroid c: rotations R with R (S - c) + c = S within
// `tolerance_mm` (every one of 3000 surface samples mapped within the tolerance of the surface: a
// maximum, as BOP's MSSD, so a feature larger than the tolerance that tells the poses apart breaks it),
// tried about its principal axes (n-fold, n = 2..6; continuous when three incommensurate angles hold)
// and, about an n >= 3 axis, flips about the axes perpendicular to it. The discrete list is closed
// under composition and excludes the identity; T = [R, c - R c].
struct DetectedSymmetries {
  std::vector<Eigen::Matrix4d> discrete;
  std::vector<ContinuousSymmetry> continuous;
};
DetectedSymmetries DetectSymmetries(const TriangleMesh& mesh, double tolerance_mm, uint64_t seed = 1);

// The mesh with its long edges split until none exceeds `spacing_mm`, then vertices closer than the
// spacing merged on a grid: vertices spread evenly over the surface, as BOP's eval models are.
TriangleMesh ResampleForEval(const TriangleMesh& mesh, double spacing_mm);

struct ImportOptions {
  double units_to_mm = 0.0;            // 1 (mm), 10 (cm), 1000 (m), 25.4 (in); required
  double symmetry_tolerance_mm = 0.0;  // 0: 1 % of the object's diameter
  double eval_spacing_mm = 1.0;
  std::string Check() const;
};

struct ImportedObject {
  int obj_id = 0;
  std::string name, source;            // name: the file's stem; source: its path
  TriangleMesh mesh, eval_mesh;        // mm, the file's own frame (z up as it stands on the disc); mesh's
                                       // edges split to 5 mm at most (the same surface)
  ModelInfo info, eval_info;
  double symmetry_tolerance_mm = 0.0;
};
ImportedObject ImportObject(const std::string& path, int obj_id, const ImportOptions& options);

// DIR/models/, DIR/models_eval/ (obj_NNNNNN.ply + models_info.json each) and DIR/objects.json (id, name,
// source file, units, the symmetry tolerance), written to DIR.partial and renamed: DIR must not exist.
void WriteImportedObjects(const std::string& dir, const std::vector<ImportedObject>& objects, double units_to_mm);

}  // namespace dlppf

#endif  // DLPPF_DATASETS_OBJECTS_IMPORT_H_
