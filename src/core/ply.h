// PLY mesh files (Turk 1994; the model format of BOP datasets).
//
// Reads ASCII, binary little-endian and binary big-endian files with any scalar property types, vertex
// x/y/z, normals nx/ny/nz, colours red/green/blue (alpha ignored), texture_u/texture_v (or s/t), faces
// as `vertex_indices` / `vertex_index` lists (polygons are fan-triangulated) and unknown elements and
// properties (skipped). Writes the layout bop_toolkit's inout.save_ply writes and inout.load_ply reads:
// vertex element first (float x y z [nx ny nz] [uchar red green blue] [float texture_u texture_v]),
// then `element face` with `property list uchar int vertex_indices`.
#ifndef DLPPF_SRC_CORE_PLY_H_
#define DLPPF_SRC_CORE_PLY_H_

#include <string>

#include "src/core/mesh.h"

namespace dlppf {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

// Parses a PLY file. Throws dlppf::Error naming the file and the element/property at fault for a
// missing or malformed file: bad magic or format line, unknown property type, counts that do not fit the
// data (truncated files), non-finite coordinates, face indices out of range.
TriangleMesh ReadPly(const std::string& path);
// The same from bytes in memory; `name` is used in error messages.
TriangleMesh ParsePly(const std::string& bytes, const std::string& name);

// Serialises a mesh (which must pass TriangleMesh::Check) as PLY bytes / writes it atomically.
std::string SerializePly(const TriangleMesh& mesh, PlyFormat format,
                         const std::string& comment = "Created by dlppf");
void WritePly(const std::string& path, const TriangleMesh& mesh,
              PlyFormat format = PlyFormat::kBinaryLittleEndian,
              const std::string& comment = "Created by dlppf");

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_PLY_H_
