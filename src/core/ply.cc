#include "src/core/ply.h"

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {
namespace {

enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParseType(const std::string& s, Type* t) {
  static const std::pair<const char*, Type> kNames[] = {
      {"char", Type::kInt8},     {"int8", Type::kInt8},       {"uchar", Type::kUint8},
      {"uint8", Type::kUint8},   {"short", Type::kInt16},     {"int16", Type::kInt16},
      {"ushort", Type::kUint16}, {"uint16", Type::kUint16},   {"int", Type::kInt32},
      {"int32", Type::kInt32},   {"uint", Type::kUint32},     {"uint32", Type::kUint32},
      {"float", Type::kFloat32}, {"float32", Type::kFloat32}, {"double", Type::kFloat64},
      {"float64", Type::kFloat64}};
  for (const auto& [name, type] : kNames) {
    if (s == name) {
      *t = type;
      return true;
    }
  }
  return false;
}

size_t TypeSize(Type t) {
  switch (t) {
    case Type::kInt8: case Type::kUint8: return 1;
    case Type::kInt16: case Type::kUint16: return 2;
    case Type::kInt32: case Type::kUint32: case Type::kFloat32: return 4;
    case Type::kFloat64: return 8;
  }
  return 0;
}

bool IsIntegral(Type t) { return t != Type::kFloat32 && t != Type::kFloat64; }

struct Property {
  std::string name;
  Type type = Type::kFloat32;
  bool is_list = false;
  Type count_type = Type::kUint8;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> props;
};

// Reads values of the file body, ASCII tokens or binary scalars, with bounds checks.
class BodyReader {
 public:
  BodyReader(const std::string& bytes, size_t pos, PlyFormat format, const std::string& file)
      : data_(bytes), pos_(pos), format_(format), file_(file) {}

  // `where` returns the location for error messages; it is only called when there is an error, so the
  // hot path builds no strings.
  template <typename Where>
  double Read(Type t, const Where& where) {
    if (format_ == PlyFormat::kAscii) return ReadAscii(t, where);
    const size_t n = TypeSize(t);
    if (pos_ + n > data_.size()) ThrowError(file_, where(), "unexpected end of file (truncated?)");
    unsigned char buf[8];
    std::memcpy(buf, data_.data() + pos_, n);
    pos_ += n;
    const bool swap = format_ == PlyFormat::kBinaryBigEndian;  // host is little-endian (x86-64, arm64)
    if (swap) {
      for (size_t i = 0; i < n / 2; ++i) std::swap(buf[i], buf[n - 1 - i]);
    }
    switch (t) {
      case Type::kInt8: { int8_t v; std::memcpy(&v, buf, 1); return v; }
      case Type::kUint8: return buf[0];
      case Type::kInt16: { int16_t v; std::memcpy(&v, buf, 2); return v; }
      case Type::kUint16: { uint16_t v; std::memcpy(&v, buf, 2); return v; }
      case Type::kInt32: { int32_t v; std::memcpy(&v, buf, 4); return v; }
      case Type::kUint32: { uint32_t v; std::memcpy(&v, buf, 4); return v; }
      case Type::kFloat32: { float v; std::memcpy(&v, buf, 4); return v; }
      case Type::kFloat64: { double v; std::memcpy(&v, buf, 8); return v; }
    }
    return 0.0;
  }

  size_t remaining() const { return data_.size() - pos_; }
  // True if only whitespace is left (ASCII) / nothing is left (binary).
  bool AtEnd() {
    if (format_ == PlyFormat::kAscii) SkipSpace();
    return pos_ >= data_.size();
  }

 private:
  void SkipSpace() {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
  }

  template <typename Where>
  double ReadAscii(Type t, const Where& where) {
    SkipSpace();
    if (pos_ >= data_.size()) ThrowError(file_, where(), "unexpected end of file (truncated?)");
    size_t end = pos_;
    while (end < data_.size() && !std::isspace(static_cast<unsigned char>(data_[end]))) ++end;
    // Tokens are short: parse from a small stack buffer (a too long token is an error anyway).
    char token[64];
    const size_t len = end - pos_;
    const size_t start = pos_;
    auto shown = [&]() { return data_.substr(start, std::min<size_t>(len, 32)); };
    if (len >= sizeof(token)) ThrowError(file_, where(), "expected a number, got '" + shown() + "...'");
    std::memcpy(token, data_.data() + pos_, len);
    token[len] = '\0';
    pos_ = end;
    char* stop = nullptr;
    const double v = std::strtod(token, &stop);
    if (stop == token || *stop != '\0') ThrowError(file_, where(), "expected a number, got '" + shown() + "'");
    if (IsIntegral(t) && v != std::floor(v)) ThrowError(file_, where(), "expected an integer, got '" + shown() + "'");
    return v;
  }

  const std::string& data_;
  size_t pos_;
  PlyFormat format_;
  const std::string& file_;
};

// Splits a header line into whitespace-separated words.
std::vector<std::string> Words(const std::string& line) {
  std::istringstream ss(line);
  std::vector<std::string> w;
  for (std::string s; ss >> s;) w.push_back(s);
  return w;
}

// A value read from the file for an error message: any double (casting one beyond long long's range
// is undefined; found by fuzz_ply), integers without a fraction.
std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.15g", v);
  return buf;
}

// Upper bound on list lengths: a polygon of more corners than this is certainly a corrupt file.
constexpr double kMaxListLength = 1 << 16;

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<Element> elements;
  std::string texture_file;
  size_t body_start = 0;  // offset of the first byte after end_header's line
};

