// rescuemap convert: any point cloud format to any other, and trajectories
// (TUM, KITTI, Stanford bun.conf, 3DTK .pose/.frames in) between each other.

#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "bag_input.hpp"
#include "command.hpp"
#include "input_flags.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/frame_3dtk.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"

namespace rescuemap::app {

namespace {

namespace fs = std::filesystem;

struct ConvertOptions {
  std::string input, output;
  std::string kind = "auto";
  bool from_3dtk = false, raw = false;
  std::vector<double> filter_range;
  bool drop_zero = false, drop_non_finite = false;
  std::string encoding = "binary";
  std::string trajectory_format = "auto";
  InputFormatFlags format;
  std::string scan_ext = ".pcd";  // bag input: the written scans' format
};

std::string ext_of(const std::string& p) {
  std::string e = fs::path(p).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// auto: trajectory for .conf .tum .kitti .pose .frames, and for .txt files that parse as one.
bool is_trajectory_input(const ConvertOptions& o) {
  if (o.kind != "auto") return o.kind == "trajectory";
  const std::string e = ext_of(o.input);
  if (e == ".conf" || e == ".tum" || e == ".kitti" || e == ".pose" || e == ".frames") return true;
  if (e != ".txt") return false;
  try {
    read_trajectory(o.input);
    return true;
  } catch (const ParseError&) {
    return false;
  }
}

int convert_trajectory(const ConvertOptions& o) {
  Trajectory t;
  std::vector<int> frame_types;  // 3DTK AlgoType per pose, when the input was .frames
  const std::string e = ext_of(o.input);
  if (e == ".pose") {
    t.poses.push_back(read_pose(o.input));
    t.stamps.push_back(0.0);
  } else if (e == ".frames") {
    for (const FramesEntry& f : read_frames(o.input)) {
      t.stamps.push_back(static_cast<double>(t.poses.size()));
      t.poses.push_back(f.T_ours);
      frame_types.push_back(f.type);
    }
  } else {
    t = read_trajectory(o.input);
  }
  // A trajectory written in 3DTK's frame (cm, left-handed) by a tool other than ours.
  if (o.from_3dtk)
    for (Transform& T : t.poses) T = frame3dtk::pose_to_ours(T.matrix());
  std::string fmt_name = o.trajectory_format;
  const std::string oe = ext_of(o.output);
  if (fmt_name == "auto")
    fmt_name = oe == ".kitti" ? "kitti" : oe == ".conf" ? "bun_conf" : oe == ".pose" ? "pose" : oe == ".frames" ? "frames" : "tum";
  // A .pose/.frames name with another format would be a file that 3DTK cannot read.
  if ((oe == ".pose" && fmt_name != "pose") || (oe == ".frames" && fmt_name != "frames"))
    throw InvalidArgument(o.output + ": --trajectory-format " + fmt_name + " cannot be written to a " + oe +
                          " file (it is 3DTK's own format)");
  if (fmt_name == "pose") {
    // 3DTK's .pose holds one pose (the scan's initial pose, cm and degrees).
    if (t.size() != 1)
      throw InvalidArgument(o.output + ": a .pose file holds one pose, the trajectory has " +
                            std::to_string(t.size()) + " (write .frames for a sequence)");
    write_pose_3dtk(o.output, t.poses.front());
  } else if (fmt_name == "frames") {
    // 3DTK's .frames: one line per registration step of one scan; a trajectory written there
    // is read back by show/our reader as that scan's history, the last line its final pose.
    std::vector<FramesEntry> frames;
    for (std::size_t k = 0; k < t.size(); ++k)
      frames.push_back(FramesEntry{t.poses[k], frame_types.empty() ? 1 : frame_types[k]});
    write_frames(o.output, frames);
  } else if (fmt_name == "kitti") write_kitti(o.output, t);
  else if (fmt_name == "bun_conf") write_bun_conf(o.output, t);
  else write_tum(o.output, t);
  fmt::print("wrote {} poses to {} ({})\n", t.size(), o.output, fmt_name);
  return kExitOk;
}

int convert_cloud(const ConvertOptions& o) {
  ReadOptions ro;
  ro.convert_3dtk_frame = !o.raw && !o.from_3dtk;  // --from-3dtk-frame converts below, for every format
  ro.drop_zero = o.drop_zero;
  ro.drop_non_finite = o.drop_non_finite;
  if (o.filter_range.size() == 2) {
    ro.min_range = o.filter_range[0];
    ro.max_range = o.filter_range[1];
  }
  ro.validate();
  ReadOptions load = ro;  // filters run after any frame conversion
  load.drop_zero = load.drop_non_finite = false;
  load.min_range = load.max_range = 0.0;
  o.format.apply(load);
  ReadStats st;
  // Exact: double coordinates (georeferenced clouds) are written back as they were read.
  PreciseCloud c = read_cloud_precise(o.input, load, &st);
  print_read_warnings(st);
  if (o.from_3dtk) {
    frame3dtk::points_to_ours(c.cloud.points);
    c.origin = frame3dtk::point_to_ours(c.origin);
    for (Eigen::Vector3d& q : c.xyz) q = frame3dtk::point_to_ours(q);
  }
  apply_read_filters(c, ro, st);
  WriteOptions wo;
  wo.convert_3dtk_frame = !o.raw;
  if (o.encoding == "ascii") wo.encoding = WriteOptions::Encoding::kAscii;
  else if (o.encoding == "binary") wo.encoding = WriteOptions::Encoding::kBinary;
  else if (o.encoding == "binary_be") wo.encoding = WriteOptions::Encoding::kBinaryBigEndian;
  else wo.encoding = WriteOptions::Encoding::kBinaryCompressed;
  // A PCD has no big-endian and a PLY no compressed form: fall back to the nearest one only if
  // the user did not ask for it explicitly (the default is "binary", valid everywhere).
  write_cloud(o.output, c, wo);
  fmt::print("wrote {} points to {} ({}{}; read {}, dropped {})\n", c.cloud.size(), o.output,
             to_string(cloud_format_from_path(o.output)), c.xyz.empty() && c.origin.isZero() ? "" : ", double coordinates",
             st.read, st.dropped());
  return kExitOk;
}

}  // namespace

Action add_convert_command(CLI::App& app) {
  auto o = std::make_shared<ConvertOptions>();
  app.add_option("input", o->input,
                 "Input: a point cloud (.3d .asc .ply .pcd .xyz .txt .bin) or a trajectory (TUM, KITTI, bun.conf, "
                 "3DTK .pose/.frames), or a ROS bag (.bag .db3 .mcap, rosbag2 directory): scans + poses into a directory")
      ->required()
      ->check(CLI::ExistingPath);
  app.add_option("output", o->output,
                 "Output; format by extension: clouds .3d .asc .ply .pcd .xyz .txt .bin; trajectories .tum/.txt "
                 "(TUM), .kitti (KITTI), .conf (bun.conf), .pose (3DTK, one pose), .frames (3DTK)")
      ->required();
  app.add_option("--kind", o->kind,
                 "What the input is: auto (trajectory for .conf .tum .kitti .pose .frames and for .txt files that "
                 "parse as TUM/KITTI; else a cloud), cloud, trajectory")
      ->default_val("auto")
      ->check(CLI::IsMember({"auto", "cloud", "trajectory"}));
  app.add_flag("--from-3dtk-frame", o->from_3dtk,
               "The input is in 3DTK's frame (left-handed, y up, centimetres) whatever its extension: convert it to "
               "ours (right-handed, z up, metres). .3d/.asc inputs are converted anyway; default off");
  app.add_flag("--raw", o->raw,
               "Copy the numbers as they are: no 3DTK frame conversion when reading or writing .3d/.asc; default off");
  app.add_option("--filter-range", o->filter_range,
                 "Keep points with MIN <= range <= MAX, metres from the scan origin, after frame conversion "
                 "(MAX 0 = no upper bound); default: keep all")
      ->expected(2)
      ->type_name("MIN MAX");
  app.add_flag("--drop-zero", o->drop_zero, "Drop exact (0,0,0) points; default off");
  app.add_flag("--drop-non-finite", o->drop_non_finite, "Drop NaN/Inf points; default off");
  app.add_option("--encoding", o->encoding,
                 "PLY/PCD encoding: ascii, binary (little endian), binary_be (PLY only), compressed (PCD LZF "
                 "binary_compressed only); text formats are always ascii, .bin always binary")
      ->default_val("binary")
      ->check(CLI::IsMember({"ascii", "binary", "binary_be", "compressed"}));
  app.add_option("--trajectory-format", o->trajectory_format,
                 "Trajectory output: auto (by extension: .kitti KITTI, .conf bun.conf, .pose/.frames 3DTK, else TUM), "
                 "tum, kitti, bun_conf, pose, frames")
      ->default_val("auto")
      ->check(CLI::IsMember({"auto", "tum", "kitti", "bun_conf", "pose", "frames"}));
  o->format.add_to(app);
  auto bag = std::make_shared<BagCli>();
  add_bag_flags(app, *bag);
  app.add_option("--scan-ext", o->scan_ext, "bag: extension of the written scans (.pcd .ply .3d .xyz .bin)")
      ->default_val(".pcd");
  return [o, bag]() {
    try {
      if (is_bag_path(o->input)) return convert_bag(o->input, o->output, *bag, o->scan_ext);
      return is_trajectory_input(*o) ? convert_trajectory(*o) : convert_cloud(*o);
    } catch (const IoError& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      return kExitIoFailure;  // the input was fine, the file system was not (README: exit 1)
    }
  };
}

}  // namespace rescuemap::app
