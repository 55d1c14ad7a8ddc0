// Format dispatch, 3DTK frame conversion and the load-time filters.

#include "rescuemap/io/cloud_io.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "detail/formats.hpp"
#include "detail/text.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/frame_3dtk.hpp"

namespace rescuemap {

namespace {
// Beyond 1024 m float spacing exceeds 0.12 mm (2^-13 m): shift to a local origin.
constexpr double kShiftThreshold = 1024.0;  // m
}  // namespace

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

BinLayout BinLayout::parse(std::string_view spec) {
  BinLayout b;
  b.fields.clear();
  const std::string full(spec);
  const auto at = spec.find('@');
  if (at != std::string_view::npos) {
    const std::string_view st = spec.substr(at + 1);
    std::size_t v = 0;
    if (!io_detail::parse_number(st, v) || v == 0 || v > 65536)
      throw InvalidArgument("--bin-layout '" + full + "': stride after '@' must be an integer in [1, 65536] bytes");
    b.stride = v;
    spec = spec.substr(0, at);
  }
  std::string_view tok;
  while (io_detail::next_token(spec, tok, true)) b.fields.push_back(io_detail::lower(tok));
  try {
    b.validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("--bin-layout '" + full + "': " + e.what());
  }
  return b;
}

std::string BinLayout::to_string() const {
  std::string s;
  for (const auto& f : fields) s += (s.empty() ? "" : ",") + f;
  if (stride != 0) s += "@" + std::to_string(stride);
  return s;
}

void BinLayout::validate() const {
  if (fields.size() > 1024) throw InvalidArgument("more than 1024 fields");
  for (const char* axis : {"x", "y", "z"})
    if (std::count(fields.begin(), fields.end(), axis) != 1)
      throw InvalidArgument(std::string("needs field '") + axis + "' exactly once (fields are float32, in record order)");
  if (stride != 0 && stride < 4 * fields.size())
    throw InvalidArgument("stride " + std::to_string(stride) + " is smaller than " + std::to_string(fields.size()) +
                          " float32 fields (" + std::to_string(4 * fields.size()) + " bytes)");
}

void ReadOptions::validate() const {
  require_in_range("min_range", min_range, 0.0, HUGE_VAL);
  require_in_range("max_range", max_range, 0.0, HUGE_VAL);
  require_in_range("max_abs_coordinate", max_abs_coordinate, 0.0, HUGE_VAL);
  if (max_range > 0.0 && min_range > max_range)
    throw InvalidArgument("min_range = " + std::to_string(min_range) + " must be <= max_range = " +
                          std::to_string(max_range) + " (or max_range = 0 for no upper bound)");
  bin_layout.validate();
  if (!origin.allFinite()) throw InvalidArgument("origin must be finite");
}

namespace {

// The filters on float points relative to `origin`, keeping `xyz` (if not empty) alongside.
void filter_points(PointCloud& cloud, std::vector<Eigen::Vector3d>* xyz, const Eigen::Vector3d& origin,
                   const ReadOptions& o, ReadStats& st) {
  o.validate();
  const bool by_range = o.min_range > 0.0 || o.max_range > 0.0;
  const bool by_bound = o.max_abs_coordinate > 0.0;
  if (!o.drop_zero && !o.drop_non_finite && !by_range && !by_bound) return;
  const double lo2 = o.min_range * o.min_range;
  const double hi2 = o.max_range > 0.0 ? o.max_range * o.max_range : HUGE_VAL;
  std::vector<bool> keep(cloud.size(), true);
  bool any = false;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point3f& p = cloud.points[i];
    if (!p.allFinite()) {
      // A NaN point has no range: it fails a range filter too, but is counted here.
      if (o.drop_non_finite || by_range || by_bound) {
        keep[i] = false;
        (o.drop_non_finite ? st.dropped_non_finite : by_bound ? st.dropped_out_of_bound : st.dropped_range)++;
      }
    } else if (by_bound && p.cwiseAbs().maxCoeff() > o.max_abs_coordinate) {
      keep[i] = false;
      ++st.dropped_out_of_bound;
    } else if (o.drop_zero && p.x() == 0.0f && p.y() == 0.0f && p.z() == 0.0f && origin.isZero()) {
      keep[i] = false;
      ++st.dropped_zero;
    } else if (by_range) {
      const double r2 = (origin + p.cast<double>()).squaredNorm();
      if (r2 < lo2 || r2 > hi2) {
        keep[i] = false;
        ++st.dropped_range;
      }
    }
    any = any || !keep[i];
  }
  if (!any) return;
  if (xyz != nullptr && !xyz->empty()) {
    std::size_t w = 0;
    for (std::size_t i = 0; i < keep.size(); ++i)
      if (keep[i]) (*xyz)[w++] = (*xyz)[i];
    xyz->resize(w);
  }
  cloud.filter(keep);
}

// Parses, converts the 3DTK frame and applies the shift; no filters yet.
PreciseCloud parse_precise(std::span<const char> bytes, CloudFormat format, const std::string& name,
                           const ReadOptions& options, ReadStats& st) {
  options.validate();
  io_detail::ParseResult r;
  switch (format) {
    case CloudFormat::kUos: io_detail::parse_xyz_text(bytes, name, true, options, r); break;
    case CloudFormat::kXyz: io_detail::parse_xyz_text(bytes, name, false, options, r); break;
    case CloudFormat::kPly: io_detail::parse_ply(bytes, name, r); break;
    case CloudFormat::kPcd: io_detail::parse_pcd(bytes, name, r); break;
    case CloudFormat::kKittiBin: io_detail::parse_kitti_bin(bytes, name, options.bin_layout, r); break;
  }
  PreciseCloud out;
  out.cloud = std::move(r.cloud);
  out.xyz = std::move(r.xyz64);
  st.format = format;
  st.read = out.cloud.size();
  st.warnings = std::move(r.warnings);
  if (format == CloudFormat::kUos && options.convert_3dtk_frame) {
    frame3dtk::points_to_ours(out.cloud.points);
    if (!out.xyz.empty()) {
      // The conversion scales by 1/100: the doubles are converted too and stay the reference.
      for (Eigen::Vector3d& q : out.xyz) q = frame3dtk::point_to_ours(q);
    }
  }
  st.double_coordinates = !out.xyz.empty();
  // The shift: whole metres, so that origin + float point is easy to read back by eye and the
  // subtraction of a whole number from a double is exact (both lie on the same binade grid).
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  if (options.shift == ReadOptions::Shift::kFixed) {
    o = options.origin;
  } else if (options.shift == ReadOptions::Shift::kAuto) {
    // The per-axis median, not the bounding box: a few broken returns (a driver's 2e6 or
    // 1e30) must neither trigger a shift of a local cloud nor pull a georeferenced one's
    // origin away from its points.
    std::array<std::vector<double>, 3> axis;
    const std::size_t n = out.cloud.size();
    for (auto& v : axis) v.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d q = out.xyz.empty() ? out.cloud.points[i].cast<double>() : out.xyz[i];
      if (!q.allFinite() || q.cwiseAbs().maxCoeff() > 1e15) continue;
      for (int a = 0; a < 3; ++a) axis[static_cast<std::size_t>(a)].push_back(q[a]);
    }
    if (!axis[0].empty()) {
      Eigen::Vector3d median;
      for (int a = 0; a < 3; ++a) {
        std::vector<double>& v = axis[static_cast<std::size_t>(a)];
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
        median[a] = v[v.size() / 2];
      }
      if (median.cwiseAbs().maxCoeff() > kShiftThreshold) o = median.array().round().matrix();
    }
  }
  st.origin = o;
  if (!o.isZero() || !out.xyz.empty()) {
    double err = 0.0;
    for (std::size_t i = 0; i < out.cloud.size(); ++i) {
      const Eigen::Vector3d q = out.xyz.empty() ? out.cloud.points[i].cast<double>() : out.xyz[i];
      const Eigen::Vector3d rel = q - o;
      Point3f& p = out.cloud.points[i];
      for (int a = 0; a < 3; ++a) p[a] = io_detail::narrow_to_float(rel[a]);
      if (p.allFinite()) err = std::max(err, (o + p.cast<double>() - q).cwiseAbs().maxCoeff());
    }
    st.max_float_error = err;
  }
  out.origin = o;
  return out;
}

}  // namespace

