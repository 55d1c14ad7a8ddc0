// PLY, PCD and KITTI .bin: hand-built files of every encoding, round trips
// (bit-exact for every format we write), and bad input with byte offsets.

#include <gtest/gtest.h>

#include <lzf.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

#include "io_test_util.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/io_error.hpp"

using namespace rescuemap;
using rescuemap::testing::expect_parse_error;
using rescuemap::testing::read_all;
using rescuemap::testing::TempDir;
using rescuemap::testing::write_text;
using W = ParseError::Where;
using Enc = WriteOptions::Encoding;

namespace {

template <typename T>
void put(std::string& s, T v, bool big = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  s.append(b, sizeof(T));
}

PointCloud random_cloud(std::size_t n, bool intensity, bool normals, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-50.0f, 50.0f);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.points.emplace_back(u(rng), u(rng), u(rng));
    if (intensity) c.intensity.push_back(std::abs(u(rng)));
    if (normals) c.normals.push_back(Point3f(u(rng), u(rng), u(rng)).normalized());
  }
  // Values that stress exact printing: denormal-ish, huge, negative zero.
  c.points[0] = Point3f(1e-30f, -0.0f, 3.4e38f);
  c.points[1] = Point3f(0.1f, 1.0f / 3.0f, -123456.789f);
  return c;
}

void expect_bit_exact(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.has_intensity(), b.has_intensity());
  ASSERT_EQ(a.has_normals(), b.has_normals());
  EXPECT_EQ(std::memcmp(a.points.data(), b.points.data(), a.size() * sizeof(Point3f)), 0);
  if (a.has_intensity()) {
    EXPECT_EQ(std::memcmp(a.intensity.data(), b.intensity.data(), a.size() * sizeof(float)), 0);
  }
  if (a.has_normals()) {
    EXPECT_EQ(std::memcmp(a.normals.data(), b.normals.data(), a.size() * sizeof(Point3f)), 0);
  }
}

}  // namespace

TEST(Ply, BinaryBigEndianDoublesAndOtherTypesWithElementsAround) {
  TempDir d;
  std::string s =
      "ply\nformat binary_big_endian 1.0\ncomment test\n"
      "element camera 1\nproperty uchar id\nproperty list uchar int stuff\n"
      "element vertex 2\nproperty double x\nproperty short y\nproperty float z\nproperty uint16 intensity\n"
      "property double nx\nproperty double ny\nproperty double nz\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  put<std::uint8_t>(s, 7);
  put<std::uint8_t>(s, 2);
  put<std::int32_t>(s, 11, true);
  put<std::int32_t>(s, 12, true);
  for (int i = 0; i < 2; ++i) {
    put<double>(s, 1.25 + i, true);
    put<std::int16_t>(s, static_cast<std::int16_t>(-3 - i), true);
    put<float>(s, 0.5f * static_cast<float>(i), true);
    put<std::uint16_t>(s, static_cast<std::uint16_t>(1000 + i), true);
    put<double>(s, 0, true);
    put<double>(s, 0, true);
    put<double>(s, 1, true);
  }
  put<std::uint8_t>(s, 3);  // face: truncated on purpose, never read
  const auto p = write_text(d / "be.ply", s);
  const PointCloud c = read_cloud(p);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_FLOAT_EQ(c.points[1].x(), 2.25f);
  EXPECT_FLOAT_EQ(c.points[1].y(), -4.0f);
  EXPECT_FLOAT_EQ(c.points[1].z(), 0.5f);
  ASSERT_TRUE(c.has_intensity());
  EXPECT_FLOAT_EQ(c.intensity[1], 1001.0f);
  ASSERT_TRUE(c.has_normals());
  EXPECT_FLOAT_EQ(c.normals[0].z(), 1.0f);
}

TEST(Ply, AsciiWithElementBeforeVertices) {
  TempDir d;
  const auto p = write_text(d / "a.ply",
                            "ply\nformat ascii 1.0\nelement meta 2\nproperty list uchar float v\n"
                            "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                            "property uchar red\nend_header\n"
                            "2 1.5 2.5\n0\n1 2 3 255\n4 5 6 0\n");
  const PointCloud c = read_cloud(p);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_FLOAT_EQ(c.points[1].z(), 6.0f);
  EXPECT_FALSE(c.has_intensity());
}

