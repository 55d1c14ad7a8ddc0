// Format dispatch, 3DTK frame conversion and the load-time filters.

#include "rescuemap/io/cloud_io.hpp"

#include <cmath>

#include "detail/formats.hpp"
#include "detail/text.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/frame_3dtk.hpp"

namespace rescuemap {

CloudFormat cloud_format_from_path(const std::filesystem::path& path) {
  const std::string ext = io_detail::lower(path.extension().string());
  if (ext == ".3d" || ext == ".asc") return CloudFormat::kUos;
  if (ext == ".ply") return CloudFormat::kPly;
  if (ext == ".pcd") return CloudFormat::kPcd;
  if (ext == ".xyz" || ext == ".txt") return CloudFormat::kXyz;
  if (ext == ".bin") return CloudFormat::kKittiBin;
  throw InvalidArgument(path.string() + ": unknown point cloud extension '" + path.extension().string() +
                        "' (known: .3d .asc .ply .pcd .xyz .txt .bin)");
}

const char* to_string(CloudFormat f) {
  switch (f) {
    case CloudFormat::kUos: return "uos";
    case CloudFormat::kPly: return "ply";
    case CloudFormat::kPcd: return "pcd";
    case CloudFormat::kXyz: return "xyz";
    case CloudFormat::kKittiBin: return "kitti_bin";
  }
  return "?";
}

void ReadOptions::validate() const {
  require_in_range("min_range", min_range, 0.0, HUGE_VAL);
  require_in_range("max_range", max_range, 0.0, HUGE_VAL);
  if (max_range > 0.0 && min_range > max_range)
    throw InvalidArgument("min_range = " + std::to_string(min_range) + " must be <= max_range = " +
                          std::to_string(max_range) + " (or max_range = 0 for no upper bound)");
}

void apply_read_filters(PointCloud& cloud, const ReadOptions& o, ReadStats& st) {
  o.validate();
  const bool by_range = o.min_range > 0.0 || o.max_range > 0.0;
  if (!o.drop_zero && !o.drop_non_finite && !by_range) return;
  const double lo2 = o.min_range * o.min_range;
  const double hi2 = o.max_range > 0.0 ? o.max_range * o.max_range : HUGE_VAL;
  std::vector<bool> keep(cloud.size(), true);
  bool any = false;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point3f& p = cloud.points[i];
    if (!p.allFinite()) {
      // A NaN point has no range: it fails a range filter too, but is counted here.
      if (o.drop_non_finite || by_range) {
        keep[i] = false;
        (o.drop_non_finite ? st.dropped_non_finite : st.dropped_range)++;
      }
    } else if (o.drop_zero && p.x() == 0.0f && p.y() == 0.0f && p.z() == 0.0f) {
      keep[i] = false;
      ++st.dropped_zero;
    } else if (by_range) {
      const double r2 = p.cast<double>().squaredNorm();
      if (r2 < lo2 || r2 > hi2) {
        keep[i] = false;
        ++st.dropped_range;
      }
    }
    any = any || !keep[i];
  }
  if (any) cloud.filter(keep);
}

PointCloud parse_cloud(std::span<const char> bytes, CloudFormat format, const std::string& name,
                       const ReadOptions& options, ReadStats* stats) {
  options.validate();
  PointCloud cloud;
  switch (format) {
    case CloudFormat::kUos:
    case CloudFormat::kXyz: cloud = io_detail::parse_xyz_text(bytes, name); break;
    case CloudFormat::kPly: cloud = io_detail::parse_ply(bytes, name); break;
    case CloudFormat::kPcd: cloud = io_detail::parse_pcd(bytes, name); break;
    case CloudFormat::kKittiBin: cloud = io_detail::parse_kitti_bin(bytes, name); break;
  }
  if (format == CloudFormat::kUos && options.convert_3dtk_frame) frame3dtk::points_to_ours(cloud.points);
  ReadStats local;
  local.format = format;
  local.read = cloud.size();
  apply_read_filters(cloud, options, local);
  if (stats != nullptr) *stats = local;
  return cloud;
}

PointCloud read_cloud(const std::filesystem::path& path, const ReadOptions& options, ReadStats* stats) {
  options.validate();
  const CloudFormat format = cloud_format_from_path(path);
  const std::string bytes = io_detail::read_file_bytes(path);
  return parse_cloud(std::span<const char>(bytes.data(), bytes.size()), format, path.string(), options, stats);
}

void write_cloud(const std::filesystem::path& path, const PointCloud& cloud, const WriteOptions& options) {
  cloud.check_consistent();
  const CloudFormat format = cloud_format_from_path(path);
  std::string data;
  switch (format) {
    case CloudFormat::kUos:
      if (options.convert_3dtk_frame) {
        PointCloud c = cloud;
        frame3dtk::points_to_3dtk(c.points);
        data = io_detail::serialize_xyz_text(c);
      } else {
        data = io_detail::serialize_xyz_text(cloud);
      }
      break;
    case CloudFormat::kXyz: data = io_detail::serialize_xyz_text(cloud); break;
    case CloudFormat::kPly: data = io_detail::serialize_ply(cloud, options.encoding); break;
    case CloudFormat::kPcd: data = io_detail::serialize_pcd(cloud, options.encoding); break;
    case CloudFormat::kKittiBin: data = io_detail::serialize_kitti_bin(cloud); break;
  }
  io_detail::write_file_atomic(path, data);
}

}  // namespace rescuemap