void apply_read_filters(PointCloud& cloud, const ReadOptions& o, ReadStats& st) {
  filter_points(cloud, nullptr, Eigen::Vector3d::Zero(), o, st);
}

void apply_read_filters(PreciseCloud& c, const ReadOptions& o, ReadStats& st) {
  filter_points(c.cloud, &c.xyz, c.origin, o, st);
}

PointCloud parse_cloud(std::span<const char> bytes, CloudFormat format, const std::string& name,
                       const ReadOptions& options, ReadStats* stats) {
  ReadStats local;
  PreciseCloud c = parse_precise(bytes, format, name, options, local);
  if (local.double_coordinates && local.max_float_error > 1e-3)
    local.warnings.push_back(name + ": double coordinates rounded to float lose up to " +
                             std::to_string(local.max_float_error) +
                             " m; `rescuemap convert` keeps them exactly (docs/io.md, \"Double precision\")");
  filter_points(c.cloud, nullptr, c.origin, options, local);
  if (stats != nullptr) *stats = std::move(local);
  return std::move(c.cloud);
}

PointCloud read_cloud(const std::filesystem::path& path, const ReadOptions& options, ReadStats* stats) {
  options.validate();
  const CloudFormat format = cloud_format_from_path(path);
  const std::string bytes = io_detail::read_file_bytes(path);
  return parse_cloud(std::span<const char>(bytes.data(), bytes.size()), format, path.string(), options, stats);
}