// The header up to end_header: the format line, the elements and their properties, a TextureFile
// comment; every malformed line is refused with its number.
PlyHeader ParsePlyHeader(const std::string& bytes, const std::string& name) {
  size_t pos = 0;
  auto next_line = [&](std::string* line) {
    if (pos >= bytes.size()) return false;
    size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) end = bytes.size();
    *line = bytes.substr(pos, end - pos);
    if (!line->empty() && line->back() == '\r') line->pop_back();
    pos = std::min(end + 1, bytes.size());
    return true;
  };
  std::string line;
  if (!next_line(&line) || line != "ply") ThrowError(name, "header", "expected 'ply' magic on line 1");
  PlyHeader h;
  bool have_format = false, have_end = false;
  int line_no = 1;
  while (next_line(&line)) {
    ++line_no;
    const std::vector<std::string> w = Words(line);
    const std::string where = "header line " + std::to_string(line_no);
    if (w.empty()) continue;
    if (w[0] == "format") {
      Require(w.size() == 3, name, where, "expected 'format <type> 1.0'");
      if (w[1] == "ascii") h.format = PlyFormat::kAscii;
      else if (w[1] == "binary_little_endian") h.format = PlyFormat::kBinaryLittleEndian;
      else if (w[1] == "binary_big_endian") h.format = PlyFormat::kBinaryBigEndian;
      else ThrowError(name, where, "unknown format '" + w[1] + "'");
      Require(w[2] == "1.0", name, where, "unsupported PLY version '" + w[2] + "'");
      have_format = true;
    } else if (w[0] == "comment") {
      if (w.size() >= 3 && w[1] == "TextureFile") h.texture_file = w.back();
    } else if (w[0] == "obj_info") {
      continue;
    } else if (w[0] == "element") {
      Require(w.size() == 3, name, where, "expected 'element <name> <count>'");
      char* stop = nullptr;
      const long long count = std::strtoll(w[2].c_str(), &stop, 10);
      Require(*stop == '\0' && count >= 0, name, where,
              "element count must be a non-negative integer, got '" + w[2] + "'");
      h.elements.push_back({w[1], static_cast<size_t>(count), {}});
    } else if (w[0] == "property") {
      Require(!h.elements.empty(), name, where, "property before any element");
      Property p;
      if (w.size() >= 2 && w[1] == "list") {
        Require(w.size() == 5, name, where, "expected 'property list <count type> <type> <name>'");
        Require(ParseType(w[2], &p.count_type), name, where, "unknown type '" + w[2] + "'");
        Require(IsIntegral(p.count_type), name, where, "list count type must be an integer type");
        Require(ParseType(w[3], &p.type), name, where, "unknown type '" + w[3] + "'");
        p.is_list = true;
        p.name = w[4];
      } else {
        Require(w.size() == 3, name, where, "expected 'property <type> <name>'");
        Require(ParseType(w[1], &p.type), name, where, "unknown type '" + w[1] + "'");
        p.name = w[2];
      }
      h.elements.back().props.push_back(p);
    } else if (w[0] == "end_header") {
      have_end = true;
      break;
    } else {
      ThrowError(name, where, "unknown header keyword '" + w[0].substr(0, 32) + "'");
    }
  }
  Require(have_end, name, "header", "missing 'end_header'");
  Require(have_format, name, "header", "missing 'format' line");
  h.body_start = pos;
  // Sanity check of counts against the file size before allocating anything.
  for (const Element& e : h.elements) {
    size_t min_item = 0;
    for (const Property& p : e.props)
      min_item += h.format == PlyFormat::kAscii ? 2 : (p.is_list ? TypeSize(p.count_type) : TypeSize(p.type));
    if (min_item > 0 && e.count > (bytes.size() - pos) / min_item + 1) {
      ThrowError(name, "element " + e.name,
                 "declares " + std::to_string(e.count) + " items but the file is too short for them "
                 "(truncated or wrong count)");
    }
  }
  return h;
}

