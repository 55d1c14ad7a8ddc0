// Hostile and real-world input (issue 15 items 1-7, 9, 10; docs/io.md): lying
// headers refused before allocating, non-regular files refused, double coordinates
// kept exactly, .xyz column layouts, .bin layouts, lenient PLY headers, the scan
// directory order rule, the float range and the coordinate bound, dump errno text.

#include <gtest/gtest.h>

#include <lzf.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include <charconv>
#include <chrono>
#include <functional>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "io_test_util.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/io/input_file.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/scan_directory.hpp"

using namespace rescuemap;
using rescuemap::testing::expect_parse_error;
using rescuemap::testing::TempDir;
using rescuemap::testing::write_text;
using W = ParseError::Where;

namespace {

template <typename T>
void hput(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}

// Peak resident set of this process, MB (ru_maxrss is in kB on Linux).
double hi_peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

std::string hi_what_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

// Runs f, which must throw ParseError, and checks it took < 1 s and < 50 MB of new peak RSS.
void hi_expect_cheap_refusal(const std::function<void()>& f, const std::string& contains) {
  const double rss0 = hi_peak_rss_mb();
  const auto t0 = std::chrono::steady_clock::now();
  bool threw = false;
  try {
    f();
  } catch (const ParseError& e) {
    threw = true;
    EXPECT_NE(std::string(e.what()).find(contains), std::string::npos) << e.what();
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(threw);
  EXPECT_LT(s, 1.0);
  EXPECT_LT(hi_peak_rss_mb() - rss0, 50.0);
}

// Shortest text that reads back to exactly v.
std::string hi_fmt_double(double v) {
  char b[32];
  const auto r = std::to_chars(b, b + sizeof(b), v);
  return std::string(b, r.ptr);
}

std::string hi_pcd_header(std::size_t points, const char* data, const char* size = "4 4 4") {
  return std::string("VERSION 0.7\nFIELDS x y z\nSIZE ") + size + "\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
         std::to_string(points) + "\nHEIGHT 1\nPOINTS " + std::to_string(points) + "\nDATA " + data + "\n";
}

}  // namespace

// ---- 1. every header size checked against the bytes present -------------------------------

TEST(HostileHeaders, LzfClaimingGigabytesIsRefusedWithoutAllocating) {
  TempDir d;
  // 89,478,485 points x 12 bytes = 1,073,741,820 bytes claimed from 4 bytes of LZF data.
  for (std::size_t points : {std::size_t{89478485}, std::size_t{357913941}}) {
    std::string s = hi_pcd_header(points, "binary_compressed");
    hput<std::uint32_t>(s, 4);
    hput<std::uint32_t>(s, static_cast<std::uint32_t>(points * 12));
    s += std::string("\x01\x00\x00\x00", 4);
    const auto f = write_text(d / "lie.pcd", s);
    hi_expect_cheap_refusal([&] { read_cloud(f); }, "cannot come from 4 bytes of LZF data");
  }
}

TEST(HostileHeaders, GenuineHighlyExpandingLzfStaysLegal) {
  TempDir d;
  const std::size_t n = 200000;  // all-zero points: LZF packs 2.4 MB into a few tens of kB
  std::string raw(n * 12, '\0');
  std::string packed(raw.size() + raw.size() / 16 + 64, '\0');
  const unsigned c = lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), packed.data(),
                                  static_cast<unsigned>(packed.size()));
  ASSERT_GT(c, 0u);
  ASSERT_GT(raw.size() / c, 50u) << "the test needs a stream that expands a lot";
  std::string s = hi_pcd_header(n, "binary_compressed");
  hput<std::uint32_t>(s, c);
  hput<std::uint32_t>(s, static_cast<std::uint32_t>(raw.size()));
  s.append(packed.data(), c);
  const PointCloud cloud = read_cloud(write_text(d / "zeros.pcd", s));
  EXPECT_EQ(cloud.size(), n);
}

