// rescuemap::config: one schema per parameter struct drives reading, writing,
// range checks and the docs. Round trips, refusals with file:line, the shipped
// profiles, and the generated files (profiles/map-default.yaml, docs/config.md).

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "map_config.hpp"
#include "rescuemap/config/schema.hpp"
#include "rescuemap/config/yaml.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"
#include "rescuemap/sim/simulation_schema.hpp"
#include "rescuemap/terrain/terrain_schema.hpp"
#include "sim_profile.hpp"

namespace rescuemap {
namespace {

namespace fs = std::filesystem;
using app::MapConfig;

std::string slurp_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path source_dir() { return fs::path(RESCUEMAP_SOURCE_DIR); }

// A value of field f that differs from `current` and lies in its range (file units).
std::string other_value(const config::Field& f, const std::string& current) {
  switch (f.type) {
    case config::Type::kBool: return current == "true" ? "false" : "true";
    case config::Type::kString: return current + "_x";
    case config::Type::kEnum:
      for (const std::string& c : f.choices)
        if (c != current) return c;
      return current;
    case config::Type::kInt:
    case config::Type::kDouble: {
      const double v = std::stod(current == ".inf" ? "inf" : current);
      double lo = f.range ? f.range->lo : -1e3, hi = f.range ? f.range->hi : 1e3;
      lo = std::max(lo, -1e3);
      hi = std::min(hi, 1e3);
      for (double cand : {v + 1.0, v - 1.0, 0.5 * (lo + hi), 0.75 * lo + 0.25 * hi, hi, lo}) {
        if (f.type == config::Type::kInt) cand = std::round(cand);
        if (cand == v || (f.range && !f.range->contains(cand))) continue;
        return f.type == config::Type::kInt ? std::to_string(static_cast<long long>(cand)) : config::exact_number(cand);
      }
      return current;
    }
  }
  return current;
}

// The lines of a YAML text keyed by their path, comments stripped.
std::set<std::string> value_lines(const std::string& yaml) {
  std::set<std::string> out;
  std::istringstream in(yaml);
  std::vector<std::string> path;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t indent = line.find_first_not_of(' ') / 2;
    std::string body = line.substr(line.find_first_not_of(' '));
    const auto hash = body.find(" #");
    if (hash != std::string::npos) body = body.substr(0, hash);
    while (!body.empty() && body.back() == ' ') body.pop_back();
    path.resize(indent);
    if (body.back() == ':') {
      path.push_back(body.substr(0, body.size() - 1));
      continue;
    }
    std::string prefix;
    for (const std::string& p : path) prefix += p + ".";
    out.insert(prefix + body);
  }
  return out;
}

// Every field, set alone to another value, changes exactly its own line of the
// written profile and reads back: no two keys share a member, no key writes a
// value it does not read.
template <class T>
void every_field_is_its_own(const config::Schema<T>& schema, const T& defaults) {
  const std::string base = config::to_yaml(schema, defaults);
  const std::set<std::string> base_lines = value_lines(base);
  ASSERT_EQ(base_lines.size(), schema.fields().size());
  for (const config::Field& f : schema.fields()) {
    T changed = defaults;
    const std::string v = other_value(f, f.get(&defaults));
    ASSERT_NE(v, f.get(&defaults)) << f.key;
    f.set(&changed, v);
    const std::string text = config::to_yaml(schema, changed);
    std::set<std::string> diff;
    for (const std::string& l : value_lines(text))
      if (!base_lines.count(l)) diff.insert(l);
    ASSERT_EQ(diff.size(), 1u) << f.key << " = " << v;
    EXPECT_EQ(diff.begin()->substr(0, f.key.size() + 1), f.key + ":") << *diff.begin();
    T back = defaults;
    config::read_yaml_text(schema, text, back, "round-trip.yaml");
    EXPECT_EQ(config::to_yaml(schema, back), text) << f.key;
  }
}

TEST(ConfigSchema, EveryMapKeyIsItsOwnAndRoundTrips) {
  every_field_is_its_own(app::map_config_schema(), MapConfig{});
}

TEST(ConfigSchema, EverySimulatorKeyIsItsOwnAndRoundTrips) {
  every_field_is_its_own(simulation_schema(), SimulationParams{});
}

TEST(ConfigSchema, EveryTerrainKeyIsItsOwnAndRoundTrips) {
  every_field_is_its_own(terrain_schema(), TerrainParams{});
}

// The terrain structs check their ranges through the schema: the defaults pass, a
// value out of range is refused with its key as a profile spells it, and the
// cross-field rules stay (the robot's belly under its top).
TEST(ConfigSchema, TerrainStructsCheckTheirRangesThroughTheSchema) {
  EXPECT_NO_THROW(TerrainParams{}.validate());
  auto refusal = [](auto&& mutate) {
    TerrainParams p;
    mutate(p);
    try {
      p.validate();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(refusal([](TerrainParams& p) { p.elevation.cell_size = 0.0; }),
            "elevation.cell_size = 0 is out of range [0.005, 10] (m)");
  EXPECT_EQ(refusal([](TerrainParams& p) { p.traversability.robot.max_slope_deg = 95.0; }),
            "robot.max_slope_deg = 95 is out of range [1, 80] (deg)");
  EXPECT_EQ(refusal([](TerrainParams& p) { p.traversability.risky_fraction = 0.0; }),
            "traversability.risky_fraction = 0 is out of range [0.05, 1]");
  EXPECT_EQ(refusal([](TerrainParams& p) { p.dynamic.threads = 0; }), "dynamic.threads = 0 is out of range [1, 1024]");
  EXPECT_EQ(refusal([](TerrainParams& p) { p.stand_radius = 11.0; }),
            "stand.radius = 11 is out of range [0, 10] or 0 = off (m)");
  EXPECT_EQ(refusal([](TerrainParams& p) { p.octomap_resolution = 0.0; }),
            "octomap.resolution = 0 is out of range [0.005, 10] (m)");
  EXPECT_NE(refusal([](TerrainParams& p) { p.traversability.robot.ground_clearance = 0.6; }).find("below robot.height"),
            std::string::npos);
  // Each member struct alone, as a library user calls it, says the same.
  ElevationMapParams e;
  e.overhang_gap = 0.0;
  EXPECT_THROW(e.validate(), InvalidArgument);
  DynamicPointsParams d;
  d.min_scans = 0;
  EXPECT_THROW(d.validate(), InvalidArgument);
  // The terrain root has no overhang_gap: there it is robot.height, so a key that is
  // set but never used cannot exist.
  EXPECT_NE(elevation_map_schema().find("overhang_gap"), nullptr);
  EXPECT_EQ(terrain_schema().find("elevation.overhang_gap"), nullptr);
  TerrainParams t;
  t.traversability.robot.height = 0.8;
  EXPECT_DOUBLE_EQ(t.elevation_for_robot().overhang_gap, 0.8);
}

TEST(ConfigSchema, DoublesRoundTripExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 2000; ++i) {
    const double v = u(rng) * std::pow(10.0, static_cast<int>(rng() % 20) - 10);
    const std::string s = config::exact_number(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
    EXPECT_NE(s.find('.'), std::string::npos) << s;  // a float for YAML 1.1 readers too
  }
  EXPECT_EQ(config::exact_number(1e-6), "1.0e-06");
  EXPECT_EQ(config::exact_number(0.25), "0.25");
  EXPECT_EQ(config::exact_number(5.0), "5.0");
  EXPECT_EQ(config::exact_number(2.0 / 3.0), "0.6666666666666666");
}

TEST(ConfigSchema, RangesAndTheirText) {
  EXPECT_EQ(config::Range::closed(0, 1e4).text(), "[0, 1e4]");
  EXPECT_EQ(config::Range::open_closed(0, 1).text(), "(0, 1]");
  const config::Range r = config::Range::closed(1e-9, 1e6).or_special(0, "estimated");
  EXPECT_EQ(r.text(), "[1e-9, 1e6] or 0 = estimated");
  EXPECT_TRUE(r.contains(0.0));
  EXPECT_FALSE(r.contains(1e-12));
  EXPECT_FALSE(config::Range::open_closed(0, 1).contains(0.0));
  EXPECT_FALSE(config::Range::closed(0, 1).contains(std::numeric_limits<double>::quiet_NaN()));
}

// Reading `text` as a map profile must fail at `line` with `what` in the message.
void expect_refused(const std::string& text, std::size_t line, const std::string& what) {
  MapConfig c;
  try {
    app::apply_map_yaml_text(text, c, "p.yaml");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), "p.yaml");
    EXPECT_EQ(e.position(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(ConfigSchema, RefusalsNameFileLineAndRange) {
  expect_refused("icp:\n  max_dist: 0.3\n  max_dsit: 2\n", 3, "unknown key 'icp.max_dsit' (known here: minimizer,");
  expect_refused("strategy: metascan\nbogus: 1\n", 2, "unknown key 'bogus' (known here: strategy, threads");
  expect_refused("threads: many\n", 1, "'threads' needs an integer, not 'many'");
  expect_refused("threads: 2.5\n", 1, "needs an integer");
  expect_refused("icp:\n  max_dist: far\n", 2, "'icp.max_dist' needs a number");
  expect_refused("loop:\n  enabled: maybe\n", 2, "'loop.enabled' needs true or false");
  expect_refused("icp: 5\n", 1, "'icp' must be a mapping");
  expect_refused("strategy: [a, b]\n", 1, "'strategy' needs a single value");
  expect_refused("strategy: loopy\n", 1, "is not one of: odometry, pairwise");
  expect_refused("rejection:\n  min_inlier_ratio: 1.5\n", 2, "rejection.min_inlier_ratio = 1.5 is out of range [0, 1]");
  expect_refused("icp:\n  shrink: 0\n", 2, "icp.shrink = 0 is out of range (0, 1]");
  expect_refused("relax:\n  link_dist: -1\n", 2, "relax.link_dist = -1 is out of range [0, 1e4] (m)");
  expect_refused("threads: 0\n", 1, "threads = 0 is out of range [1, 256]");
  expect_refused("input:\n  max_range: .nan\n", 2, "out of range");
  expect_refused("a: [\n", 2, "");
}

TEST(ConfigSchema, KeysNotGivenKeepTheirValue) {
  MapConfig c;
  c.mapper.icp.max_dist = 0.7;
  app::apply_map_yaml_text("icp:\n  shrink: 0.9\n  min_dist: 0.1\nloop:\n", c, "p.yaml");
  EXPECT_EQ(c.mapper.icp.max_dist, 0.7);
  EXPECT_EQ(c.mapper.icp.shrink, 0.9);
  EXPECT_EQ(c.mapper.icp.min_dist, 0.1);
  EXPECT_TRUE(c.mapper.loop.enabled);
}

TEST(ConfigSchema, ChecksRangesAndValidateKeepsCrossFieldRules) {
  MapConfig c;
  c.mapper.loop.max_radius = 20000;
  EXPECT_THROW(config::check(app::map_config_schema(), c), InvalidArgument);
  c = MapConfig{};
  c.mapper.icp.max_dist = 0.2;
  c.mapper.icp.min_dist = 0.3;  // in its own range, above max_dist: IcpParams::validate()
  EXPECT_NO_THROW(config::check(app::map_config_schema(), c));
  EXPECT_THROW(c.validate(), InvalidArgument);
}

TEST(ConfigSchema, MountAnglesAreDegreesInTheFile) {
  SimulationParams p;
  app::parse_simulation_profile("mount:\n  tilt_in_robot:\n    yaw_deg: 90\n", "s.yaml", p);
  EXPECT_NEAR(p.sensor.mount.tilt_in_robot.yaw, M_PI / 2, 1e-15);
  EXPECT_NE(app::simulation_profile_yaml(p).find("    yaw_deg: 90.0"), std::string::npos);
}

TEST(ConfigSchema, EveryShippedMapProfileLoads) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(source_dir() / "profiles")) {
    const std::string name = e.path().filename().string();
    if (!(name.rfind("map-", 0) == 0 || name == "demo.yaml")) continue;
    MapConfig c;
    ASSERT_NO_THROW(app::load_map_profile(e.path(), c)) << name;
    EXPECT_NO_THROW(c.validate()) << name;
    ++n;
  }
  EXPECT_GE(n, 4);
  MapConfig demo;
  app::load_map_profile(source_dir() / "profiles" / "demo.yaml", demo);
  EXPECT_EQ(demo.mapper.icp.shrink, 0.93);  // the demo's settings, spelled in the profile only
  EXPECT_EQ(demo.mapper.rejection.max_jump_rotation_deg, 120.0);
  EXPECT_EQ(demo.mapper.threads, 2);
}

TEST(ConfigSchema, DefaultProfilesAreTheSchemaOutput) {
  EXPECT_EQ(app::map_config_yaml(MapConfig{}), slurp_file(source_dir() / "profiles" / "map-default.yaml"));
  EXPECT_EQ(app::simulation_profile_yaml(SimulationParams{}), slurp_file(source_dir() / "profiles" / "sim-default.yaml"));
}

TEST(ConfigDocs, CommittedFileIsGenerated) {
  // Regenerate: rescuemap map --config-docs > docs/config.md
  EXPECT_EQ(app::config_docs_markdown(), slurp_file(source_dir() / "docs" / "config.md"));
}

TEST(ConfigSchema, DumpRecordsOfOlderServesStillApply) {
  MapConfig c;
  app::apply_dump_config_text("profile: old\nsource:\n  type: simulation\nmapper:\n  strategy: pairwise\n  voxel: 0.05\n"
                              "  max_dist: 0.4\n  max_iterations: 30\n  threads: 2\n  min_points: 50\n",
                              c, "dump (config)");
  EXPECT_EQ(c.mapper.strategy, Strategy::kPairwise);
  EXPECT_EQ(c.mapper.voxel.size, 0.05);
  EXPECT_EQ(c.mapper.icp.max_dist, 0.4);
  EXPECT_EQ(c.mapper.icp.max_iterations, 30);
  EXPECT_EQ(c.mapper.threads, 2);
  EXPECT_EQ(c.mapper.min_points, 50);
  MapConfig d;
  app::apply_dump_config_text(app::map_config_yaml(c) + "recording:\n  source: simulation\n  seed: 3\n", d, "dump");
  EXPECT_EQ(app::map_config_yaml(d), app::map_config_yaml(c));
}

}  // namespace
}  // namespace rescuemap