// Which of an element's properties hold the vertex attributes and the face's indices (-1: none).
struct PropertyIndices {
  int x = -1, y = -1, z = -1, nx = -1, ny = -1, nz = -1, r = -1, g = -1, b = -1, u = -1, v = -1, face = -1;
};

PropertyIndices IndexProperties(const Element& e) {
  PropertyIndices ix;
  for (size_t k = 0; k < e.props.size(); ++k) {
    const std::string& n = e.props[k].name;
    const int ik = static_cast<int>(k);
    if (e.props[k].is_list) {
      if (e.name == "face" && (n == "vertex_indices" || n == "vertex_index")) ix.face = ik;
      continue;
    }
    if (n == "x") ix.x = ik; else if (n == "y") ix.y = ik; else if (n == "z") ix.z = ik;
    else if (n == "nx") ix.nx = ik; else if (n == "ny") ix.ny = ik; else if (n == "nz") ix.nz = ik;
    else if (n == "red" || n == "r") ix.r = ik; else if (n == "green" || n == "g") ix.g = ik;
    else if (n == "blue" || n == "b") ix.b = ik;
    else if (n == "texture_u" || n == "s" || n == "u") ix.u = ik;
    else if (n == "texture_v" || n == "t" || n == "v") ix.v = ik;
  }
  return ix;
}