TEST(Ply, BadInput) {
  TempDir d;
  const std::string hdr = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  expect_parse_error([&] { read_cloud(write_text(d / "short.ply", hdr + "1 2 3\n4 5 6\n")); }, W::kLine, 9,
                     "short.ply", "promised 3");
  expect_parse_error([&] { read_cloud(write_text(d / "nan.ply", hdr + "1 2 3\n4 x 6\n1 1 1\n")); }, W::kLine, 9,
                     "nan.ply", "'x'");
  expect_parse_error([&] { read_cloud(write_text(d / "empty.ply", "")); }, W::kByte, 0, "empty.ply");
  expect_parse_error([&] { read_cloud(write_text(d / "magic.ply", "plx\n")); }, W::kLine, 1, "magic.ply");
  expect_parse_error(
      [&] {
        read_cloud(write_text(d / "type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\nend_header\n"));
      },
      W::kLine, 4, "type.ply", "flot");
  expect_parse_error(
      [&] {
        read_cloud(write_text(d / "noz.ply",
                              "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n"));
      },
      W::kLine, 3, "noz.ply", "no property z");
  expect_parse_error([&] { read_cloud(write_text(d / "nohdr.ply", "ply\nformat ascii 1.0\nelement vertex 1\n")); },
                     W::kLine, 3, "nohdr.ply", "end_header");
  expect_parse_error(
      [&] { read_cloud(write_text(d / "fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n")); }, W::kLine,
      2, "fmt.ply");
  // Binary: header promises 3 vertices of 12 bytes, the file holds 2 and a half.
  std::string b = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  const std::size_t data_start = b.size();
  for (int i = 0; i < 7; ++i) put<float>(b, 1.0f);
  expect_parse_error([&] { read_cloud(write_text(d / "trunc.ply", b)); }, W::kByte, data_start + 24, "trunc.ply",
                     "promised 3");
}

TEST(Pcd, AllDataKindsWithExtraFieldsAndCounts) {
  TempDir d;
  const std::string hdr_fields =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb intensity feat\nSIZE 4 4 8 4 2 1\nTYPE F F F U U I\nCOUNT 1 1 1 1 1 3\n"
      "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n";
  const float xs[2] = {1.5f, -2.5f}, ys[2] = {0.25f, 8.0f};
  const double zs[2] = {3.0, -0.125};
  // ascii
  const auto a = write_text(d / "a.pcd", hdr_fields + "DATA ascii\n1.5 0.25 3 4278190080 7 1 2 3\n-2.5 8 -0.125 0 9 -1 -2 -3\n");
  // binary (row-major records)
  std::string b = hdr_fields + "DATA binary\n";
  for (int i = 0; i < 2; ++i) {
    put<float>(b, xs[i]);
    put<float>(b, ys[i]);
    put<double>(b, zs[i]);
    put<std::uint32_t>(b, 0);
    put<std::uint16_t>(b, static_cast<std::uint16_t>(7 + 2 * i));
    for (int k = 0; k < 3; ++k) put<std::int8_t>(b, static_cast<std::int8_t>(k));
  }
  const auto bp = write_text(d / "b.pcd", b);
  // binary_compressed (column-major, LZF), built independently with liblzf here.
  std::string raw;
  for (int i = 0; i < 2; ++i) put<float>(raw, xs[i]);
  for (int i = 0; i < 2; ++i) put<float>(raw, ys[i]);
  for (int i = 0; i < 2; ++i) put<double>(raw, zs[i]);
  for (int i = 0; i < 2; ++i) put<std::uint32_t>(raw, 0);
  for (int i = 0; i < 2; ++i) put<std::uint16_t>(raw, static_cast<std::uint16_t>(7 + 2 * i));
  for (int i = 0; i < 6; ++i) put<std::int8_t>(raw, static_cast<std::int8_t>(i));
  std::string packed(raw.size() * 2 + 64, '\0');
  const unsigned cs = lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), packed.data(),
                                   static_cast<unsigned>(packed.size()));
  ASSERT_GT(cs, 0u);
  std::string c = hdr_fields + "DATA binary_compressed\n";
  put<std::uint32_t>(c, cs);
  put<std::uint32_t>(c, static_cast<std::uint32_t>(raw.size()));
  c.append(packed.data(), cs);
  const auto cp = write_text(d / "c.pcd", c);
  for (const auto& p : {a, bp, cp}) {
    const PointCloud r = read_cloud(p);
    ASSERT_EQ(r.size(), 2u) << p;
    for (int i = 0; i < 2; ++i) {
      EXPECT_FLOAT_EQ(r.points[static_cast<std::size_t>(i)].x(), xs[i]) << p;
      EXPECT_FLOAT_EQ(r.points[static_cast<std::size_t>(i)].y(), ys[i]) << p;
      EXPECT_FLOAT_EQ(r.points[static_cast<std::size_t>(i)].z(), static_cast<float>(zs[i])) << p;
      EXPECT_FLOAT_EQ(r.intensity[static_cast<std::size_t>(i)], 7.0f + 2.0f * static_cast<float>(i)) << p;
    }
  }
}

