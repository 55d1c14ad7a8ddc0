// Interoperability with PCL's own tools (Debian pcl-tools): our PLY read by
// pcl_ply2pcd, its PCD read back by us; and the other way round with pcl_pcd2ply.
// Skipped with a message when the tools are absent, except in CI (CI=true).

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "common/test_data.hpp"
#include "io_test_util.hpp"
#include "rescuemap/io/cloud_io.hpp"

using namespace rescuemap;
using rescuemap::testing::data_dir;
using rescuemap::testing::TempDir;

namespace {

bool have_tool(const char* name) {
  return std::system((std::string("command -v ") + name + " >/dev/null 2>&1").c_str()) == 0;
}

#define REQUIRE_PCL_TOOLS()                                                                           \
  do {                                                                                                \
    if (!have_tool("pcl_ply2pcd") || !have_tool("pcl_pcd2ply")) {                                     \
      if (::rescuemap::testing::in_ci()) FAIL() << "CI=true but pcl-tools (pcl_ply2pcd/pcl_pcd2ply) missing"; \
      GTEST_SKIP() << "pcl-tools not installed (apt-get install pcl-tools): interoperability not tested"; \
    }                                                                                                 \
  } while (0)

int run(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()); }

void expect_same_points(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    // PCL stores float32 and prints ASCII with enough digits; we demand exact equality for binary.
    ASSERT_EQ(a.points[i], b.points[i]) << "point " << i;
  }
}

}  // namespace

TEST(PclInterop, OurPlyThroughPclPly2PcdReadsBackExactly) {
  REQUIRE_DATA("3dtk_dat/scan000.3d");
  REQUIRE_PCL_TOOLS();
  TempDir d;
  const PointCloud scan = read_cloud(data_dir() / "3dtk_dat/scan000.3d");
  for (auto enc : {WriteOptions::Encoding::kBinary, WriteOptions::Encoding::kAscii}) {
    WriteOptions w;
    w.encoding = enc;
    write_cloud(d / "scan000.ply", scan, w);
    ASSERT_EQ(run("pcl_ply2pcd -format 1 " + (d / "scan000.ply").string() + " " + (d / "scan000.pcd").string()), 0);
    const PointCloud back = read_cloud(d / "scan000.pcd");
    expect_same_points(scan, back);
  }
}

TEST(PclInterop, OurPcdThroughPclPcd2PlyReadsBackExactly) {
  REQUIRE_DATA("3dtk_dat/scan000.3d");
  REQUIRE_PCL_TOOLS();
  TempDir d;
  const PointCloud scan = read_cloud(data_dir() / "3dtk_dat/scan000.3d");
  for (auto enc : {WriteOptions::Encoding::kBinary, WriteOptions::Encoding::kBinaryCompressed,
                   WriteOptions::Encoding::kAscii}) {
    WriteOptions w;
    w.encoding = enc;
    write_cloud(d / "scan000.pcd", scan, w);
    ASSERT_EQ(run("pcl_pcd2ply -format 1 " + (d / "scan000.pcd").string() + " " + (d / "scan000.ply").string()), 0);
    const PointCloud back = read_cloud(d / "scan000.ply");
    expect_same_points(scan, back);
  }
}
