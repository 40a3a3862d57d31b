// The paper's nine objects (Le et al., Table 1), as procedural, watertight triangle meshes.
//
// Each object is a signed distance field composed of primitives that give it the parts of the real
// object (a teapot's body, spout, handle and lid; a drill's grip, motor body and chuck, ...), meshed by
// marching tetrahedra, then scaled per axis so that its axis-aligned bounding box equals Table 1's
// dimensions and centred on the box centre (BOP's model-origin convention, z up). Symmetry annotations
// are the exact geometric symmetries of the generated shapes (BOP's symmetries_discrete/continuous).
// Where the rest of a shape is (nearly) symmetric, the features that tell a real object's poses apart
// are modelled (the glue's embossed KS of the paper's Fig. 21e, the carton's joint and flaps, the
// drill's clamshell housing, the hole puncher's differing ends) and listed as tell-tales.
#ifndef DLPPF_DATASETS_OBJECTS_CATALOGUE_H_
#define DLPPF_DATASETS_OBJECTS_CATALOGUE_H_

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "datasets/bop.h"
#include "src/core/pose.h"
#include "src/core/mesh.h"

namespace dlppf {

struct CatalogueEntry {
  int obj_id = 0;                  // 1..9 in Table 1's order; extras from 10
  std::string name;                // lower case: teapot, drill, duck, box, glue, holep, iron, lamp, phone
  std::string display_name;        // as in Table 1
  Eigen::Vector3d size_mm;         // Table 1: x y z extents of the bounding box
  std::array<uint8_t, 3> color;    // dominant surface colour (RGB), for reports and detectors
  std::string symmetry_note;       // what the symmetry annotation says, in words
  std::vector<Eigen::Matrix4d> symmetries_discrete;  // in the centred model frame
  std::vector<ContinuousSymmetry> symmetries_continuous;
};

// The nine entries, obj_id 1..9.
const std::vector<CatalogueEntry>& Catalogue();
// Objects beyond Table 1, not part of the nine-object protocol: the grasp experiment's banana
// (Section 4.3, Table 2), obj_id 10. ExportCatalogue writes them only when asked by id.
constexpr int kBananaId = 10;
const std::vector<CatalogueEntry>& ExtraCatalogue();
// The entry with this id or (case-insensitive) name, Table 1's or an extra; throws dlppf::Error
// listing the valid ones.
const CatalogueEntry& CatalogueLookup(int obj_id);
const CatalogueEntry& CatalogueLookup(const std::string& name);

// A feature that breaks near symmetries of the rest of the shape: its surface lies in `region`, and
// each of `near_symmetries` (rigid, model frame: p -> T p) is a pose confusion it resolves: without the
// feature that transform would map the surface around it onto itself (a cuboid's half turns, a round
// housing rolled about its axis, a hole puncher's look-alike ends).
struct TellTale {
  std::string name;
  Aabb region;                     // model frame, mm
  std::vector<Pose> near_symmetries;
};

struct CatalogueOptions {
  double cell_size_mm = 2.0;       // marching-tetrahedra grid for models/
  double eval_cell_size_mm = 3.0;  // coarser, uniform resampling for models_eval/
  std::string Check() const;
};

struct ObjectModel {
  CatalogueEntry entry;
  TriangleMesh mesh;       // mm, centred on the bounding-box centre, normals and colours per vertex
  ModelInfo info;          // models_info.json entry
  Eigen::Vector3d design_scale = Eigen::Vector3d::Ones();  // per-axis scale applied to the design
  Eigen::Vector3d design_center = Eigen::Vector3d::Zero(); // the design's box centre (model origin)
  std::vector<TellTale> tell_tales;
  // A point of the design (shapes.cc coordinates) in the model frame: (p - design_center) .* scale.
  Eigen::Vector3d FromDesign(const Eigen::Vector3d& p) const { return (p - design_center).cwiseProduct(design_scale); }
};

// Generates one object at the given grid size (deterministic: no randomness is involved).
ObjectModel BuildCatalogueObject(int obj_id, double cell_size_mm = 2.0);

// Writes DIR/models/ and DIR/models_eval/ (obj_XXXXXX.ply as binary little-endian PLY in
// bop_toolkit's layout, and models_info.json) for the given ids (all nine if empty), and DIR/objects.json.
void ExportCatalogue(const std::string& dir, const CatalogueOptions& options, const std::vector<int>& obj_ids = {});

// DIR/objects.json (format dlppf-objects-1): the exported objects' ids and names, which BOP's models
// folder lacks. ObjectSet reads a folder's names from it; so do the Python client's reports.
void WriteObjectNames(const std::string& dir, const std::vector<std::pair<int, std::string>>& names);

}  // namespace dlppf

#endif  // DLPPF_DATASETS_OBJECTS_CATALOGUE_H_