PreciseCloud read_cloud_precise(const std::filesystem::path& path, const ReadOptions& options, ReadStats* stats) {
  ReadOptions o = options;
  if (o.shift == ReadOptions::Shift::kNone) o.shift = ReadOptions::Shift::kAuto;
  o.validate();
  const CloudFormat format = cloud_format_from_path(path);
  const std::string bytes = io_detail::read_file_bytes(path);
  ReadStats local;
  PreciseCloud c = parse_precise(std::span<const char>(bytes.data(), bytes.size()), format, path.string(), o, local);
  filter_points(c.cloud, &c.xyz, c.origin, o, local);
  if (stats != nullptr) *stats = std::move(local);
  return c;
}

namespace {

std::string serialize(const std::filesystem::path& path, const PointCloud& cloud, const WriteOptions& options,
                      const std::vector<Eigen::Vector3d>* xyz64) {
  cloud.check_consistent();
  const CloudFormat format = cloud_format_from_path(path);
  switch (format) {
    case CloudFormat::kUos:
      if (options.convert_3dtk_frame) {
        PointCloud c = cloud;
        frame3dtk::points_to_3dtk(c.points);
        if (xyz64 == nullptr) return io_detail::serialize_xyz_text(c, nullptr);
        std::vector<Eigen::Vector3d> q = *xyz64;
        for (Eigen::Vector3d& v : q) v = frame3dtk::point_to_3dtk(v);
        return io_detail::serialize_xyz_text(c, &q);
      }
      return io_detail::serialize_xyz_text(cloud, xyz64);
    case CloudFormat::kXyz: return io_detail::serialize_xyz_text(cloud, xyz64);
    case CloudFormat::kPly: return io_detail::serialize_ply(cloud, options.encoding, xyz64);
    case CloudFormat::kPcd: return io_detail::serialize_pcd(cloud, options.encoding, xyz64);
    case CloudFormat::kKittiBin:
      if (xyz64 != nullptr)
        throw InvalidArgument(path.string() +
                              ": .bin holds float32 only, and this cloud has double coordinates (or an origin "
                              "shift); write .pcd, .ply or .xyz to keep them");
      return io_detail::serialize_kitti_bin(cloud);
  }
  return {};
}

}  // namespace

void write_cloud(const std::filesystem::path& path, const PointCloud& cloud, const WriteOptions& options) {
  io_detail::write_file_atomic(path, serialize(path, cloud, options, nullptr));
}

void write_cloud(const std::filesystem::path& path, const PreciseCloud& c, const WriteOptions& options) {
  if (!c.xyz.empty() && c.xyz.size() != c.cloud.size())
    throw InvalidArgument("PreciseCloud: " + std::to_string(c.xyz.size()) + " double coordinates for " +
                          std::to_string(c.cloud.size()) + " points");
  if (c.xyz.empty() && c.origin.isZero()) return write_cloud(path, c.cloud, options);
  std::vector<Eigen::Vector3d> abs;
  const std::vector<Eigen::Vector3d>* xyz = &c.xyz;
  if (c.xyz.empty()) {
    abs.reserve(c.cloud.size());
    for (const Point3f& p : c.cloud.points) abs.push_back(c.origin + p.cast<double>());
    xyz = &abs;
  }
  io_detail::write_file_atomic(path, serialize(path, c.cloud, options, xyz));
}

}  // namespace rescuemap
