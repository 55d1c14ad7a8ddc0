// Serve profiles: the shipped files parse, bad keys and values name the line.
#include <gtest/gtest.h>

#include <filesystem>

#include "rescuemap/core/error.hpp"
#include "rescuemap/server/profile.hpp"

using namespace rescuemap;
using namespace rescuemap::server;

TEST(Profile, ShippedProfilesParseAndSayWhatTheyRun) {
  const std::filesystem::path dir = std::filesystem::path(RESCUEMAP_SOURCE_DIR) / "profiles";
  const ServeProfile server = load_profile(dir / "mapping3DServer.yaml");
  EXPECT_EQ(server.name, "mapping3DServer");
  EXPECT_EQ(server.source, SourceKind::kSimulation);
  EXPECT_DOUBLE_EQ(pace_period_s(server.pace), 9.0);
  EXPECT_TRUE(server.publish);
  EXPECT_FALSE(server.open_viewer);
  EXPECT_TRUE(server.dump.empty());
  EXPECT_EQ(server.listen, "127.0.0.1");
  EXPECT_EQ(server.mapper.strategy, Strategy::kMetascan);
  EXPECT_TRUE(load_profile(dir / "mapping3DServerAlone.yaml").open_viewer);
  EXPECT_EQ(load_profile(dir / "mapping3DPlayback.yaml").source, SourceKind::kSimulationRaw);
  const ServeProfile dump = load_profile(dir / "mapping3DDump.yaml");
  EXPECT_FALSE(dump.dump.empty());
  EXPECT_TRUE(dump.resume);
  const ServeProfile replay = load_profile(dir / "mapping3DDumpPlayback.yaml");
  EXPECT_EQ(replay.source, SourceKind::kDump);
  EXPECT_FALSE(replay.input.empty());
  EXPECT_EQ(find_profile("mapping3DDump").filename(), "mapping3DDump.yaml");
  EXPECT_THROW(find_profile("noSuchProfile"), InvalidArgument);
}

TEST(Profile, ErrorsNameTheLine) {
  try {
    parse_profile("profile: x\nsource:\n  type: simulation\n  paec: max\n", "p.yaml");
    FAIL() << "unknown key accepted";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), "p.yaml");
    EXPECT_EQ(e.position(), 4u);
    EXPECT_NE(std::string(e.what()).find("paec"), std::string::npos);
  }
  try {
    parse_profile("source:\n  pace: fast\n", "p.yaml");
    FAIL() << "bad pace accepted";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("pace"), std::string::npos);
  }
  try {
    parse_profile("server:\n  port: [1, 2]\n", "p.yaml");
    FAIL() << "bad port accepted";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.position(), 2u);
  }
  EXPECT_THROW(parse_profile("server:\n  port: 70000\n", "p.yaml"), ParseError);
  EXPECT_THROW(parse_profile("mapper:\n  strategy: magic\n", "p.yaml"), ParseError);
  EXPECT_THROW(parse_profile("a: [\n", "p.yaml"), ParseError);
}

TEST(Profile, PaceStrings) {
  EXPECT_DOUBLE_EQ(pace_period_s("real"), 9.0);
  EXPECT_DOUBLE_EQ(pace_period_s("max"), 0.0);
  EXPECT_DOUBLE_EQ(pace_period_s("3"), 3.0);
  EXPECT_DOUBLE_EQ(pace_period_s("0.5"), 18.0);
  for (const char* bad : {"0", "-2", "abc", "3x", "", "inf"}) EXPECT_THROW(pace_period_s(bad), InvalidArgument) << bad;
  ServeProfile p;
  p.source = SourceKind::kDump;
  EXPECT_THROW(p.validate(), InvalidArgument);  // needs an input
  p.input = "d";
  EXPECT_NO_THROW(p.validate());
}

// The mapper: section is a whole map profile (the schema of mapper_schema.hpp): shrink,
// rejection, loop, ... can be set; the old flat keys still read, with a deprecation warning.
TEST(Profile, MapperSectionIsAFullMapProfile) {
  const ServeProfile p = parse_profile(
      "mapper:\n  strategy: pairwise\n  icp:\n    shrink: 0.9\n    min_dist: 0.05\n  rejection:\n"
      "    max_jump_rotation_deg: 120\n  loop:\n    enabled: false\n  voxel:\n    size: 0.1\n",
      "p.yaml");
  EXPECT_EQ(p.mapper.strategy, Strategy::kPairwise);
  EXPECT_EQ(p.mapper.icp.shrink, 0.9);
  EXPECT_EQ(p.mapper.rejection.max_jump_rotation_deg, 120.0);
  EXPECT_FALSE(p.mapper.loop.enabled);
  EXPECT_EQ(p.mapper.voxel.size, 0.1);
  EXPECT_TRUE(p.warnings.empty());
  const ServeProfile old = parse_profile("mapper:\n  voxel: 0.05\n  max_dist: 0.4\n  max_iterations: 30\n  threads: 2\n",
                                         "old.yaml");
  EXPECT_EQ(old.mapper.voxel.size, 0.05);
  EXPECT_EQ(old.mapper.icp.max_dist, 0.4);
  EXPECT_EQ(old.mapper.icp.max_iterations, 30);
  EXPECT_EQ(old.mapper.threads, 2);
  ASSERT_EQ(old.warnings.size(), 3u);
  EXPECT_NE(old.warnings[0].find("old.yaml:2: 'mapper.voxel' is deprecated, write 'mapper.voxel.size'"),
            std::string::npos)
      << old.warnings[0];
  for (const char* f : {"mapping3DServer", "mapping3DServerAlone", "mapping3DPlayback", "mapping3DDump",
                        "mapping3DDumpPlayback"}) {
    const ServeProfile s = load_profile(std::filesystem::path(RESCUEMAP_SOURCE_DIR) / "profiles" /
                                        (std::string(f) + ".yaml"));
    EXPECT_TRUE(s.warnings.empty()) << f;  // the shipped profiles use the current keys
    EXPECT_EQ(s.mapper.voxel.size, 0.05) << f;
  }
  try {
    parse_profile("mapper:\n  icp:\n    shrnk: 0.9\n", "p.yaml");
    FAIL() << "unknown key accepted";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.position(), 3u);
    EXPECT_NE(std::string(e.what()).find("unknown key 'mapper.icp.shrnk'"), std::string::npos) << e.what();
  }
  try {
    parse_profile("mapper:\n  rejection:\n    min_inlier_ratio: 2\n", "p.yaml");
    FAIL() << "out-of-range value accepted";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.position(), 3u);
    EXPECT_NE(std::string(e.what()).find("mapper.rejection.min_inlier_ratio = 2 is out of range [0, 1]"),
              std::string::npos)
        << e.what();
  }
}
