// Dump and playback format: round trip, a run killed part-way (truncation at
// every byte of the tail), corruption reported with its byte offset.

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/io/dump.hpp"

namespace rescuemap {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rescuemap_test_dump_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

DumpScan make_scan(int index, std::mt19937& rng, bool intensity) {
  std::normal_distribution<float> n(0.0f, 3.0f);
  DumpScan s;
  s.index = index;
  s.stamp = 0.1 * index + 1e-9;
  s.T_odom_scan = make_transform(rotation_from_rpy(0.01 * index, -0.2, 0.3 * index), Eigen::Vector3d(index, 2, -1));
  for (int i = 0; i < 100 + 37 * index; ++i) s.cloud.points.emplace_back(n(rng), n(rng), n(rng));
  if (intensity)
    for (std::size_t i = 0; i < s.cloud.size(); ++i) s.cloud.intensity.push_back(static_cast<float>(i));
  return s;
}

bool same_matrix(const Transform& a, const Transform& b) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (a.matrix()(r, c) != b.matrix()(r, c)) return false;
  return true;
}

std::vector<unsigned char> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<unsigned char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void spit(const fs::path& p, const std::vector<unsigned char>& bytes, std::size_t n) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(n));
}

TEST(Dump, Crc32KnownValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(s.data(), s.size()), 0xCBF43926u);  // the standard check value
}

TEST(Dump, RoundTripIsBitExact) {
  const fs::path dir = temp_dir("roundtrip");
  std::mt19937 rng(3);
  std::vector<DumpScan> scans;
  {
    DumpWriter w(dir, "strategy: metascan\n");
    EXPECT_TRUE(fs::exists(dir / "dump.rmd.part"));
    for (int i = 0; i < 4; ++i) {
      scans.push_back(make_scan(i, rng, i % 2 == 1));
      w.write_scan(scans.back());
      w.write_poses(DumpPoses{static_cast<std::uint64_t>(i), {{i, scans.back().T_odom_scan}}});
    }
    w.close();
  }
  EXPECT_FALSE(fs::exists(dir / "dump.rmd.part"));
  ASSERT_TRUE(is_dump(dir));
  const DumpContents d = read_dump(dir);
  EXPECT_TRUE(d.complete);
  EXPECT_FALSE(d.truncated);
  EXPECT_EQ(d.config_yaml, "strategy: metascan\n");
  ASSERT_EQ(d.scans.size(), 4u);
  ASSERT_EQ(d.pose_updates.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const DumpScan& a = scans[static_cast<std::size_t>(i)];
    const DumpScan& b = d.scans[static_cast<std::size_t>(i)];
    EXPECT_EQ(b.index, i);
    EXPECT_EQ(b.stamp, a.stamp);
    EXPECT_TRUE(same_matrix(a.T_odom_scan, b.T_odom_scan));
    EXPECT_EQ(a.cloud.points, b.cloud.points);
    EXPECT_EQ(a.cloud.intensity, b.cloud.intensity);
    EXPECT_EQ(d.pose_updates[static_cast<std::size_t>(i)].pose_version, static_cast<std::uint64_t>(i));
    EXPECT_TRUE(same_matrix(d.pose_updates[static_cast<std::size_t>(i)].poses[0].second, a.T_odom_scan));
  }
  fs::remove_all(dir);
}

TEST(Dump, KilledRunIsReadableUpToItsLastCompleteScan) {
  const fs::path dir = temp_dir("killed");
  std::mt19937 rng(4);
  std::vector<std::uint64_t> ends;  // file size after each scan record
  {
    DumpWriter w(dir, "x: 1\n");
    for (int i = 0; i < 3; ++i) {
      w.write_scan(make_scan(i, rng, false));
      ends.push_back(fs::file_size(w.path()));
    }
    // No close(): simulate the kill by copying the .part file before the destructor runs.
    fs::copy_file(w.path(), dir / "killed.rmd.part");
  }
  const auto bytes = slurp(dir / "killed.rmd.part");
  ASSERT_EQ(bytes.size(), ends.back());
  // Cut the file at every byte inside the last two records (and a few inside the first).
  const fs::path cut = dir / "cut.rmd.part";
  for (std::size_t n = ends[0] - 40; n <= bytes.size(); ++n) {
    spit(cut, bytes, n);
    DumpContents d;
    ASSERT_NO_THROW(d = read_dump(cut)) << "cut at " << n;
    std::size_t expect = 0;
    for (auto e : ends) expect += n >= e ? 1 : 0;
    ASSERT_EQ(d.scans.size(), expect) << "cut at " << n;
    EXPECT_EQ(d.truncated, n != ends[0] && n != ends[1] && n != ends[2]) << "cut at " << n;
    EXPECT_FALSE(d.complete);
    EXPECT_EQ(d.config_yaml, "x: 1\n");
  }
  fs::remove_all(dir);
}

TEST(Dump, CorruptionIsAParseErrorWithByteOffset) {
  const fs::path dir = temp_dir("corrupt");
  std::mt19937 rng(5);
  {
    DumpWriter w(dir);
    w.write_scan(make_scan(0, rng, false));
    w.write_scan(make_scan(1, rng, false));
  }
  auto bytes = slurp(dir / "dump.rmd");
  const std::size_t flip = 16 + 16 + 200;  // inside the first scan's points
  bytes[flip] ^= 0x01;
  spit(dir / "dump.rmd", bytes, bytes.size());
  try {
    read_dump(dir);
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.where(), ParseError::Where::kByte);
    EXPECT_EQ(e.position(), 16u);  // the record that failed its checksum
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos);
  }
  bytes[0] = 'X';
  spit(dir / "dump.rmd", bytes, bytes.size());
  EXPECT_THROW(read_dump(dir), ParseError);
  EXPECT_THROW(read_dump(dir / "nothing_here"), ParseError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rescuemap
