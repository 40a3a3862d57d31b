#include "src/core/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>
#include <tuple>

#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"

namespace dlppf {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Indexes a triangle soup: identical vertices (bit for bit) become one.
TriangleMesh Indexed(const std::vector<Eigen::Vector3f>& soup) {
  TriangleMesh m;
  std::map<std::tuple<float, float, float>, int> index;
  std::vector<int> id(soup.size());
  for (size_t i = 0; i < soup.size(); ++i) {
    const auto key = std::make_tuple(soup[i].x(), soup[i].y(), soup[i].z());
    const auto [it, added] = index.emplace(key, static_cast<int>(m.vertices.size()));
    if (added) m.vertices.push_back(soup[i]);
    id[i] = it->second;
  }
  for (size_t f = 0; f + 2 < soup.size(); f += 3)
    if (id[f] != id[f + 1] && id[f + 1] != id[f + 2] && id[f] != id[f + 2]) m.faces.emplace_back(id[f], id[f + 1], id[f + 2]);
  return m;
}

}  // namespace

TriangleMesh ParseObj(const std::string& text, const std::string& name) {
  TriangleMesh m;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string tag;
    if (!(ls >> tag)) continue;
    const std::string where = "line " + std::to_string(line_no);
    if (tag == "v") {
      double x, y, z;
      if (!(ls >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        ThrowError(name, where, "expected 'v x y z' with finite numbers");
      m.vertices.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    } else if (tag == "f") {
      std::vector<int> ids;
      std::string ref;
      while (ls >> ref) {
        const std::string v = ref.substr(0, ref.find('/'));
        char* end = nullptr;
        const long k = std::strtol(v.c_str(), &end, 10);
        if (v.empty() || *end != '\0' || k == 0) ThrowError(name, where, "bad face vertex reference '" + ref + "'");
        const long n = static_cast<long>(m.vertices.size());
        const long i = k > 0 ? k - 1 : n + k;
        if (i < 0 || i >= n) ThrowError(name, where, "face vertex " + std::to_string(k) + " out of range (" + std::to_string(n) + " vertices so far)");
        ids.push_back(static_cast<int>(i));
      }
      if (ids.size() < 3) ThrowError(name, where, "a face needs 3 or more vertices");
      for (size_t j = 1; j + 1 < ids.size(); ++j) m.faces.emplace_back(ids[0], ids[j], ids[j + 1]);
    }
  }
  if (m.faces.empty()) ThrowError(name, "", "no faces (f lines)");
  return m;
}

TriangleMesh ParseStl(const std::string& bytes, const std::string& name) {
  std::vector<Eigen::Vector3f> soup;
  // Binary when the size matches the facet count (an ASCII file may start with "solid" too, and some
  // binary exporters write "solid" into the header).
  if (bytes.size() >= 84) {
    uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (bytes.size() == 84 + 50ull * n) {
      for (uint32_t f = 0; f < n; ++f) {
        const char* p = bytes.data() + 84 + 50ull * f + 12;  // skip the normal
        for (int v = 0; v < 3; ++v) {
          float xyz[3];
          std::memcpy(xyz, p + 12 * v, 12);
          if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
            ThrowError(name, "facet " + std::to_string(f), "non-finite vertex");
          soup.emplace_back(xyz[0], xyz[1], xyz[2]);
        }
      }
      TriangleMesh m = Indexed(soup);
      if (m.faces.empty()) ThrowError(name, "", "no (non-degenerate) facets");
      return m;
    }
  }
  if (Lower(bytes.substr(0, 5)) != "solid")
    ThrowError(name, "", "not an STL file: neither binary (84 + 50 n bytes) nor ASCII ('solid ...')");
  std::istringstream in(bytes);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string tag;
    if (!(ls >> tag) || Lower(tag) != "vertex") continue;
    double x, y, z;
    if (!(ls >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      ThrowError(name, "line " + std::to_string(line_no), "expected 'vertex x y z' with finite numbers");
    soup.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  }
  if (soup.size() % 3 != 0) ThrowError(name, "", "the vertex count is not a multiple of 3 (a facet is cut short)");
  TriangleMesh m = Indexed(soup);
  if (m.faces.empty()) ThrowError(name, "", "no (non-degenerate) facets");
  return m;
}

TriangleMesh ReadMesh(const std::string& path) {
  const std::string lower = Lower(path);
  auto ends = [&](const char* ext) {
    const size_t n = std::strlen(ext);
    return lower.size() >= n && lower.compare(lower.size() - n, n, ext) == 0;
  };
  if (ends(".ply")) return ReadPly(path);
  if (ends(".obj")) return ParseObj(ReadFileToString(path), path);
  if (ends(".stl")) return ParseStl(ReadFileToString(path), path);
  ThrowError(path, "", "unknown mesh format: expected .ply, .obj or .stl");
}

}  // namespace dlppf
