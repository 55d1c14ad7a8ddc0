// Serve profiles: the shipped files parse, bad keys and values name the line, the
// schema writes what it reads and docs/server.md carries its table.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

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

// The profile's own sections (source:, sinks:, server:) come from the schema as the
// mapper: section does: every setting is written and read back, refusals name the
// key, the line and the range, and docs/server.md holds the generated table.
TEST(Profile, SchemaWritesWhatItReads) {
  ServeProfile p;
  p.name = "round";
  p.source = SourceKind::kDump;
  p.input = "some dir/run.rmd";
  p.pace = "2.5";
  p.seed = 18446744073709551615ULL;  // the whole range of a std::uint64_t seed
  p.max_scans = 7;
  p.mapper.search.leaf_size = 12;
  p.mapper.icp.shrink = 0.9;
  p.mapper.icp.min_dist = 0.05;
  p.publish = false;
  p.dump = "d";
  p.resume = false;
  p.map_out = "m";
  p.listen = "0.0.0.0";
  p.port = 0;
  p.open_viewer = true;
  p.exit_when_done = true;
  const std::string text = serve_profile_yaml(p);
  const ServeProfile q = parse_profile(text, "printed.yaml");
  EXPECT_EQ(serve_profile_yaml(q), text);
  EXPECT_EQ(q.name, "round");
  EXPECT_EQ(q.source, SourceKind::kDump);
  EXPECT_EQ(q.input, "some dir/run.rmd");
  EXPECT_EQ(q.pace, "2.5");
  EXPECT_EQ(q.seed, p.seed);
  EXPECT_EQ(q.max_scans, 7u);
  EXPECT_EQ(q.mapper.search.leaf_size, 12);
  EXPECT_EQ(q.mapper.icp.shrink, 0.9);
  EXPECT_FALSE(q.publish);
  EXPECT_EQ(q.dump, "d");
  EXPECT_FALSE(q.resume);
  EXPECT_EQ(q.map_out, "m");
  EXPECT_EQ(q.listen, "0.0.0.0");
  EXPECT_EQ(q.port, 0);
  EXPECT_TRUE(q.open_viewer);
  EXPECT_TRUE(q.exit_when_done);
  // The defaults print as the defaults, and the print of a shipped profile reads back to it.
  EXPECT_EQ(serve_profile_yaml(parse_profile(serve_profile_yaml(ServeProfile{}), "d.yaml")),
            serve_profile_yaml(ServeProfile{}));
  const ServeProfile shipped =
      load_profile(std::filesystem::path(RESCUEMAP_SOURCE_DIR) / "profiles" / "mapping3DDump.yaml");
  EXPECT_EQ(serve_profile_yaml(parse_profile(serve_profile_yaml(shipped), "s.yaml")), serve_profile_yaml(shipped));
  // Every settings key is a key of the whole profile's schema, under the same name.
  for (const config::Field& f : serve_settings_schema().fields())
    EXPECT_NE(serve_profile_schema().find(f.key), nullptr) << f.key;
}

TEST(Profile, RefusalsComeFromTheSchema) {
  const auto refusal = [](const std::string& yaml) -> std::pair<std::size_t, std::string> {
    try {
      parse_profile(yaml, "p.yaml");
    } catch (const ParseError& e) {
      return {e.position(), e.what()};
    }
    return {0, "accepted"};
  };
  auto r = refusal("profile: x\nserver:\n  port: 70000\n");
  EXPECT_EQ(r.first, 3u);
  EXPECT_NE(r.second.find("server.port = 70000 is out of range [0, 65535]"), std::string::npos) << r.second;
  r = refusal("source:\n  type: magic\n");
  EXPECT_EQ(r.first, 2u);
  EXPECT_NE(r.second.find("'source.type'"), std::string::npos) << r.second;
  EXPECT_NE(r.second.find("simulation_raw"), std::string::npos) << r.second;  // the names it takes
  r = refusal("source:\n  max_scans: -3\n");
  EXPECT_EQ(r.first, 2u);
  EXPECT_NE(r.second.find("'source.max_scans' needs a whole number"), std::string::npos) << r.second;
  r = refusal("source:\n  pace: 0\n");
  EXPECT_EQ(r.first, 2u);
  EXPECT_NE(r.second.find("'source.pace' needs real, max or a speed-up factor"), std::string::npos) << r.second;
  r = refusal("sinks:\n  mapp: out\n");
  EXPECT_EQ(r.first, 2u);
  EXPECT_NE(r.second.find("unknown key 'sinks.mapp'"), std::string::npos) << r.second;
  EXPECT_NE(r.second.find("map"), std::string::npos) << r.second;
  // An empty value of a path is "off", as "" is.
  const ServeProfile empty = parse_profile("sinks:\n  dump: ~\n  map:\n", "p.yaml");
  EXPECT_TRUE(empty.dump.empty());
  EXPECT_TRUE(empty.map_out.empty());
  // validate() checks the same ranges for a profile built in code.
  ServeProfile p;
  p.port = -1;
  try {
    p.validate();
    FAIL() << "port -1 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("server.port = -1 is out of range [0, 65535]"), std::string::npos)
        << e.what();
  }
}

TEST(Profile, DocsTableIsGenerated) {
  // Regenerate the block of docs/server.md between the two markers with: rescuemap serve --profile-docs
  std::ifstream in(std::filesystem::path(RESCUEMAP_SOURCE_DIR) / "docs" / "server.md", std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string md = ss.str();
  const std::string begin = "<!-- serve-profile-keys: generated by `rescuemap serve --profile-docs` -->\n";
  const std::string end = "<!-- end serve-profile-keys -->";
  const auto b = md.find(begin);
  const auto e = md.find(end);
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(e, std::string::npos);
  EXPECT_EQ(md.substr(b + begin.size(), e - b - begin.size()), serve_profile_table());
}