TEST(HostileHeaders, CountsBeyondTheFileAreRefusedCheaply) {
  TempDir d;
  const auto ply = write_text(d / "v.ply",
                              "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
                              "property float z\nend_header\n1 2 3\n");
  hi_expect_cheap_refusal([&] { read_cloud(ply); }, "unexpected end of file");
  const auto pcd = write_text(d / "p.pcd", hi_pcd_header(4000000000u, "ascii") + "1 2 3\n");
  hi_expect_cheap_refusal([&] { read_cloud(pcd); }, "unexpected end of file");
  std::string b = hi_pcd_header(4000000000u, "binary");
  b += std::string(12, '\0');
  const auto pcdb = write_text(d / "b.pcd", b);
  hi_expect_cheap_refusal([&] { read_cloud(pcdb); }, "unexpected end of file");
}

// ---- 2. FIFOs, devices and directories ----------------------------------------------------

TEST(NonRegularFiles, FifoDevicesAndDirectoriesAreRefusedBeforeOpening) {
  TempDir d;
  const auto fifo = d / "x.xyz";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expect_parse_error([&] { read_cloud(fifo); }, W::kNone, 0, "x.xyz", "FIFO");
  std::filesystem::create_symlink("/dev/zero", d / "zero.xyz");
  expect_parse_error([&] { read_cloud(d / "zero.xyz"); }, W::kNone, 0, "zero.xyz", "character device");
  std::filesystem::create_symlink("/dev/urandom", d / "u.bin");
  expect_parse_error([&] { read_cloud(d / "u.bin"); }, W::kNone, 0, "u.bin", "character device");
  std::filesystem::create_directory(d / "dir.pose");
  expect_parse_error([&] { read_pose(d / "dir.pose"); }, W::kNone, 0, "dir.pose", "directory");
  EXPECT_THROW(require_regular_file(d / "missing.ply"), ParseError);
}

TEST(NonRegularFiles, APoseThatIsADirectoryIsRefusedInAScanDirectory) {
  TempDir d;
  write_text(d / "scan000.3d", "0 0 100\n1 1 1\n");
  std::filesystem::create_directory(d / "scan000.pose");
  expect_parse_error([&] { list_scan_directory(d.path()); }, W::kNone, 0, "scan000.pose", "not a regular file");
}

// ---- 3. double coordinates -----------------------------------------------------------------

namespace {

// UTM-like coordinates with millimetres: float keeps ~0.5 m at 5.4e6.
std::vector<Eigen::Vector3d> hi_utm_points() {
  return {{500123.456, 5400321.123, 312.5}, {500124.789, 5400322.001, 313.125}, {500120.001, 5400319.999, 310.0}};
}

void hi_expect_same_doubles(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a[i][k], b[i][k]) << i << " " << k;  // bit-exact
}

}  // namespace

TEST(DoubleCoordinates, PcdPlyAndXyzRoundTripExactly) {
  TempDir d;
  const auto pts = hi_utm_points();
  std::string pcd = hi_pcd_header(pts.size(), "binary", "8 8 8");
  for (const auto& p : pts)
    for (int k = 0; k < 3; ++k) hput<double>(pcd, p[k]);
  std::string ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
                    "end_header\n";
  std::string xyz;
  for (const auto& p : pts) {
    ply += hi_fmt_double(p.x()) + " " + hi_fmt_double(p.y()) + " " + hi_fmt_double(p.z()) + "\n";
    xyz += hi_fmt_double(p.x()) + " " + hi_fmt_double(p.y()) + " " + hi_fmt_double(p.z()) + "\n";
  }
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"utm.pcd", pcd}, {"utm.ply", ply}, {"utm.xyz", xyz}}) {
    SCOPED_TRACE(name);
    ReadStats st;
    const PreciseCloud c = read_cloud_precise(write_text(d / name, text), {}, &st);
    EXPECT_TRUE(st.double_coordinates);
    EXPECT_FALSE(st.origin.isZero());
    hi_expect_same_doubles(c.xyz, pts);
    // The float part is relative to the origin: small, so the mapper and viewers stay precise.
    EXPECT_LT(c.cloud.points[0].cwiseAbs().maxCoeff(), 10.0f);
    EXPECT_LT(st.max_float_error, 1e-6);
    for (const char* out : {"o.pcd", "o.ply", "o.xyz"}) {
      for (auto enc : {WriteOptions::Encoding::kAscii, WriteOptions::Encoding::kBinary}) {
        if (std::string(out) == "o.xyz" && enc == WriteOptions::Encoding::kBinary) continue;
        WriteOptions w;
        w.encoding = enc;
        write_cloud(d / out, c, w);
        const PreciseCloud back = read_cloud_precise(d / out);
        hi_expect_same_doubles(back.xyz, pts);
      }
    }
    // The float API says what it lost instead of losing it silently.
    ReadStats fs;
    read_cloud(d / name, {}, &fs);
    EXPECT_TRUE(fs.double_coordinates);
    ASSERT_FALSE(fs.warnings.empty());
    EXPECT_NE(fs.warnings[0].find("lose up to"), std::string::npos);
  }
  // .bin holds float32 only: refused rather than rounded.
  const PreciseCloud c = read_cloud_precise(d / "utm.pcd");
  EXPECT_THROW(write_cloud(d / "o.bin", c), InvalidArgument);
}