// One element's items: vertices (positions, normals, colours, texture coordinates) and faces
// (fan-triangulated polygons) into `mesh`; other elements are read and dropped.
void ReadElement(BodyReader* body, const Element& e, const std::string& name, bool* have_vertices, TriangleMesh* mesh) {
  const bool is_vertex = e.name == "vertex";
  const bool is_face = e.name == "face";
  const PropertyIndices ix = IndexProperties(e);
  if (is_vertex) {
    // A second vertex element would index the first one's attribute arrays with its own property
    // layout (found by fuzz_ply: normals read through property index -1).
    Require(!*have_vertices, name, "element vertex", "more than one 'element vertex'");
    Require(ix.x >= 0 && ix.y >= 0 && ix.z >= 0, name, "element vertex", "missing property x, y or z");
    *have_vertices = true;
    mesh->vertices.resize(e.count);
    if (ix.nx >= 0 && ix.ny >= 0 && ix.nz >= 0) mesh->normals.resize(e.count);
    if (ix.r >= 0 && ix.g >= 0 && ix.b >= 0) mesh->colors.resize(e.count);
    if (ix.u >= 0 && ix.v >= 0) mesh->texcoords.resize(e.count);
  }
  if (is_face) Require(ix.face >= 0, name, "element face", "missing list property vertex_indices");
  // An element without properties holds no data: skip it instead of looping over a count that the
  // size check cannot bound.
  if (e.props.empty()) return;
  std::vector<double> vals(e.props.size());
  std::vector<int> poly;
  for (size_t i = 0; i < e.count; ++i) {
    auto item = [&]() { return e.name + " " + std::to_string(i); };
    for (size_t k = 0; k < e.props.size(); ++k) {
      const Property& p = e.props[k];
      auto where_prop = [&]() { return item() + " property " + p.name; };
      if (!p.is_list) {
        vals[k] = body->Read(p.type, where_prop);
        continue;
      }
      const double n = body->Read(p.count_type, [&]() { return item() + " list count"; });
      if (n < 0 || n > kMaxListLength) ThrowError(name, item(), "list length " + FormatNumber(n) + " is invalid");
      const bool keep = static_cast<int>(k) == ix.face;
      if (keep) poly.assign(static_cast<size_t>(n), 0);
      for (size_t j = 0; j < static_cast<size_t>(n); ++j) {
        const double idx = body->Read(p.type, where_prop);
        if (!keep) continue;
        if (!(idx >= 0 && idx < static_cast<double>(mesh->vertices.size()))) {
          ThrowError(name, item(), "vertex index " + FormatNumber(idx) + " out of range 0.." +
                                       std::to_string(mesh->vertices.size()) + "-1");
        }
        poly[j] = static_cast<int>(idx);
      }
      if (keep) {
        if (poly.size() < 3) ThrowError(name, item(), "a face needs at least 3 vertices");
        for (size_t j = 1; j + 1 < poly.size(); ++j) mesh->faces.emplace_back(poly[0], poly[j], poly[j + 1]);
      }
    }
    if (!is_vertex) continue;
    Eigen::Vector3f& v = mesh->vertices[i];
    v = Eigen::Vector3f(vals[ix.x], vals[ix.y], vals[ix.z]);
    if (!std::isfinite(vals[ix.x]) || !std::isfinite(vals[ix.y]) || !std::isfinite(vals[ix.z]) || !v.allFinite()) {
      ThrowError(name, item(), "non-finite vertex coordinate");
    }
    if (!mesh->normals.empty()) mesh->normals[i] = Eigen::Vector3f(vals[ix.nx], vals[ix.ny], vals[ix.nz]);
    if (!mesh->colors.empty()) {
      // Clamped to [0, 255]; NaN reads as 0 (casting NaN is undefined: found by fuzz_ply).
      auto c8 = [](double c) { return static_cast<uint8_t>(c >= 0.0 ? std::min(c, 255.0) : 0.0); };
      mesh->colors[i] = {c8(vals[ix.r]), c8(vals[ix.g]), c8(vals[ix.b])};
    }
    if (!mesh->texcoords.empty()) mesh->texcoords[i] = Eigen::Vector2f(vals[ix.u], vals[ix.v]);
  }
  if (is_face && !*have_vertices && e.count > 0) {
    ThrowError(name, "element face", "faces before the vertex element are not supported");
  }
}

}  // namespace

TriangleMesh ParsePly(const std::string& bytes, const std::string& name) {
  const PlyHeader h = ParsePlyHeader(bytes, name);
  TriangleMesh mesh;
  mesh.texture_file = h.texture_file;
  BodyReader body(bytes, h.body_start, h.format, name);
  bool have_vertices = false;
  for (const Element& e : h.elements) ReadElement(&body, e, name, &have_vertices, &mesh);
  Require(have_vertices, name, "header", "no 'element vertex'");
  if (h.format != PlyFormat::kAscii && body.remaining() > 0) {
    ThrowError(name, "body", std::to_string(body.remaining()) + " bytes after the last element (wrong element count?)");
  }
  if (h.format == PlyFormat::kAscii && !body.AtEnd()) {
    ThrowError(name, "body", "extra data after the last element (wrong element count?)");
  }
  return mesh;
}


