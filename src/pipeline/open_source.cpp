// open_scan_source(): which source a path is (pipeline/sources.hpp).

#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <fmt/core.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/io/raw_log.hpp"
#include "rescuemap/pipeline/sources.hpp"

namespace rescuemap::pipeline {

namespace detail {
std::unique_ptr<ScanSource> open_dump_source(const std::filesystem::path&, const SourceOptions&);
std::unique_ptr<ScanSource> open_raw_log_source(const std::filesystem::path&, const SourceOptions&);
std::unique_ptr<ScanSource> open_directory_source(const std::filesystem::path&, const SourceOptions&);
std::unique_ptr<ScanSource> open_bag_source(const std::filesystem::path&, const SourceOptions&);
}  // namespace detail

std::string scan_name(int number) { return fmt::format("scan{:03d}", number); }

std::vector<SourceScan> read_all(ScanSource& source) {
  std::vector<SourceScan> out;
  while (std::optional<SourceScan> s = source.next()) out.push_back(std::move(*s));
  return out;
}

std::unique_ptr<ScanSource> open_scan_source(const std::filesystem::path& input, const SourceOptions& options) {
  options.load.validate();
  // Order matters: a rosbag2 directory and a dump directory are directories too.
  if (is_bag_path(input)) return detail::open_bag_source(input, options);
  if (is_dump(input)) return detail::open_dump_source(input, options);
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(input, ec) && is_raw_log(input)) return detail::open_raw_log_source(input, options);
  if (!fs::is_directory(input, ec))
    throw ParseError(input.string(), ParseError::Where::kNone, 0,
                     "not a scan directory, a dump, a raw log or a ROS bag (expected scanNNN.3d/.asc/.ply/.pcd/.bin "
                     "files, dump.rmd, .rmlog, .bag/.db3/.mcap)");
  return detail::open_directory_source(input, options);
}

}  // namespace rescuemap::pipeline
