// Runs the built `rescuemap serve`: its profile settings are flags bound to the serve
// profile's schema (--pace, --port, --seed, ... and --set KEY=VALUE), applied over the
// profile; --print-profile writes the effective profile, which reads back to itself;
// refusals name the key and range (exit 2); a short paced-at-max run maps and exits.

#include <sys/stat.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "cli_test_util.hpp"
#include "rescuemap/io/trajectory_io.hpp"

namespace rescuemap {
namespace serve_cli_tests {

namespace fs = std::filesystem;
using testing::CliRun;
using testing::CliTempDir;
using testing::run_rescuemap;

TEST(ServeCommand, FlagsAreTheProfilesKeys) {
  const CliTempDir d("serveflags");
  const CliRun r = run_rescuemap(d, "serve --print-profile --profile mapping3DDump --pace 4 --seed 9 --max-scans 2 "
                                    "--no-resume --strategy pairwise --set mapper.icp.kernel=huber --set server.port=0");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* want : {"profile: mapping3DDump ", "  pace: \"4\" ", "  seed: 9 ", "  max_scans: 2 ",
                           "  resume: false ", "  strategy: pairwise ", "    kernel: huber ", "  port: 0 ",
                           "  dump: rescuemap_dump "})
    EXPECT_NE(r.out.find(want), std::string::npos) << want << "\n" << r.out;
  // The print is a profile: read back, it prints the same.
  testing::write_text(d / "printed.yaml", r.out);
  const CliRun again = run_rescuemap(d, "serve --print-profile --profile '" + (d / "printed.yaml").string() + "'");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out, r.out);

  const CliRun port = run_rescuemap(d, "serve --print-profile --port 70000");
  EXPECT_EQ(port.code, 2);
  EXPECT_NE(port.err.find("server.port = 70000 is out of range [0, 65535]"), std::string::npos) << port.err;
  const CliRun pace = run_rescuemap(d, "serve --print-profile --pace fast");
  EXPECT_EQ(pace.code, 2);
  EXPECT_NE(pace.err.find("'source.pace' needs real, max or a speed-up factor"), std::string::npos) << pace.err;
  const CliRun key = run_rescuemap(d, "serve --print-profile --set source.typo=1");
  EXPECT_EQ(key.code, 2);
  EXPECT_NE(key.err.find("unknown key 'source.typo'"), std::string::npos) << key.err;
  const CliRun help = run_rescuemap(d, "serve --help");
  EXPECT_NE(help.out.find("server.port: TCP port; 0 = any free port ([0, 65535], default 8080)"), std::string::npos)
      << help.out;
  EXPECT_NE(help.out.find("mapper.threads: worker threads"), std::string::npos) << help.out;
}

// The terrain layer's settings are the profile's terrain: keys: --robot FILE replaces
// terrain.robot.*, the flags and --set come after it; refusals name the flag and the key.
TEST(ServeCommand, TerrainFlagsAreTheProfilesTerrainKeys) {
  const CliTempDir d("serveterrain");
  const std::string robot = std::string(RESCUEMAP_SOURCE_DIR) + "/profiles/robot-tracked-large.yaml";
  const CliRun r = run_rescuemap(d, "serve --print-profile --robot '" + robot + "' --terrain-cell 0.1 "
                                    "--terrain-stand-radius 0.25 --set terrain.robot.height=0.9 --no-terrain");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* want : {"\nterrain: ", "    max_step_height: 0.2 ", "    height: 0.9 ", "    cell_size: 0.1 ",
                           "    radius: 0.25 ", "  enabled: false "})
    EXPECT_NE(r.out.find(want), std::string::npos) << want << "\n" << r.out;
  testing::write_text(d / "printed.yaml", r.out);
  const CliRun again = run_rescuemap(d, "serve --print-profile --profile '" + (d / "printed.yaml").string() + "'");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out, r.out);

  const CliRun stand = run_rescuemap(d, "serve --print-profile --terrain-stand-radius -1");
  EXPECT_EQ(stand.code, 2);
  EXPECT_NE(stand.err.find("--terrain-stand-radius: terrain.stand.radius = -1 is out of range [0, 10]"),
            std::string::npos)
      << stand.err;
  const CliRun cell = run_rescuemap(d, "serve --print-profile --terrain-cell 0");
  EXPECT_EQ(cell.code, 2);
  EXPECT_NE(cell.err.find("--terrain-cell: terrain.elevation.cell_size = 0 is out of range"), std::string::npos)
      << cell.err;
  const CliRun belly = run_rescuemap(d, "serve --print-profile --set terrain.robot.ground_clearance=0.6");
  EXPECT_EQ(belly.code, 2);
  EXPECT_NE(belly.err.find("robot.ground_clearance must be below robot.height"), std::string::npos) << belly.err;
  // A FIFO as the robot profile is refused, not read (reading it would block).
  ASSERT_EQ(::mkfifo((d / "robot.fifo").c_str(), 0600), 0);
  const CliRun fifo = run_rescuemap(d, "serve --print-profile --robot '" + (d / "robot.fifo").string() + "'");
  EXPECT_EQ(fifo.code, 2);
  EXPECT_NE(fifo.err.find("FIFO"), std::string::npos) << fifo.err;
  const CliRun gap = run_rescuemap(d, "serve --print-profile --set terrain.elevation.overhang_gap=0.3");
  EXPECT_EQ(gap.code, 2);
  EXPECT_NE(gap.err.find("unknown key 'terrain.elevation.overhang_gap'"), std::string::npos) << gap.err;
}

TEST(ServeCommand, ShortRunAtMaxPaceMapsAndExits) {
  const CliTempDir d("serverun");
  const CliRun r = run_rescuemap(d, "serve --pace max --max-scans 2 --exit-when-done --port 0 --no-terrain "
                                    "--map-out '" + (d / "out").string() + "'");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("mapping done: 2 scans"), std::string::npos) << r.out;
  EXPECT_EQ(read_trajectory(d / "out" / "trajectory.tum").size(), 2u);
}

}  // namespace serve_cli_tests
}  // namespace rescuemap
