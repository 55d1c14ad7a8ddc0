// rescuemap info: what a point cloud file or a scan directory holds. The --json
// output is a stable contract for scripts: one object with at least format,
// points, dropped, bbox_min, bbox_max (metres, our frame).

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "bag_input.hpp"
#include "command.hpp"
#include "input_flags.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/pipeline/sources.hpp"

namespace rescuemap::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct InfoOptions {
  std::string input;
  bool json_out = false;
  double min_range = 0.0, max_range = 0.0;
  bool drop_zero = false, drop_non_finite = false, raw = false;
  int start = -1, end = -1;
  std::string poses;
  InputFormatFlags format;
};

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

// min / median / max of the point ranges (distance from the scan origin), metres.
json range_stats(std::vector<float>& r) {
  if (r.empty()) return nullptr;
  const auto mid = r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2);
  std::nth_element(r.begin(), mid, r.end());
  double median = *mid;
  if (r.size() % 2 == 0) median = 0.5 * (median + *std::max_element(r.begin(), mid));
  const auto [lo, hi] = std::minmax_element(r.begin(), r.end());
  return json{{"min", *lo}, {"median", median}, {"max", *hi}};
}

void add_ranges(const PointCloud& c, std::vector<float>& r) {
  for (const auto& p : c.points)
    if (p.allFinite()) r.push_back(p.norm());
}

json dropped_json(const ReadStats& s) {
  return json{{"zero", s.dropped_zero},
              {"non_finite", s.dropped_non_finite},
              {"range", s.dropped_range},
              {"out_of_bound", s.dropped_out_of_bound}};
}

void extend(BoundingBox& bb, bool& any, const PointCloud& c) {
  if (c.empty()) return;
  const BoundingBox b = bounding_box(c);
  bb.min = any ? bb.min.cwiseMin(b.min) : b.min;
  bb.max = any ? bb.max.cwiseMax(b.max) : b.max;
  any = true;
}

json info_file(const InfoOptions& o, const ReadOptions& ro) {
  ReadStats st;
  // Exact: a georeferenced cloud's box and ranges come from its double coordinates.
  const PreciseCloud pc = read_cloud_precise(o.input, ro, &st);
  print_read_warnings(st);
  const PointCloud& c = pc.cloud;
  std::vector<float> r;
  BoundingBox bb;
  bool any = false;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d q = pc.xyz.empty() ? pc.origin + c.points[i].cast<double>() : pc.xyz[i];
    if (!q.allFinite()) continue;
    r.push_back(static_cast<float>(q.norm()));
    bb.min = any ? bb.min.cwiseMin(q) : q;
    bb.max = any ? bb.max.cwiseMax(q) : q;
    any = true;
  }
  // How the coordinates are held (docs/io.md, "Double precision").
  const json coords{{"storage", st.double_coordinates ? "double" : "float"},
                    {"origin", vec(st.origin)},
                    {"shifted", !st.origin.isZero()},
                    {"max_float_error", st.max_float_error}};
  return json{{"path", o.input},
              {"coordinates", coords},
              {"format", to_string(st.format)},
              {"points", c.size()},
              {"read", st.read},
              {"dropped", st.dropped()},
              {"dropped_by", dropped_json(st)},
              {"bbox_min", vec(bb.min)},
              {"bbox_max", vec(bb.max)},
              {"range", range_stats(r)},
              {"has_intensity", c.has_intensity()},
              {"has_normals", c.has_normals()}};
}

json info_directory(const InfoOptions& o, const ReadOptions& ro) {
  // The scans and poses as every mapping front end sees them (pipeline/sources.hpp),
  // each placed by its final pose: .frames (last line) before .pose, or --poses.
  pipeline::SourceOptions so;
  so.start = o.start;
  so.end = o.end;
  so.poses = o.poses;
  so.pose_rule = pipeline::PoseRule::kRegistered;
  const std::vector<pipeline::DirectoryScan> scans = pipeline::list_directory_scans(o.input, so);
  json list = json::array();
  std::size_t points = 0, read = 0;
  ReadStats total;
  BoundingBox bb;
  bool any = false;
  std::vector<float> r;
  for (const pipeline::DirectoryScan& e : scans) {
    ReadStats st;
    PointCloud c = read_cloud(e.cloud, ro, &st);
    print_read_warnings(st);
    add_ranges(c, r);
    points += c.size();
    read += st.read;
    total.dropped_zero += st.dropped_zero;
    total.dropped_non_finite += st.dropped_non_finite;
    total.dropped_range += st.dropped_range;
    total.dropped_out_of_bound += st.dropped_out_of_bound;
    json j{{"number", e.number}, {"cloud", e.cloud.filename().string()}, {"format", to_string(st.format)},
           {"points", c.size()}, {"dropped", st.dropped()}};
    if (!e.pose_file.empty()) {
      const Transform& T = e.T_odom_scan;
      j["pose_file"] = e.pose_file.filename().string();
      j["position"] = vec(T.translation());
      j["rotation_deg"] = rotation_angle(T) * 180.0 / std::numbers::pi;
      transform_in_place(T, c.points);
    } else {
      j["pose_file"] = nullptr;
    }
    extend(bb, any, c);
    list.push_back(std::move(j));
  }
  return json{{"path", o.input},       {"format", "directory"},   {"scans", list},
              {"scan_count", scans.size()}, {"points", points},   {"read", read},
              {"dropped", total.dropped()}, {"dropped_by", dropped_json(total)},
              {"bbox_min", vec(bb.min)},    {"bbox_max", vec(bb.max)}, {"range", range_stats(r)}};
}

