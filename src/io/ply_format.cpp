// PLY (Turk 1994; Bourke's description http://paulbourke.net/dataformats/ply/):
// ascii, binary_little_endian and binary_big_endian, every scalar type, list
// properties, and any number of elements before or after "vertex". Elements after
// the vertices (faces, the Stanford scanner's range_grid) are not read at all;
// elements before them are skipped instance by instance. We keep x y z, normals
// (nx ny nz or normal_x ...) and one intensity-like scalar.

#include <array>
#include <cstdint>
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "detail/binary.hpp"
#include "detail/formats.hpp"
#include "detail/text.hpp"

namespace rescuemap::io_detail {

namespace {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<PlyType> ply_type(std::string_view s) {
  if (s == "char" || s == "int8") return PlyType::kInt8;
  if (s == "uchar" || s == "uint8") return PlyType::kUint8;
  if (s == "short" || s == "int16") return PlyType::kInt16;
  if (s == "ushort" || s == "uint16") return PlyType::kUint16;
  if (s == "int" || s == "int32") return PlyType::kInt32;
  if (s == "uint" || s == "uint32") return PlyType::kUint32;
  if (s == "float" || s == "float32") return PlyType::kFloat32;
  if (s == "double" || s == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

std::size_t type_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUint8: return 1;
    case PlyType::kInt16: case PlyType::kUint16: return 2;
    case PlyType::kInt32: case PlyType::kUint32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

bool is_integer(PlyType t) { return t != PlyType::kFloat32 && t != PlyType::kFloat64; }

double load_as_double(const char* p, PlyType t, bool be) {
  switch (t) {
    case PlyType::kInt8: return load<std::int8_t>(p, be);
    case PlyType::kUint8: return load<std::uint8_t>(p, be);
    case PlyType::kInt16: return load<std::int16_t>(p, be);
    case PlyType::kUint16: return load<std::uint16_t>(p, be);
    case PlyType::kInt32: return load<std::int32_t>(p, be);
    case PlyType::kUint32: return load<std::uint32_t>(p, be);
    case PlyType::kFloat32: return load<float>(p, be);
    case PlyType::kFloat64: return load<double>(p, be);
  }
  return 0;
}

struct Property {
  std::string name;
  PlyType type;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> props;
};

enum class Encoding { kAscii, kLittle, kBig };

// Which vertex property feeds which cloud field (-1 = absent).
struct VertexMap {
  int xyz[3] = {-1, -1, -1};
  int normal[3] = {-1, -1, -1};
  int intensity = -1;
};

VertexMap map_vertex(const Element& v, const std::string& name, std::size_t header_line) {
  VertexMap m;
  for (std::size_t i = 0; i < v.props.size(); ++i) {
    const std::string n = lower(v.props[i].name);
    const int idx = static_cast<int>(i);
    int* slot = nullptr;
    if (n == "x") slot = &m.xyz[0];
    else if (n == "y") slot = &m.xyz[1];
    else if (n == "z") slot = &m.xyz[2];
    else if (n == "nx" || n == "normal_x") slot = &m.normal[0];
    else if (n == "ny" || n == "normal_y") slot = &m.normal[1];
    else if (n == "nz" || n == "normal_z") slot = &m.normal[2];
    else if (n == "intensity" || n == "scalar_intensity" || n == "reflectance" || n == "scalar_reflectance")
      slot = &m.intensity;
    if (slot == nullptr || *slot >= 0) continue;
    if (v.props[i].is_list)
      throw ParseError(name, ParseError::Where::kLine, header_line,
                       "vertex property '" + v.props[i].name + "' is a list, expected a scalar");
    *slot = idx;
  }
  for (int a = 0; a < 3; ++a)
    if (m.xyz[a] < 0)
      throw ParseError(name, ParseError::Where::kLine, header_line,
                       std::string("element vertex has no property ") + "xyz"[a]);
  const bool any_n = m.normal[0] >= 0 || m.normal[1] >= 0 || m.normal[2] >= 0;
  const bool all_n = m.normal[0] >= 0 && m.normal[1] >= 0 && m.normal[2] >= 0;
  if (any_n && !all_n) m.normal[0] = m.normal[1] = m.normal[2] = -1;  // partial normals: ignore
  return m;
}

void store_vertex(ParseResult& r, const VertexMap& m, const double* vals) {
  PointCloud& cloud = r.cloud;
  r.add_xyz(vals[m.xyz[0]], vals[m.xyz[1]], vals[m.xyz[2]]);
  if (m.normal[0] >= 0)
    cloud.normals.emplace_back(narrow_to_float(vals[m.normal[0]]), narrow_to_float(vals[m.normal[1]]),
                               narrow_to_float(vals[m.normal[2]]));
  if (m.intensity >= 0) cloud.intensity.push_back(narrow_to_float(vals[m.intensity]));
}

// ASCII: one element instance per line, as every PLY writer does.
void read_ascii(LineCursor& cur, const std::vector<Element>& elements, std::size_t vertex_el,
                const VertexMap& m, ParseResult& cloud) {
  const Element& vertex = elements[vertex_el];
  std::vector<double> vals(vertex.props.size());
  for (std::size_t e = 0; e <= vertex_el; ++e) {
    const Element& el = elements[e];
    for (std::size_t k = 0; k < el.count; ++k) {
      if (!cur.next())
        cur.fail("unexpected end of file: element " + el.name + " promised " + std::to_string(el.count) +
                 " lines, found " + std::to_string(k));
      std::string_view line = cur.line();
      std::string_view tok;
      for (std::size_t p = 0; p < el.props.size(); ++p) {
        const Property& prop = el.props[p];
        std::size_t items = 1;
        if (prop.is_list) {
          if (!next_token(line, tok)) cur.fail("missing list count for property " + prop.name);
          if (!parse_number(tok, items)) cur.fail("bad list count " + quote(tok) + " for property " + prop.name);
        }
        for (std::size_t i = 0; i < items; ++i) {
          if (!next_token(line, tok))
            cur.fail("too few values: element " + el.name + " needs property " + prop.name);
          double v = 0;
          bool ok = false;
          if (is_integer(prop.type)) {
            long long iv = 0;
            ok = parse_number(tok, iv);
            v = static_cast<double>(iv);
          } else if (prop.type == PlyType::kFloat32) {
            float fv = 0;
            ok = parse_number(tok, fv);
            v = fv;
          } else {
            ok = parse_number(tok, v);
          }
          if (!ok) cur.fail("not a number: " + quote(tok) + " for property " + prop.name);
          if (e == vertex_el && !prop.is_list) vals[p] = v;
        }
      }
      if (next_token(line, tok)) cur.fail("extra value " + quote(tok) + " after the properties of " + el.name);
      if (e == vertex_el) store_vertex(cloud, m, vals.data());
    }
  }
}

void read_binary(std::span<const char> bytes, std::size_t offset, bool be, const std::vector<Element>& elements,
                 std::size_t vertex_el, const VertexMap& m, ParseResult& cloud, const std::string& name) {
  const Element& vertex = elements[vertex_el];
  std::vector<double> vals(vertex.props.size());
  auto need = [&](std::size_t n, const std::string& what) {
    if (bytes.size() - offset < n)
      throw ParseError(name, ParseError::Where::kByte, offset,
                       "unexpected end of file reading " + what);
  };
  for (std::size_t e = 0; e <= vertex_el; ++e) {
    const Element& el = elements[e];
    // Fast bound check for fixed-size records: the whole element must be present.
    bool fixed = true;
    std::size_t record = 0;
    for (const Property& p : el.props) {
      fixed = fixed && !p.is_list;
      record += type_size(p.type);
    }
    if (fixed && record > 0 && (bytes.size() - offset) / record < el.count) {
      const std::size_t have = (bytes.size() - offset) / record;
      throw ParseError(name, ParseError::Where::kByte, offset + have * record,
                       "unexpected end of file: element " + el.name + " promised " + std::to_string(el.count) +
                           " records, found " + std::to_string(have));
    }
    if (fixed && e != vertex_el) {
      offset += record * el.count;
      continue;
    }
    for (std::size_t k = 0; k < el.count; ++k) {
      for (std::size_t p = 0; p < el.props.size(); ++p) {
        const Property& prop = el.props[p];
        if (prop.is_list) {
          const std::size_t cs = type_size(prop.count_type);
          need(cs, "list count of " + prop.name);
          const double c = load_as_double(bytes.data() + offset, prop.count_type, be);
          if (c < 0) throw ParseError(name, ParseError::Where::kByte, offset, "negative list count");
          offset += cs;
          const std::size_t n = static_cast<std::size_t>(c);
          const std::size_t isz = type_size(prop.type);
          if ((bytes.size() - offset) / isz < n)
            throw ParseError(name, ParseError::Where::kByte, offset, "unexpected end of file in list " + prop.name);
          offset += n * isz;
        } else {
          const std::size_t sz = type_size(prop.type);
          need(sz, "property " + prop.name);
          if (e == vertex_el) vals[p] = load_as_double(bytes.data() + offset, prop.type, be);
          offset += sz;
        }
      }
      if (e == vertex_el) store_vertex(cloud, m, vals.data());
    }
  }
}

}  // namespace

void parse_ply(std::span<const char> bytes, const std::string& name, ParseResult& out) {
  LineCursor cur(std::string_view(bytes.data(), bytes.size()), name);
  if (bytes.empty()) throw ParseError(name, ParseError::Where::kByte, 0, "empty file");
  if (!cur.next()) cur.fail("not a PLY file (first line must be 'ply')");
  // PDAL's simple_text.ply starts "ply " (a trailing space); PCL and Open3D accept it, so do we.
  std::string_view magic = cur.line();
  while (!magic.empty() && is_space(magic.back())) magic.remove_suffix(1);
  if (magic != "ply") cur.fail("not a PLY file (first line must be 'ply')");
  if (magic.size() != cur.line().size())
    out.warnings.push_back(name + ":1: trailing whitespace after 'ply' accepted");
  std::optional<Encoding> enc;
  std::vector<Element> elements;
  bool ended = false;
  std::size_t vertex_line = 0;
  while (!ended && cur.next()) {
    std::string_view line = cur.line();
    std::string_view kw;
    if (!next_token(line, kw)) continue;
    if (kw == "comment" || kw == "obj_info") continue;
    std::string_view a, b, c;
    if (kw == "format") {
      if (!next_token(line, a) || !next_token(line, b)) cur.fail("format line needs a kind and a version");
      if (b != "1.0") cur.fail("unsupported PLY version " + quote(b));
      if (a == "ascii") enc = Encoding::kAscii;
      else if (a == "binary_little_endian") enc = Encoding::kLittle;
      else if (a == "binary_big_endian") enc = Encoding::kBig;
      else cur.fail("unknown PLY format " + quote(a));
    } else if (kw == "element") {
      Element el;
      if (!next_token(line, a) || !next_token(line, b)) cur.fail("element line needs a name and a count");
      el.name = std::string(a);
      if (!parse_number(b, el.count)) cur.fail("bad element count " + quote(b));
      if (el.name == "vertex") vertex_line = cur.line_number();
      elements.push_back(std::move(el));
    } else if (kw == "property") {
      if (elements.empty()) cur.fail("property before any element");
      Property p;
      if (!next_token(line, a)) cur.fail("property line needs a type");
      if (a == "list") {
        p.is_list = true;
        if (!next_token(line, b) || !next_token(line, c)) cur.fail("list property needs count and item types");
        const auto ct = ply_type(b), it = ply_type(c);
        if (!ct || !is_integer(*ct)) cur.fail("bad list count type " + quote(b));
        if (!it) cur.fail("unknown property type " + quote(c));
        p.count_type = *ct;
        p.type = *it;
      } else {
        const auto t = ply_type(a);
        if (!t) cur.fail("unknown property type " + quote(a));
        p.type = *t;
      }
      if (!next_token(line, b)) cur.fail("property line needs a name");
      p.name = std::string(b);
      elements.back().props.push_back(std::move(p));
    } else if (kw == "end_header") {
      ended = true;
    } else {
      // Blender 2.47's Wuson.ply has a header line without a keyword; pcl_ply2pcd warns and
      // reads on. A line we do not know cannot describe data we must skip: ignoring it is safe.
      out.warnings.push_back(name + ":" + std::to_string(cur.line_number()) + ": unknown header keyword " +
                             quote(kw) + " ignored");
    }
  }
  if (!ended) cur.fail("unexpected end of file in header (no end_header)");
  if (!enc) cur.fail("header has no format line");
  std::size_t vertex_el = elements.size();
  for (std::size_t e = 0; e < elements.size(); ++e)
    if (elements[e].name == "vertex") {
      vertex_el = e;
      break;
    }
  if (vertex_el == elements.size()) cur.fail("no element vertex in header");
  const VertexMap m = map_vertex(elements[vertex_el], name, vertex_line);

  const std::size_t n = elements[vertex_el].count;
  // Double coordinates (georeferenced clouds: "property double x") are kept exactly (docs/io.md).
  for (int a = 0; a < 3; ++a)
    out.keep64 = out.keep64 || elements[vertex_el].props[static_cast<std::size_t>(m.xyz[a])].type == PlyType::kFloat64;
  // Cap the reservation by what the bytes present can hold (an ASCII value is at least "0 ",
  // a binary vertex at least its scalar properties), so a lying header cannot exhaust memory.
  std::size_t min_vertex = 0;
  for (const Property& p : elements[vertex_el].props) min_vertex += *enc == Encoding::kAscii ? 2 : type_size(p.type);
  const std::size_t fit = (bytes.size() - cur.rest_offset()) / std::max<std::size_t>(min_vertex, 1);
  out.cloud.reserve(std::min(n, fit));
  if (out.keep64) out.xyz64.reserve(std::min(n, fit));
  if (*enc == Encoding::kAscii)
    read_ascii(cur, elements, vertex_el, m, out);
  else
    read_binary(bytes, cur.rest_offset(), *enc == Encoding::kBig, elements, vertex_el, m, out, name);
}

std::string serialize_ply(const PointCloud& cloud, WriteOptions::Encoding encoding,
                          const std::vector<Eigen::Vector3d>* xyz64) {
  using E = WriteOptions::Encoding;
  if (encoding == E::kBinaryCompressed)
    throw InvalidArgument("encoding binary_compressed is PCD only; PLY allows ascii, binary, binary_be");
  std::string out = "ply\nformat ";
  out += encoding == E::kAscii ? "ascii" : encoding == E::kBinary ? "binary_little_endian" : "binary_big_endian";
  out += " 1.0\ncomment written by rescuemap (metres, right-handed, z up)\nelement vertex ";
  out += std::to_string(cloud.size());
  const bool f64 = xyz64 != nullptr;  // exact double coordinates
  out += f64 ? "\nproperty double x\nproperty double y\nproperty double z\n"
             : "\nproperty float x\nproperty float y\nproperty float z\n";
  if (cloud.has_normals()) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (cloud.has_intensity()) out += "property float intensity\n";
  out += "end_header\n";
  const std::size_t fields = 3 + (cloud.has_normals() ? 3 : 0) + (cloud.has_intensity() ? 1 : 0);
  std::array<float, 7> f{};
  const bool be = encoding == E::kBinaryBigEndian;
  out.reserve(out.size() + cloud.size() * fields * (encoding == E::kAscii ? 11 : 4));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    std::size_t k = 0;
    for (int a = 0; a < 3; ++a) f[k++] = cloud.points[i][a];
    if (cloud.has_normals())
      for (int a = 0; a < 3; ++a) f[k++] = cloud.normals[i][a];
    if (cloud.has_intensity()) f[k++] = cloud.intensity[i];
    for (std::size_t j = 0; j < fields; ++j) {
      if (f64 && j < 3) {
        const double d = (*xyz64)[i][static_cast<int>(j)];
        if (encoding == E::kAscii) {
          if (j > 0) out += ' ';
          append_number(out, d);
        } else {
          store(out, d, be);
        }
        continue;
      }
      if (encoding == E::kAscii) {
        if (j > 0) out += ' ';
        append_number(out, f[j]);
      } else {
        store(out, f[j], be);
      }
    }
    if (encoding == E::kAscii) out += '\n';
  }
  return out;
}

}  // namespace rescuemap::io_detail
