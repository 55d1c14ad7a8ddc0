#pragma once
// Dump and playback of a mapping run (the thesis's Slam3DDumpModule /
// Slam3DLoadDumpModule, SYSTEM.md §7): every 3D scan as it arrives (points in
// its own frame, odometry pose, stamp) and every change of the poses, so a run
// can be replayed with the same or other parameters.
//
// Layout: DIR/dump.rmd, one little-endian binary file
//   file header  : "RMDUMP\0\1" (8 bytes), u32 version (= 1), u32 flags (= 0)
//   records      : u32 magic "RREC", u32 type, u64 payload bytes, payload, u32 CRC-32 (IEEE 802.3)
//                  over type + length + payload
//   type 1 config: UTF-8 text (the effective YAML profile of the run)
//   type 2 scan  : i32 index, f64 stamp, 16 f64 T_odom_scan (row-major), u64 n, u8 has_intensity,
//                  n × 3 f32 xyz (m), [n f32 intensity]
//   type 3 poses : u64 pose_version, u32 count, count × (i32 index, 12 f64 [R|t] row-major)
//   type 4 end   : empty; written by close(), marks a complete dump
// Records are appended and flushed one by one, so a run killed part-way leaves
// a readable prefix: the reader stops at the first incomplete record and keeps
// everything before it (DumpContents::truncated). While the run is going the
// file is DIR/dump.rmd.part; close() renames it to dump.rmd, so a reader can
// tell a finished dump from a partial one. A record whose bytes are all there
// but whose checksum or magic is wrong is corruption, not truncation: ParseError
// with its byte offset.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"

namespace rescuemap {

struct DumpScan {
  int index = 0;
  double stamp = 0.0;
  Transform T_odom_scan = Transform::Identity();
  PointCloud cloud;  // own frame, metres (xyz and optional intensity)
};

struct DumpPoses {
  std::uint64_t pose_version = 0;
  std::vector<std::pair<int, Transform>> poses;  // (scan index, T_map_scan)
};

class DumpWriter {
 public:
  // Creates DIR (if needed) and DIR/dump.rmd.part; writes the header and, if not
  // empty, the config record. Throws IoError when the file cannot be created.
  explicit DumpWriter(const std::filesystem::path& dir, const std::string& config_yaml = {});
  ~DumpWriter();  // closes (renaming to dump.rmd) without throwing
  DumpWriter(const DumpWriter&) = delete;
  DumpWriter& operator=(const DumpWriter&) = delete;

  void write_scan(const DumpScan& scan);
  void write_poses(const DumpPoses& poses);
  // Writes the end record, flushes and renames dump.rmd.part -> dump.rmd. Idempotent.
  void close();
  const std::filesystem::path& path() const { return path_; }

 private:
  void write_record(std::uint32_t type, const std::vector<unsigned char>& payload);
  std::filesystem::path dir_;
  std::filesystem::path path_;  // the .part file while open
  std::FILE* file_ = nullptr;
};

struct DumpContents {
  std::filesystem::path file;          // the file that was read
  std::string config_yaml;             // empty if the run recorded none
  std::vector<DumpScan> scans;
  std::vector<DumpPoses> pose_updates;
  bool complete = false;               // the end record was found
  bool truncated = false;              // the file ended inside a record (a killed run)
  std::uint64_t valid_bytes = 0;       // bytes up to the end of the last complete record
};

// DIR (containing dump.rmd or dump.rmd.part) or the file itself.
bool is_dump(const std::filesystem::path& dir_or_file);
std::filesystem::path dump_file(const std::filesystem::path& dir_or_file);  // throws ParseError if none
DumpContents read_dump(const std::filesystem::path& dir_or_file);

// CRC-32 (IEEE 802.3, reflected, as zlib's crc32()); exposed for tests.
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace rescuemap
