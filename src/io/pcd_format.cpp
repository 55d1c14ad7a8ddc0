// PCD, the Point Cloud Library's format (pointclouds.org "The PCD (Point Cloud
// Data) file format"): v0.5 (".5") and v0.7 headers, VIEWPOINT optional, DATA
// ascii, binary (row-major packed records) and binary_compressed (two uint32 sizes,
// then LZF (Lehmann's liblzf) of the fields stored column by column, as PCL's
// PCDWriter::writeBinaryCompressed does). We keep x y z, normal_x/y/z and intensity.

#include <lzf.h>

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

struct Field {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::size_t count = 1;
  std::size_t offset = 0;  // within a packed record
};

double load_field(const char* p, const Field& f) {
  // PCD binary data is little endian (PCL writes the host order, x86 everywhere).
  constexpr bool be = false;
  switch (f.type) {
    case 'F': return f.size == 4 ? static_cast<double>(load<float>(p, be)) : load<double>(p, be);
    case 'I':
      switch (f.size) {
        case 1: return load<std::int8_t>(p, be);
        case 2: return load<std::int16_t>(p, be);
        case 4: return load<std::int32_t>(p, be);
        default: return static_cast<double>(load<std::int64_t>(p, be));
      }
    default:
      switch (f.size) {
        case 1: return load<std::uint8_t>(p, be);
        case 2: return load<std::uint16_t>(p, be);
        case 4: return load<std::uint32_t>(p, be);
        default: return static_cast<double>(load<std::uint64_t>(p, be));
      }
  }
}

struct Layout {
  int xyz[3] = {-1, -1, -1};
  int normal[3] = {-1, -1, -1};
  int intensity = -1;
};

Layout map_fields(const std::vector<Field>& fields) {
  Layout m;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::string n = lower(fields[i].name);
    const int idx = static_cast<int>(i);
    int* slot = nullptr;
    if (n == "x") slot = &m.xyz[0];
    else if (n == "y") slot = &m.xyz[1];
    else if (n == "z") slot = &m.xyz[2];
    else if (n == "normal_x") slot = &m.normal[0];
    else if (n == "normal_y") slot = &m.normal[1];
    else if (n == "normal_z") slot = &m.normal[2];
    else if (n == "intensity") slot = &m.intensity;
    if (slot != nullptr && *slot < 0) *slot = idx;
  }
  if (m.normal[0] < 0 || m.normal[1] < 0 || m.normal[2] < 0) m.normal[0] = m.normal[1] = m.normal[2] = -1;
  return m;
}

void store_point(ParseResult& r, const Layout& m, const double* v) {
  PointCloud& cloud = r.cloud;
  r.add_xyz(v[m.xyz[0]], v[m.xyz[1]], v[m.xyz[2]]);
  if (m.normal[0] >= 0)
    cloud.normals.emplace_back(narrow_to_float(v[m.normal[0]]), narrow_to_float(v[m.normal[1]]),
                               narrow_to_float(v[m.normal[2]]));
  if (m.intensity >= 0) cloud.intensity.push_back(narrow_to_float(v[m.intensity]));
}

}  // namespace