TEST(DoubleCoordinates, FloatFilesStayFloatAndUnshifted) {
  TempDir d;
  ReadStats st;
  const PreciseCloud c = read_cloud_precise(write_text(d / "a.xyz", "0.1 2.5 -3\n4 5 6\n"), {}, &st);
  EXPECT_FALSE(st.double_coordinates);
  EXPECT_TRUE(st.origin.isZero());
  EXPECT_TRUE(c.xyz.empty());
  EXPECT_EQ(c.cloud.points[0].x(), 0.1f);
}

// ---- 4. .xyz columns -----------------------------------------------------------------------

TEST(XyzColumns, HeaderLineNamesTheColumns) {
  TempDir d;
  ReadStats st;
  PointCloud c = read_cloud(write_text(d / "n.xyz", "x y z nx ny nz\n1 2 3 0 0 1\n4 5 6 1 0 0\n"), {}, &st);
  ASSERT_EQ(c.size(), 2u);
  ASSERT_TRUE(c.has_normals());
  EXPECT_FALSE(c.has_intensity());
  EXPECT_EQ(c.normals[1], Point3f(1, 0, 0));
  EXPECT_TRUE(st.warnings.empty());
  c = read_cloud(write_text(d / "cc.txt", "//X,Y,Z,R,G,B\n1,2,3,255,0,10\n4,5,6,0,128,255\n"));
  ASSERT_EQ(c.size(), 2u);
  EXPECT_FALSE(c.has_intensity());  // red is not intensity
  EXPECT_EQ(c.points[1], Point3f(4, 5, 6));
}

TEST(XyzColumns, SixColumnsWithoutHeaderAreGuessedWithAWarning) {
  TempDir d;
  ReadStats st;
  PointCloud c = read_cloud(write_text(d / "n.xyz", "1 2 3 0 0 1\n4 5 6 0.6 0.8 0\n"), {}, &st);
  EXPECT_TRUE(c.has_normals());
  EXPECT_FALSE(c.has_intensity());
  ASSERT_EQ(st.warnings.size(), 1u);
  EXPECT_NE(st.warnings[0].find("nx ny nz"), std::string::npos);
  c = read_cloud(write_text(d / "rgb.xyz", "1 2 3 255 0 10\n4 5 6 0 128 255\n"), {}, &st);
  EXPECT_FALSE(c.has_normals());
  EXPECT_FALSE(c.has_intensity());
  ASSERT_EQ(st.warnings.size(), 1u);
  EXPECT_NE(st.warnings[0].find("r g b"), std::string::npos);
}

TEST(XyzColumns, ExplicitColumnsWin) {
  TempDir d;
  ReadOptions o;
  o.columns = {"x", "y", "z", "r", "g", "b", "intensity"};
  const PointCloud c = read_cloud(write_text(d / "a.xyz", "1 2 3 9 9 9 0.5\n4 5 6 9 9 9 0.25\n"), o);
  ASSERT_TRUE(c.has_intensity());
  EXPECT_FLOAT_EQ(c.intensity[1], 0.25f);
  o.columns = {"x", "y", "z", "nx", "ny", "nz"};
  expect_parse_error([&] { read_cloud(write_text(d / "short.xyz", "1 2 3 4\n"), o); }, W::kLine, 1, "short.xyz",
                     "expected 6 columns");
  o.columns = {"x", "y", "foo"};
  EXPECT_THROW(read_cloud(d / "a.xyz", o), InvalidArgument);
}