TEST(Pcd, BadInput) {
  TempDir d;
  const std::string h = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\n";
  expect_parse_error([&] { read_cloud(write_text(d / "kind.pcd", h + "DATA binary_zipped\n")); }, W::kLine, 9,
                     "kind.pcd", "binary_zipped");
  expect_parse_error([&] { read_cloud(write_text(d / "few.pcd", h + "DATA ascii\n1 2 3\n")); }, W::kLine, 10,
                     "few.pcd", "promised 3");
  expect_parse_error([&] { read_cloud(write_text(d / "tok.pcd", h + "DATA ascii\n1 2 3\n1 b 3\n1 2 3\n")); }, W::kLine,
                     11, "tok.pcd", "'b'");
  expect_parse_error([&] { read_cloud(write_text(d / "empty.pcd", "")); }, W::kByte, 0, "empty.pcd");
  expect_parse_error(
      [&] {
        read_cloud(write_text(d / "type.pcd",
                              "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nCOUNT 1 1 1\nPOINTS 1\nDATA ascii\n1 2 3\n"));
      },
      W::kLine, 4, "type.pcd", "'Q'");
  expect_parse_error(
      [&] {
        read_cloud(write_text(d / "size.pcd",
                              "VERSION .7\nFIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1\nDATA ascii\n1 2 3\n"));
      },
      W::kLine, 2, "size.pcd", "SIZE 2");
  std::string b = h + "DATA binary\n";
  const std::size_t start = b.size();
  for (int i = 0; i < 7; ++i) put<float>(b, 1.0f);
  expect_parse_error([&] { read_cloud(write_text(d / "trunc.pcd", b)); }, W::kByte, start + 24, "trunc.pcd",
                     "promised 3");
  std::string c = h + "DATA binary_compressed\n";
  const std::size_t cstart = c.size();
  put<std::uint32_t>(c, 1000);
  put<std::uint32_t>(c, 36);
  c += "xx";
  expect_parse_error([&] { read_cloud(write_text(d / "lzf.pcd", c)); }, W::kByte, cstart, "lzf.pcd", "exceeds");
  std::string e = h + "DATA binary_compressed\n";
  put<std::uint32_t>(e, 4);
  put<std::uint32_t>(e, 36);
  e += "\xff\xff\xff\xff";
  expect_parse_error([&] { read_cloud(write_text(d / "corrupt.pcd", e)); }, W::kByte, cstart + 8, "corrupt.pcd",
                     "corrupt");
}

TEST(KittiBin, ReadsRecordsAndRejectsTruncation) {
  TempDir d;
  std::string s;
  for (float v : {1.0f, 2.0f, 3.0f, 0.5f, -1.0f, -2.0f, -3.0f, 0.25f}) put<float>(s, v);
  const PointCloud c = read_cloud(write_text(d / "000000.bin", s));
  ASSERT_EQ(c.size(), 2u);
  EXPECT_FLOAT_EQ(c.points[1].z(), -3.0f);
  EXPECT_FLOAT_EQ(c.intensity[1], 0.25f);
  expect_parse_error([&] { read_cloud(write_text(d / "t.bin", s + "abc")); }, W::kByte, 32, "t.bin", "multiple of 16");
  expect_parse_error([&] { read_cloud(write_text(d / "e.bin", "")); }, W::kByte, 0, "e.bin", "empty");
}

struct RoundTripCase {
  const char* file;
  Enc encoding;
  bool intensity, normals;
};

class RoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(RoundTrip, WriteThenReadIsBitExact) {
  const RoundTripCase& rc = GetParam();
  TempDir d;
  const PointCloud c = random_cloud(500, rc.intensity, rc.normals, 42);
  WriteOptions w;
  w.encoding = rc.encoding;
  w.convert_3dtk_frame = false;  // .3d: keep the numbers, so the round trip is exact
  write_cloud(d / rc.file, c, w);
  ReadOptions r;
  r.convert_3dtk_frame = false;
  const PointCloud back = read_cloud(d / rc.file, r);
  expect_bit_exact(c, back);
}

INSTANTIATE_TEST_SUITE_P(
    AllFormats, RoundTrip,
    ::testing::Values(RoundTripCase{"a.ply", Enc::kAscii, true, true}, RoundTripCase{"b.ply", Enc::kBinary, true, true},
                      RoundTripCase{"c.ply", Enc::kBinaryBigEndian, true, true},
                      RoundTripCase{"d.ply", Enc::kBinary, false, false}, RoundTripCase{"e.pcd", Enc::kAscii, true, true},
                      RoundTripCase{"f.pcd", Enc::kBinary, true, true},
                      RoundTripCase{"g.pcd", Enc::kBinaryCompressed, true, true},
                      RoundTripCase{"h.pcd", Enc::kBinaryCompressed, false, false},
                      RoundTripCase{"i.xyz", Enc::kAscii, true, false}, RoundTripCase{"j.xyz", Enc::kAscii, false, false},
                      RoundTripCase{"k.3d", Enc::kAscii, false, false}, RoundTripCase{"l.bin", Enc::kBinary, true, false}));

TEST(RoundTrip3dtk, FrameConversionInvertsOnWrite) {
  TempDir d;
  const PointCloud c = random_cloud(100, false, false, 7);
  write_cloud(d / "scan000.3d", c);  // ours -> 3DTK cm
  ReadOptions raw;
  raw.convert_3dtk_frame = false;
  const PointCloud cm = read_cloud(d / "scan000.3d", raw);
  ASSERT_EQ(cm.size(), c.size());
  // x3 = -100 y, y3 = 100 z, z3 = 100 x
  EXPECT_NEAR(cm.points[5].x(), -100.0f * c.points[5].y(), 1e-3);
  EXPECT_NEAR(cm.points[5].y(), 100.0f * c.points[5].z(), 1e-3);
  EXPECT_NEAR(cm.points[5].z(), 100.0f * c.points[5].x(), 1e-3);
  const PointCloud back = read_cloud(d / "scan000.3d");
  for (std::size_t i = 2; i < c.size(); ++i) ASSERT_TRUE(back.points[i].isApprox(c.points[i], 1e-6f)) << i;
}

TEST(WriteCloud, RefusesEncodingsTheFormatCannotHold) {
  TempDir d;
  const PointCloud c = random_cloud(10, false, false, 1);
  WriteOptions w;
  w.encoding = Enc::kBinaryCompressed;
  EXPECT_THROW(write_cloud(d / "x.ply", c, w), InvalidArgument);
  w.encoding = Enc::kBinaryBigEndian;
  EXPECT_THROW(write_cloud(d / "x.pcd", c, w), InvalidArgument);
  EXPECT_THROW(write_cloud(d / "x.las", c), InvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(d / "x.ply"));
  EXPECT_FALSE(std::filesystem::exists(d / "x.pcd"));
}

TEST(AtomicWrite, FailedWriteLeavesExistingFileIntactAndNoTempFiles) {
  TempDir d;
  const auto target = write_text(d / "keep.ply", "original content");
  PointCloud bad = random_cloud(10, false, false, 3);
  bad.intensity.resize(3);  // inconsistent: refused before anything is written
  EXPECT_THROW(write_cloud(target, bad), InvalidArgument);
  EXPECT_EQ(read_all(target), "original content");
  // A failure after the temporary file was written: the target is a directory, rename fails.
  std::filesystem::create_directory(d / "adir.ply");
  write_text(d / "adir.ply" / "inside", "x");
  EXPECT_THROW(write_cloud(d / "adir.ply", random_cloud(10, false, false, 4)), IoError);
  EXPECT_EQ(read_all(d / "adir.ply" / "inside"), "x");
  // Missing parent directory: cannot create the temp file.
  EXPECT_THROW(write_cloud(d / "no_such_dir" / "x.ply", random_cloud(10, false, false, 5)), IoError);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(d.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 2u) << "temporary files left behind";
  // A successful write replaces the file completely.
  write_cloud(target, random_cloud(10, false, false, 6));
  EXPECT_EQ(read_cloud(target).size(), 10u);
}
