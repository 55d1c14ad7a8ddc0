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