// ---- 5. .bin layouts -----------------------------------------------------------------------

TEST(BinLayout, NuScenesAndScanNetNeedTheirLayout) {
  TempDir d;
  // nuScenes: x y z intensity ring, 20 bytes. 4 records = 80 bytes, a multiple of 16 too.
  std::string nus;
  for (int i = 0; i < 4; ++i)
    for (float v : {-10.0f - i, 5.0f + i, -1.5f, 12.0f, 31.0f}) hput<float>(nus, v);
  const auto f = write_text(d / "n.bin", nus);
  expect_parse_error([&] { read_cloud(f); }, W::kByte, 0, "n.bin", "implausible");
  ReadOptions o;
  o.bin_layout = BinLayout::parse("x,y,z,intensity,ring");
  const PointCloud c = read_cloud(f, o);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c.points[3], Point3f(-13.0f, 8.0f, -1.5f));
  EXPECT_FLOAT_EQ(c.intensity[3], 12.0f);
  // ScanNet-style x y z r g b: 24 bytes; 3 records (72 bytes) are not a multiple of 16.
  std::string sn;
  for (int i = 0; i < 3; ++i)
    for (float v : {1.0f, 2.0f, 3.0f, 255.0f, 255.0f, 255.0f}) hput<float>(sn, v);
  const auto g = write_text(d / "s.bin", sn);
  expect_parse_error([&] { read_cloud(g); }, W::kByte, 64, "s.bin", "not a multiple of 16");
  o.bin_layout = BinLayout::parse("x,y,z,r,g,b");
  const PointCloud s = read_cloud(g, o);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_FALSE(s.has_intensity());
  o.bin_layout = BinLayout::parse("x,y,z@20");
  expect_parse_error([&] { read_cloud(g, o); }, W::kByte, 60, "s.bin", "not a multiple of 20");
  EXPECT_THROW(BinLayout::parse("x,y"), InvalidArgument);
  EXPECT_THROW(BinLayout::parse("x,y,z,x"), InvalidArgument);
  EXPECT_THROW(BinLayout::parse("x,y,z@8"), InvalidArgument);
}

// ---- 6. PLY header leniency ----------------------------------------------------------------

TEST(PlyLeniency, TrailingSpaceAndUnknownKeywordAreAcceptedWithAWarning) {
  TempDir d;
  ReadStats st;
  const PointCloud c = read_cloud(write_text(d / "w.ply",
                                             "ply \nformat ascii 1.0\ncomment x\nwuson 1 2\nelement vertex 2\n"
                                             "property float x\nproperty float y\nproperty float z\nend_header\n"
                                             "1 2 3\n4 5 6\n"),
                                  {}, &st);
  EXPECT_EQ(c.size(), 2u);
  ASSERT_EQ(st.warnings.size(), 2u);
  EXPECT_NE(st.warnings[0].find("trailing whitespace"), std::string::npos);
  EXPECT_NE(st.warnings[1].find("w.ply:4"), std::string::npos);
  expect_parse_error([&] { read_cloud(write_text(d / "no.ply", "plyx\n")); }, W::kLine, 1, "no.ply", "not a PLY");
}

// ---- 7. scan directory order ---------------------------------------------------------------

