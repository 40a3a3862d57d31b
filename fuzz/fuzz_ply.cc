// PLY models (src/core/ply): ASCII and both binary layouts, any property types, faces as lists. A
// mesh the parser accepts and that passes TriangleMesh::Check must write and read back (ASCII and
// both binary layouts) to as many vertices and faces.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "src/core/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dlppf;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  TriangleMesh mesh;
  try {
    mesh = ParsePly(bytes, "input.ply");
  } catch (const Error&) {
    return 0;
  }
  if (!mesh.Check().empty()) return 0;  // e.g. a point cloud without faces reads but is not a model
  for (PlyFormat f :
       {PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian, PlyFormat::kBinaryBigEndian}) {
    const TriangleMesh back = ParsePly(SerializePly(mesh, f), "again.ply");  // must not refuse
    if (back.vertices.size() != mesh.vertices.size() || back.faces.size() != mesh.faces.size())
      __builtin_trap();
  }
  return 0;
}
