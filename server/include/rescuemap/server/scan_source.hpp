#pragma once
// Sources of the server pipeline: where 3D scans come from (docs/server.md).
//   simulated robot      RobotRun stops (the default arena), clouds as simulated
//   simulated raw stops  the same run, but from its raw 2D scans + actuator
//                        readings through 3D assembly (what mapping3DPlayback does)
//   dump playback        scans recorded by the dump sink (io/dump.hpp)
//   scan directory       3DTK-style numbered scans with .pose files
// Every source is indexable, so a resumed run skips what it has mapped already.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rescuemap/io/dump.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/sim/simulation_params.hpp"

namespace rescuemap::server {

struct SourceScan {
  std::size_t source_index = 0;  // position in the source (survives a resume)
  ScanInput input;
  bool replay = false;  // recovered from a dump on resume: mapped at once, never paced
};

class ScanSource {
 public:
  virtual ~ScanSource() = default;
  // The next scan, or nullopt at the end. May take a while (simulation, file reading).
  virtual std::optional<SourceScan> next() = 0;
  // The next next() returns the scan at `index` (resume after a dump).
  virtual void skip_to(std::size_t index) = 0;
  virtual std::size_t size() const = 0;  // number of scans in the source
  virtual std::string describe() const = 0;
  // Whether the source is a live robot (paced like one by default).
  virtual bool live() const { return false; }
};

// The simulated robot in the arena of `params` (sim/robot_run.hpp). max_scans 0 = all stops.
std::unique_ptr<ScanSource> make_simulated_source(const SimulationParams& params, std::uint64_t seed,
                                                  std::size_t max_scans = 0);
// The simulated robot's raw 2D data, assembled into 3D scans (sensor/assembly.hpp).
std::unique_ptr<ScanSource> make_simulated_raw_source(const SimulationParams& params, std::uint64_t seed,
                                                      std::size_t max_scans = 0);
// A raw 2D log (io/raw_log.hpp), each stop assembled into a 3D scan when it is taken.
std::unique_ptr<ScanSource> make_raw_log_source(const std::filesystem::path& log, std::size_t max_scans = 0);
// Scans recorded in a dump (directory or file); throws ParseError if unreadable.
std::unique_ptr<ScanSource> make_dump_source(const std::filesystem::path& dump, std::size_t max_scans = 0);
// The scans of a dump already in memory (resume).
std::unique_ptr<ScanSource> make_memory_source(std::vector<DumpScan> scans, std::string name);
// A 3DTK-style directory of scans (io/scan_directory.hpp); poses from .pose files (identity if none).
std::unique_ptr<ScanSource> make_directory_source(const std::filesystem::path& dir, std::size_t max_scans = 0);

// `first` then `second` from second_start on: a resumed run (recovered dump, then the live source).
std::unique_ptr<ScanSource> make_chained_source(std::unique_ptr<ScanSource> first,
                                                std::unique_ptr<ScanSource> second, std::size_t second_start);

}  // namespace rescuemap::server