TEST(ScanDirectoryOrder, StampsOrderByTimeNotByTrailingDigits) {
  TempDir d;
  const std::string pt = "1 2 3\n";
  // ROS pointcloud_to_pcd <sec>.<frac>: by the trailing digits 060407 < 160407 < 260407 (the old
  // rule), by time 975.26 < 976.06 < 977.16; a short fraction is a decimal fraction (.5 = .500000).
  for (const char* n : {"1355506977.160407.xyz", "1355506976.060407.xyz", "1355506975.260407.xyz",
                        "1355506975.5.xyz"})
    write_text(d / n, pt);
  auto s = list_scan_directory(d.path());
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].cloud.filename(), "1355506975.260407.xyz");
  EXPECT_EQ(s[1].cloud.filename(), "1355506975.5.xyz");
  EXPECT_EQ(s[2].cloud.filename(), "1355506976.060407.xyz");
  EXPECT_EQ(s[3].cloud.filename(), "1355506977.160407.xyz");
  EXPECT_EQ(s[0].number, 0);
  EXPECT_EQ(s[3].number, 3);
  EXPECT_NEAR(s[3].stamp_s, 1355506977.160407, 1e-6);
  TempDir p;
  for (const char* n : {"frame_20121214T142255.814212.xyz", "frame_20121214T142255.068683.xyz",
                        "frame_20121214T142255.332395.xyz", "frame_20121214T142254.999999.xyz"})
    write_text(p / n, pt);
  s = list_scan_directory(p.path());
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].cloud.filename(), "frame_20121214T142254.999999.xyz");
  EXPECT_EQ(s[1].cloud.filename(), "frame_20121214T142255.068683.xyz");
  EXPECT_EQ(s[2].cloud.filename(), "frame_20121214T142255.332395.xyz");
  EXPECT_EQ(s[3].cloud.filename(), "frame_20121214T142255.814212.xyz");
}

TEST(ScanDirectoryOrder, TwoCandidatesForOneSlotAreAnErrorNamingBoth) {
  TempDir d;
  write_text(d / "a_001.xyz", "1 2 3\n");
  write_text(d / "b_001.xyz", "1 2 3\n");
  const std::string w = hi_what_of([&] { list_scan_directory(d.path()); });
  EXPECT_NE(w.find("a_001.xyz"), std::string::npos) << w;
  EXPECT_NE(w.find("b_001.xyz"), std::string::npos) << w;
  // The same scan in two formats is not a conflict: the priority list picks .3d.
  TempDir e;
  write_text(e / "scan001.3d", "1 2 3\n");
  write_text(e / "scan001.ply", "ply\n");
  const auto s = list_scan_directory(e.path());
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].cloud.extension(), ".3d");
  // Indices and stamps in one directory have no safe order.
  TempDir m;
  write_text(m / "scan001.xyz", "1 2 3\n");
  write_text(m / "1355506975.1.xyz", "1 2 3\n");
  EXPECT_NE(hi_what_of([&] { list_scan_directory(m.path()); }).find("mixes"), std::string::npos);
}

// ---- 9. float range and the coordinate bound ------------------------------------------------

TEST(FloatRange, ValuesOutsideFloatAreNotANumberEvenOnTheFirstLine) {
  TempDir d;
  expect_parse_error([&] { read_cloud(write_text(d / "big.xyz", "1e39 2 3\n4 5 6\n7 8 9\n")); }, W::kLine, 1, "big.xyz",
                     "not a number");
  expect_parse_error([&] { read_cloud(write_text(d / "tiny.xyz", "1 2 3\n1e-46 5 6\n")); }, W::kLine, 2, "tiny.xyz",
                     "outside the range of a float");
  // A real header line is still skipped.
  EXPECT_EQ(read_cloud(write_text(d / "h.3d", "360 x 225\n1 2 3\n")).size(), 1u);
}

TEST(CoordinateBound, PointsBeyondTheBoundAreDroppedAndCounted) {
  TempDir d;
  ReadOptions o;
  o.max_abs_coordinate = kDefaultCoordinateBound;
  ReadStats st;
  const PointCloud c = read_cloud(write_text(d / "b.xyz", "1 2 3\n1e30 0 0\n4 5 6\n0 -2e5 0\n"), o, &st);
  EXPECT_EQ(c.size(), 2u);
  EXPECT_EQ(st.read, 4u);
  EXPECT_EQ(st.dropped_out_of_bound, 2u);
  EXPECT_EQ(st.dropped(), 2u);
}

// ---- 10. dump write errors say why ---------------------------------------------------------

TEST(DumpErrors, WriteFailureCarriesTheErrnoText) {
  std::error_code ec;
  if (!std::filesystem::exists("/dev/full", ec)) GTEST_SKIP() << "no /dev/full";
  TempDir d;
  std::filesystem::create_symlink("/dev/full", d / "dump.rmd.part");
  const std::string w = hi_what_of([&] { DumpWriter writer(d.path(), "strategy: metascan\n"); });
  EXPECT_NE(w.find("No space left on device"), std::string::npos) << w;
}
