// Mesh files by extension: PLY (src/core/ply.h), Wavefront OBJ and STL (binary or ASCII), for importing a
// lab's own object models. Units are the file's own (OBJ and STL have none): the caller scales.
#ifndef DLPPF_SRC_CORE_MESH_IO_H_
#define DLPPF_SRC_CORE_MESH_IO_H_

#include <string>

#include "src/core/mesh.h"

namespace dlppf {

// .ply, .obj or .stl (case-insensitive). OBJ: `v x y z` and `f` with v, v/vt, v//vn or v/vt/vn
// references (1-based, negative = relative), polygons fan-triangulated; everything else ignored. STL:
// binary (80-byte header, count, 50-byte facets; the size must match) or ASCII (`solid` ... `vertex`);
// identical vertices merged so that the mesh is indexed. Throws dlppf::Error naming the file and line
// (or facet) for a malformed file, non-finite coordinates or out-of-range indices, and for a file
// without faces.
TriangleMesh ReadMesh(const std::string& path);
TriangleMesh ParseObj(const std::string& text, const std::string& name);
TriangleMesh ParseStl(const std::string& bytes, const std::string& name);

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_MESH_IO_H_