void parse_pcd(std::span<const char> bytes, const std::string& name, ParseResult& out) {
  if (bytes.empty()) throw ParseError(name, ParseError::Where::kByte, 0, "empty file");
  LineCursor cur(std::string_view(bytes.data(), bytes.size()), name);
  std::vector<Field> fields;
  std::optional<std::size_t> width, height, points;
  std::string data_kind;
  bool have_size = false, have_type = false;
  std::size_t fields_line = 0;
  while (data_kind.empty()) {
    if (!cur.next()) cur.fail("unexpected end of file in header (no DATA line)");
    std::string_view line = cur.line();
    std::string_view kw, tok;
    if (!next_token(line, kw) || kw.front() == '#') continue;
    std::vector<std::string_view> args;
    while (next_token(line, tok)) args.push_back(tok);
    auto one_count = [&](std::optional<std::size_t>& count) {
      std::size_t v = 0;
      if (args.size() != 1 || !parse_number(args[0], v)) cur.fail(std::string(kw) + " needs one non-negative integer");
      count = v;
    };
    if (kw == "VERSION") {
      if (args.size() != 1 || (args[0] != ".5" && args[0] != "0.5" && args[0] != ".7" && args[0] != "0.7"))
        cur.fail("unsupported PCD VERSION (expected .5, 0.5, .7 or 0.7)");
    } else if (kw == "FIELDS" || kw == "COLUMNS") {
      if (args.empty()) cur.fail("FIELDS needs at least one name");
      fields.clear();
      for (auto a : args) fields.push_back(Field{std::string(a)});
      fields_line = cur.line_number();
    } else if (kw == "SIZE" || kw == "TYPE" || kw == "COUNT") {
      if (fields.empty()) cur.fail(std::string(kw) + " before FIELDS");
      if (args.size() != fields.size())
        cur.fail(std::string(kw) + " has " + std::to_string(args.size()) + " entries for " +
                 std::to_string(fields.size()) + " fields");
      for (std::size_t i = 0; i < args.size(); ++i) {
        if (kw == "TYPE") {
          if (args[i].size() != 1 || (args[i][0] != 'F' && args[i][0] != 'I' && args[i][0] != 'U'))
            cur.fail("unknown TYPE " + quote(args[i]) + " (expected F, I or U)");
          fields[i].type = args[i][0];
        } else {
          std::size_t v = 0;
          if (!parse_number(args[i], v) || v == 0 || v > 1000000)
            cur.fail("bad " + std::string(kw) + " " + quote(args[i]));
          (kw == "SIZE" ? fields[i].size : fields[i].count) = v;
        }
      }
      have_size = have_size || kw == "SIZE";
      have_type = have_type || kw == "TYPE";
    } else if (kw == "WIDTH") {
      one_count(width);
    } else if (kw == "HEIGHT") {
      one_count(height);
    } else if (kw == "POINTS") {
      one_count(points);
    } else if (kw == "VIEWPOINT") {
      double v = 0;
      if (args.size() != 7) cur.fail("VIEWPOINT needs 7 numbers");
      for (auto a : args)
        if (!parse_number(a, v)) cur.fail("not a number in VIEWPOINT: " + quote(a));
    } else if (kw == "DATA") {
      if (args.size() != 1) cur.fail("DATA needs one kind");
      data_kind = std::string(args[0]);
      if (data_kind != "ascii" && data_kind != "binary" && data_kind != "binary_compressed")
        cur.fail("unknown DATA kind " + quote(args[0]) + " (expected ascii, binary or binary_compressed)");
    } else {
      cur.fail("unknown header keyword " + quote(kw));
    }
  }
  if (fields.empty()) cur.fail("header has no FIELDS line");
  if (!have_size || !have_type) cur.fail("header needs SIZE and TYPE lines");
  std::size_t record = 0;
  for (auto& f : fields) {
    const bool ok = f.type == 'F' ? (f.size == 4 || f.size == 8)
                                  : (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8);
    if (!ok)
      throw ParseError(name, ParseError::Where::kLine, fields_line,
                       "field " + f.name + ": TYPE " + f.type + " with SIZE " + std::to_string(f.size) +
                           " is not a valid combination");
    f.offset = record;
    record += f.size * f.count;
  }
  if (!points) {
    if (!width) cur.fail("header has neither POINTS nor WIDTH");
    if (height.value_or(1) != 0 && *width > 0xffffffffu / height.value_or(1)) cur.fail("WIDTH x HEIGHT too large");
    points = *width * height.value_or(1);
  } else if (width && height && *height != 0 && (*width > *points / *height || *width * *height != *points)) {
    cur.fail("POINTS " + std::to_string(*points) + " != WIDTH x HEIGHT");
  }
  const Layout m = map_fields(fields);
  for (int a = 0; a < 3; ++a)
    if (m.xyz[a] < 0)
      throw ParseError(name, ParseError::Where::kLine, fields_line,
                       std::string("FIELDS has no ") + "xyz"[a]);
  // The first element of each field is what we keep; its index in a flat record of values.
  std::vector<std::size_t> first_value(fields.size());
  std::size_t values_per_point = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    first_value[i] = values_per_point;
    values_per_point += fields[i].count;
  }
  const std::size_t n = *points;
  // Double coordinates (TYPE F SIZE 8, georeferenced clouds) are kept exactly (docs/io.md).
  for (int a = 0; a < 3; ++a)
    out.keep64 = out.keep64 || (fields[m.xyz[a]].type == 'F' && fields[m.xyz[a]].size == 8);
  PointCloud& cloud = out.cloud;
  // Reserve only what the bytes present can hold (an ASCII value is at least "0 "), so a
  // header that lies about POINTS cannot make us allocate.
  const std::size_t min_point_bytes = data_kind == "ascii" ? 2 * values_per_point : std::max<std::size_t>(record, 1);
  const std::size_t fit = data_kind == "binary_compressed" ? 0 : (bytes.size() - cur.rest_offset()) / min_point_bytes;
  cloud.reserve(std::min(n, fit));
  if (out.keep64) out.xyz64.reserve(std::min(n, fit));
  std::vector<double> v(fields.size());

  if (data_kind == "ascii") {
    for (std::size_t k = 0; k < n; ++k) {
      do {
        if (!cur.next())
          cur.fail("unexpected end of file: header promised " + std::to_string(n) + " points, found " +
                   std::to_string(k));
      } while (cur.line().find_first_not_of(" \t\r") == std::string_view::npos);
      std::string_view line = cur.line();
      std::string_view tok;
      for (std::size_t i = 0; i < fields.size(); ++i)
        for (std::size_t c = 0; c < fields[i].count; ++c) {
          if (!next_token(line, tok))
            cur.fail("too few values: expected " + std::to_string(values_per_point) + " per point");
          double x = 0;
          bool ok;
          if (fields[i].type == 'F' && fields[i].size == 4) {
            float fx = 0;
            ok = parse_number(tok, fx);
            x = fx;
          } else {
            ok = parse_number(tok, x);
          }
          if (!ok) cur.fail("not a number: " + quote(tok) + " in field " + fields[i].name);
          if (c == 0) v[i] = x;
        }
      if (next_token(line, tok)) cur.fail("extra value " + quote(tok) + " after " + std::to_string(values_per_point));
      store_point(out, m, v.data());
    }
    return;
  }

  const std::size_t offset = cur.rest_offset();
  const std::size_t avail = bytes.size() - offset;
  if (data_kind == "binary") {
    if (record == 0 || avail / record < n)
      throw ParseError(name, ParseError::Where::kByte, offset + (record ? (avail / record) * record : 0),
                       "unexpected end of file: header promised " + std::to_string(n) + " points of " +
                           std::to_string(record) + " bytes, found " + std::to_string(record ? avail / record : 0));
    const char* base = bytes.data() + offset;
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t i = 0; i < fields.size(); ++i) v[i] = load_field(base + k * record + fields[i].offset, fields[i]);
      store_point(out, m, v.data());
    }
    return;
  }

  // binary_compressed
  if (avail < 8) throw ParseError(name, ParseError::Where::kByte, offset, "truncated compressed-data sizes");
  const std::uint32_t csize = load<std::uint32_t>(bytes.data() + offset, false);
  const std::uint32_t usize = load<std::uint32_t>(bytes.data() + offset + 4, false);
  if (csize > avail - 8)
    throw ParseError(name, ParseError::Where::kByte, offset,
                     "compressed size " + std::to_string(csize) + " exceeds the " + std::to_string(avail - 8) +
                         " bytes left in the file");
  if (record == 0 || n > 0xffffffffu / record || static_cast<std::size_t>(usize) != n * record)
    throw ParseError(name, ParseError::Where::kByte, offset + 4,
                     "uncompressed size " + std::to_string(usize) + " != points x record size " +
                         std::to_string(n * record));
  // LZF (liblzf lzf_d.c) cannot expand without bound: a literal run costs one control byte
  // per 1..32 bytes, a back reference 2 or 3 bytes for at most 264 output bytes. So csize bytes
  // decode to at most 88 x csize + 32 bytes; a header claiming more is a lie, refused before
  // anything is allocated (a 158-byte file claiming 1 GB used to cost 1 GB of zeroed memory).
  // A genuine stream of zeros expands ~88x and stays legal.
  const std::uint64_t max_out = 88ull * csize + 32ull;
  if (usize > max_out)
    throw ParseError(name, ParseError::Where::kByte, offset + 4,
                     "uncompressed size " + std::to_string(usize) + " cannot come from " + std::to_string(csize) +
                         " bytes of LZF data (at most " + std::to_string(max_out) + ")");
  std::vector<char> raw(usize);
  if (usize > 0) {
    const unsigned got = lzf_decompress(bytes.data() + offset + 8, csize, raw.data(), usize);
    if (got != usize)
      throw ParseError(name, ParseError::Where::kByte, offset + 8,
                       "LZF data is corrupt (decompressed " + std::to_string(got) + " of " + std::to_string(usize) +
                           " bytes)");
  }
  // Column-major: field i occupies n * size * count bytes starting at n * offset_i.
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t i = 0; i < fields.size(); ++i)
      v[i] = load_field(raw.data() + n * fields[i].offset + k * fields[i].size * fields[i].count, fields[i]);
    store_point(out, m, v.data());
  }
}