TriangleMesh ReadPly(const std::string& path) { return ParsePly(ReadFileToString(path), path); }

namespace {

template <typename T>
void PutBinary(std::string* out, T v, bool big_endian) {
  char buf[sizeof(T)];
  std::memcpy(buf, &v, sizeof(T));
  if (big_endian) {
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(buf[i], buf[sizeof(T) - 1 - i]);
  }
  out->append(buf, sizeof(T));
}

void PutFloat(std::string* out, float v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  out->append(buf);
}

}  // namespace

std::string SerializePly(const TriangleMesh& mesh, PlyFormat format, const std::string& comment) {
  const std::string problem = mesh.Check();
  if (!problem.empty()) ThrowError("", "mesh", problem);
  std::string out;
  out += "ply\n";
  out += format == PlyFormat::kAscii ? "format ascii 1.0\n"
         : format == PlyFormat::kBinaryLittleEndian ? "format binary_little_endian 1.0\n"
                                                     : "format binary_big_endian 1.0\n";
  if (!comment.empty()) out += "comment " + comment + "\n";
  if (!mesh.texture_file.empty()) out += "comment TextureFile " + mesh.texture_file + "\n";
  out += "element vertex " + std::to_string(mesh.vertices.size()) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (mesh.HasNormals()) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (mesh.HasColors()) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (mesh.HasTexcoords()) out += "property float texture_u\nproperty float texture_v\n";
  if (!mesh.faces.empty()) {
    out += "element face " + std::to_string(mesh.faces.size()) + "\n";
    out += "property list uchar int vertex_indices\n";
  }
  out += "end_header\n";
  const bool big = format == PlyFormat::kBinaryBigEndian;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    std::vector<float> f = {mesh.vertices[i].x(), mesh.vertices[i].y(), mesh.vertices[i].z()};
    if (mesh.HasNormals()) f.insert(f.end(), {mesh.normals[i].x(), mesh.normals[i].y(), mesh.normals[i].z()});
    if (format == PlyFormat::kAscii) {
      for (size_t k = 0; k < f.size(); ++k) {
        if (k) out += ' ';
        PutFloat(&out, f[k]);
      }
      if (mesh.HasColors()) {
        for (int c = 0; c < 3; ++c) out += ' ' + std::to_string(mesh.colors[i][c]);
      }
      if (mesh.HasTexcoords()) {
        out += ' ';
        PutFloat(&out, mesh.texcoords[i].x());
        out += ' ';
        PutFloat(&out, mesh.texcoords[i].y());
      }
      out += '\n';
    } else {
      for (float v : f) PutBinary(&out, v, big);
      if (mesh.HasColors()) out.append(reinterpret_cast<const char*>(mesh.colors[i].data()), 3);
      if (mesh.HasTexcoords()) {
        PutBinary(&out, mesh.texcoords[i].x(), big);
        PutBinary(&out, mesh.texcoords[i].y(), big);
      }
    }
  }
  for (const Eigen::Vector3i& f : mesh.faces) {
    if (format == PlyFormat::kAscii) {
      out += "3 " + std::to_string(f[0]) + ' ' + std::to_string(f[1]) + ' ' + std::to_string(f[2]) + '\n';
    } else {
      out += static_cast<char>(3);
      for (int k = 0; k < 3; ++k) PutBinary<int32_t>(&out, f[k], big);
    }
  }
  return out;
}

void WritePly(const std::string& path, const TriangleMesh& mesh, PlyFormat format,
              const std::string& comment) {
  WriteSerializedAtomic(path, [&]() { return SerializePly(mesh, format, comment); });
}

}  // namespace dlppf