void print_text(const json& j) {
  const auto v3 = [](const json& a) {
    return fmt::format("({:.3f}, {:.3f}, {:.3f})", a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
  };
  fmt::print("{}: {}\n", j["path"].get<std::string>(), j["format"].get<std::string>());
  if (j.contains("scans")) {
    fmt::print("  scans: {}\n", j["scan_count"].get<std::size_t>());
    for (const auto& s : j["scans"]) {
      fmt::print("    {:>4}  {:<16} {:>8} points", s["number"].get<int>(), s["cloud"].get<std::string>(),
                 s["points"].get<std::size_t>());
      if (s["pose_file"].is_null())
        fmt::print("  (no pose)\n");
      else
        fmt::print("  {} at {} m, rotated {:.2f} deg\n", s["pose_file"].get<std::string>(), v3(s["position"]),
                   s["rotation_deg"].get<double>());
    }
  }
  fmt::print("  points: {} (read {}, dropped {}: {} zero, {} non-finite, {} range, {} out of bound)\n",
             j["points"].get<std::size_t>(), j["read"].get<std::size_t>(), j["dropped"].get<std::size_t>(),
             j["dropped_by"]["zero"].get<std::size_t>(), j["dropped_by"]["non_finite"].get<std::size_t>(),
             j["dropped_by"]["range"].get<std::size_t>(), j["dropped_by"]["out_of_bound"].get<std::size_t>());
  if (j.contains("coordinates")) {
    const json& k = j["coordinates"];
    fmt::print("  coordinates: {}{}\n", k["storage"].get<std::string>() == "double" ? "double, kept exactly" : "float",
               k["shifted"].get<bool>() ? fmt::format(", stored relative to origin {} m (global shift; max float "
                                                      "rounding {:.3g} m, restored on write)",
                                                      v3(k["origin"]), k["max_float_error"].get<double>())
                                        : std::string());
  }
  fmt::print("  bounding box: min {} max {} m{}\n", v3(j["bbox_min"]), v3(j["bbox_max"]),
             j.contains("scans") ? " (scans placed by their poses)" : "");
  if (!j["range"].is_null())
    fmt::print("  range: min {:.3f}  median {:.3f}  max {:.3f} m\n", j["range"]["min"].get<double>(),
               j["range"]["median"].get<double>(), j["range"]["max"].get<double>());
  if (j.contains("has_intensity"))
    fmt::print("  attributes: intensity {}, normals {}\n", j["has_intensity"].get<bool>() ? "yes" : "no",
               j["has_normals"].get<bool>() ? "yes" : "no");
}

}  // namespace

Action add_info_command(CLI::App& app) {
  auto o = std::make_shared<InfoOptions>();
  app.add_option("input", o->input,
                 "Point cloud file (.3d .asc .ply .pcd .xyz .txt .bin) or a scan directory (scanNNN.3d/.asc + .pose, "
                 "or numbered .ply/.pcd/.bin), or a ROS bag (.bag .db3 .mcap, rosbag2 directory): topics, types, counts, "
                 "duration")
      ->required();
  app.add_flag("--json", o->json_out,
               "Print one JSON object: format, points, read, dropped, dropped_by, bbox_min, bbox_max (m), range "
               "{min, median, max} (m); for a directory also scans[]");
  app.add_option("--min-range", o->min_range, "Drop points closer than this to the scan origin, metres (0 = off)")
      ->default_val(0.0)
      ->check(CLI::NonNegativeNumber);
  app.add_option("--max-range", o->max_range, "Drop points farther than this from the scan origin, metres (0 = off)")
      ->default_val(0.0)
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--drop-zero", o->drop_zero, "Drop exact (0,0,0) points (scanner no-return codes); default off");
  app.add_flag("--drop-non-finite", o->drop_non_finite, "Drop NaN/Inf points; default off");
  app.add_flag("--raw", o->raw,
               "Do not convert 3DTK files (.3d .asc) from their left-handed centimetre frame to ours (metres, "
               "right-handed, z up); default: convert");
  o->format.add_to(app);
  app.add_option("-s,--start", o->start, "Directory: first scan number, inclusive (-1 = from the first)")->default_val(-1);
  app.add_option("-e,--end", o->end, "Directory: last scan number, inclusive (-1 = to the last)")->default_val(-1);
  app.add_option("--poses", o->poses,
                 "Directory: the poses from a TUM / KITTI trajectory or a bun.conf instead of the scans' .frames / "
                 ".pose files (the pose rule of docs/io.md, \"Scan sources\")")
      ->type_name("FILE");
  return [o]() {
    if (is_bag_path(o->input)) {
      const json b = bag_info_json(o->input);
      if (o->json_out) fmt::print("{}\n", b.dump());
      else print_bag_info(b);
      return kExitOk;
    }
    ReadOptions ro;
    ro.convert_3dtk_frame = !o->raw;
    ro.drop_zero = o->drop_zero;
    ro.drop_non_finite = o->drop_non_finite;
    ro.min_range = o->min_range;
    ro.max_range = o->max_range;
    o->format.apply(ro);
    ro.validate();
    std::error_code ec;
    const json j = fs::is_directory(o->input, ec) ? info_directory(*o, ro) : info_file(*o, ro);
    if (o->json_out)
      fmt::print("{}\n", j.dump());
    else
      print_text(j);
    return kExitOk;
  };
}

}  // namespace rescuemap::app
