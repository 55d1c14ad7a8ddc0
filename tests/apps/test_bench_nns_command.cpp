// Runs the built `rescuemap bench-nns` and checks that the query and model poses it is
// given are applied (its "found" column: queries with a model point within the
// distance), and that bad combinations exit 2 naming the flag.

#include <sys/wait.h>

#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_test_util.hpp"

namespace rescuemap {
namespace {

using testing::CliRun;
using testing::CliTempDir;
using testing::run_rescuemap;
using testing::write_text;

// Model: 500 points in the unit cube. Queries: the same points moved by +1 m in x, so
// that only the pose that moves them back puts each one on its model point.
struct BenchNnsFixture {
  CliTempDir dir;
  BenchNnsFixture() {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::ostringstream model, queries;
    for (int i = 0; i < 500; ++i) {
      const double x = u(rng), y = u(rng), z = u(rng);
      model << x << ' ' << y << ' ' << z << '\n';
      queries << x + 1.0 << ' ' << y << ' ' << z << '\n';
    }
    write_text(dir / "model.xyz", model.str());
    write_text(dir / "queries.xyz", queries.str());
    // bun.conf's layout: "bmesh NAME tx ty tz qx qy qz qw".
    write_text(dir / "poses.conf", "bmesh back.ply -1 0 0 0 0 0 1\nbmesh stay.ply 0 0 0 0 0 0 1\n");
    write_text(dir / "plus_one.pose.txt", "1 0 0 0 0 0\n");  // x y z roll pitch yaw, metres / radians
  }
  CliRun run(const std::string& extra) const {
    return run_rescuemap(dir, "bench-nns --model '" + (dir / "model.xyz").string() + "' --queries '" +
                                  (dir / "queries.xyz").string() +
                                  "' --algorithms kdtree,brute --lower 500 --upper 500 --step 1 --runs 1"
                                  " --radius-mm 1 " + extra);
  }
};

// The "found" column of each algorithm row.
std::vector<long> found_column(const std::string& out) {
  std::vector<long> found;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    std::istringstream f(line);
    std::string name;
    double build = 0, queries = 0, query_ms = 0;
    long n = -1;
    if ((f >> name >> build >> queries >> query_ms >> n) && (name == "kdtree" || name == "brute")) found.push_back(n);
  }
  return found;
}

TEST(BenchNnsCommand, NamedQueryPoseAndModelPoseAreApplied) {
  const BenchNnsFixture fx;
  const CliRun none = fx.run("");
  ASSERT_EQ(none.code, 0) << none.err;
  EXPECT_EQ(found_column(none.out), (std::vector<long>{0, 0})) << none.out;
  const std::string conf = " --queries-pose '" + (fx.dir / "poses.conf").string() + "'";
  const CliRun back = fx.run(conf + " --queries-pose-name back");
  ASSERT_EQ(back.code, 0) << back.err;
  EXPECT_EQ(found_column(back.out), (std::vector<long>{500, 500})) << back.out;
  const CliRun with_ext = fx.run(conf + " --queries-pose-name back.ply");  // the name as the file spells it
  ASSERT_EQ(with_ext.code, 0) << with_ext.err;
  EXPECT_EQ(found_column(with_ext.out), (std::vector<long>{500, 500})) << with_ext.out;
  const CliRun stay = fx.run(conf + " --queries-pose-name stay");
  ASSERT_EQ(stay.code, 0) << stay.err;
  EXPECT_EQ(found_column(stay.out), (std::vector<long>{0, 0})) << stay.out;
  // The model moved onto the queries instead.
  const CliRun model = fx.run(" --model-pose '" + (fx.dir / "plus_one.pose.txt").string() + "'");
  ASSERT_EQ(model.code, 0) << model.err;
  EXPECT_EQ(found_column(model.out), (std::vector<long>{500, 500})) << model.out;
}

TEST(BenchNnsCommand, BadPoseOptionsExitTwoNamingTheFlag) {
  const BenchNnsFixture fx;
  const CliRun no_file = fx.run("--queries-pose-name back");
  EXPECT_EQ(no_file.code, 2);
  EXPECT_NE(no_file.err.find("--queries-pose-name needs --queries-pose"), std::string::npos) << no_file.err;
  const CliRun missing = fx.run("--queries-pose '" + (fx.dir / "poses.conf").string() + "' --queries-pose-name nope");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("nope: no such entry"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace rescuemap