std::string serialize_pcd(const PointCloud& cloud, WriteOptions::Encoding encoding,
                          const std::vector<Eigen::Vector3d>* xyz64) {
  using E = WriteOptions::Encoding;
  if (encoding == E::kBinaryBigEndian)
    throw InvalidArgument("encoding binary_be is PLY only; PCD allows ascii, binary, compressed");
  const std::size_t n = cloud.size();
  const bool f64 = xyz64 != nullptr;  // x y z as TYPE F SIZE 8 (exact double coordinates)
  std::vector<std::string> names = {"x", "y", "z"};
  if (cloud.has_normals()) names.insert(names.end(), {"normal_x", "normal_y", "normal_z"});
  if (cloud.has_intensity()) names.push_back("intensity");
  const std::size_t nf = names.size();
  auto fsize = [&](std::size_t f) -> std::size_t { return f64 && f < 3 ? 8 : 4; };
  std::string out = "# .PCD v0.7 - Point Cloud Data file format (written by rescuemap, metres)\nVERSION 0.7\nFIELDS";
  for (const auto& s : names) out += " " + s;
  out += "\nSIZE";
  for (std::size_t i = 0; i < nf; ++i) out += " " + std::to_string(fsize(i));
  out += "\nTYPE";
  for (std::size_t i = 0; i < nf; ++i) out += " F";
  out += "\nCOUNT";
  for (std::size_t i = 0; i < nf; ++i) out += " 1";
  out += "\nWIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) +
         "\nDATA " + (encoding == E::kAscii ? "ascii" : encoding == E::kBinary ? "binary" : "binary_compressed") +
         "\n";
  auto value = [&](std::size_t i, std::size_t f) -> float {
    if (f < 3) return cloud.points[i][static_cast<int>(f)];
    if (cloud.has_normals() && f < 6) return cloud.normals[i][static_cast<int>(f - 3)];
    return cloud.intensity[i];
  };
  auto put = [&](std::string& o, std::size_t i, std::size_t f) {
    if (f64 && f < 3) store(o, (*xyz64)[i][static_cast<int>(f)], false);
    else store(o, value(i, f), false);
  };
  std::size_t record = 0;
  for (std::size_t f = 0; f < nf; ++f) record += fsize(f);
  if (encoding == E::kAscii) {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t f = 0; f < nf; ++f) {
        if (f > 0) out += ' ';
        if (f64 && f < 3) append_number(out, (*xyz64)[i][static_cast<int>(f)]);
        else append_number(out, value(i, f));
      }
      out += '\n';
    }
  } else if (encoding == E::kBinary) {
    out.reserve(out.size() + n * record);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t f = 0; f < nf; ++f) put(out, i, f);
  } else {
    std::string raw;
    raw.reserve(n * record);
    for (std::size_t f = 0; f < nf; ++f)
      for (std::size_t i = 0; i < n; ++i) put(raw, i, f);
    // LZF can expand incompressible data slightly; this bound is from lzf.h (len + len/16 + 64 is ample).
    std::string packed(raw.size() + raw.size() / 16 + 64, '\0');
    unsigned csize = 0;
    if (!raw.empty()) {
      csize = lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), packed.data(),
                           static_cast<unsigned>(packed.size()));
      if (csize == 0) throw InvalidArgument("PCD: LZF compression failed (cloud too large?)");
    }
    store(out, static_cast<std::uint32_t>(csize), false);
    store(out, static_cast<std::uint32_t>(raw.size()), false);
    out.append(packed.data(), csize);
  }
  return out;
}

}  // namespace rescuemap::io_detail
