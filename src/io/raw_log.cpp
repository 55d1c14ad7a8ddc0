// Raw log reader/writer (format in include/rescuemap/io/raw_log.hpp).
#include "rescuemap/io/raw_log.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>

#include "detail/binary.hpp"
#include "detail/text.hpp"
#include "rescuemap/core/error.hpp"

namespace rescuemap {

namespace {

constexpr char kMagic[8] = {'R', 'M', 'R', 'A', 'W', 'L', 'O', 'G'};
constexpr char kStopTag[4] = {'S', 'T', 'O', 'P'};
constexpr std::uint32_t kMaxBeams = 1u << 20;

class Reader {
 public:
  Reader(std::span<const char> bytes, const std::string& name) : b_(bytes), name_(name) {}
  std::size_t pos() const { return pos_; }
  bool at_end() const { return pos_ == b_.size(); }
  std::size_t left() const { return b_.size() - pos_; }
  [[noreturn]] void fail(std::size_t at, const std::string& what) const {
    throw ParseError(name_, ParseError::Where::kByte, at, what);
  }
  void need(std::size_t n, const char* what) const {
    if (left() < n) fail(pos_, std::string("truncated: ") + what + " needs " + std::to_string(n) + " bytes, " +
                                   std::to_string(left()) + " left");
  }
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    const T v = io_detail::load<T>(b_.data() + pos_, false);
    pos_ += sizeof(T);
    return v;
  }
  double finite(const char* what) {
    const std::size_t at = pos_;
    const double v = get<double>(what);
    if (!std::isfinite(v)) fail(at, std::string(what) + " is not a finite number");
    return v;
  }
  void bytes(char* out, std::size_t n, const char* what) {
    need(n, what);
    std::memcpy(out, b_.data() + pos_, n);
    pos_ += n;
  }
  const char* raw(std::size_t n, const char* what) {
    need(n, what);
    const char* p = b_.data() + pos_;
    pos_ += n;
    return p;
  }

 private:
  std::span<const char> b_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

Pose6 read_pose6(Reader& r) {
  Pose6 p;
  p.x = r.finite("mount x");
  p.y = r.finite("mount y");
  p.z = r.finite("mount z");
  p.roll = r.finite("mount roll");
  p.pitch = r.finite("mount pitch");
  p.yaw = r.finite("mount yaw");
  return p;
}

template <typename T>
void put(std::string& out, T v) {
  io_detail::store<T>(out, v, false);
}

void put_pose6(std::string& out, const Pose6& p) {
  for (double v : {p.x, p.y, p.z, p.roll, p.pitch, p.yaw}) put<double>(out, v);
}

// Can every range of the stop be written as a u16 count of `unit` and read back bit-exact?
bool fits_counts(const RawStop& s, double unit) {
  for (const Scan2D& scan : s.scans)
    for (float r : scan.ranges) {
      if (!(r >= 0.0f)) return false;
      const double c = std::round(static_cast<double>(r) / unit);
      if (c > 65535.0 || static_cast<float>(c * unit) != r) return false;
    }
  return true;
}

}  // namespace

std::vector<RawStop> parse_raw_log(std::span<const char> bytes, const std::string& name) {
  Reader r(bytes, name);
  char magic[8];
  r.bytes(magic, 8, "magic");
  if (std::memcmp(magic, kMagic, 8) != 0) r.fail(0, "not a rescuemap raw log (magic \"RMRAWLOG\" missing)");
  const std::size_t vpos = r.pos();
  const auto version = r.get<std::uint32_t>("version");
  if (version != kRawLogVersion)
    r.fail(vpos, "unsupported raw log version " + std::to_string(version) + " (this build reads version " +
                     std::to_string(kRawLogVersion) + ")");
  std::vector<RawStop> stops;
  while (!r.at_end()) {
    const std::size_t tag_pos = r.pos();
    char tag[4];
    r.bytes(tag, 4, "stop tag");
    if (std::memcmp(tag, kStopTag, 4) != 0) r.fail(tag_pos, "expected stop tag \"STOP\"");
    RawStop s;
    s.index = r.get<std::int32_t>("stop index");
    s.stamp = r.finite("stop stamp");
    s.odometry.x = r.finite("odometry x");
    s.odometry.y = r.finite("odometry y");
    s.odometry.yaw = r.finite("odometry yaw");
    s.imu.roll = r.finite("imu roll");
    s.imu.pitch = r.finite("imu pitch");
    ScanGeometry& g = s.geometry;
    g.angle_min = r.finite("angle_min");
    g.angle_increment = r.finite("angle_increment");
    g.time_increment = r.finite("time_increment");
    g.range_min = r.finite("range_min");
    const std::size_t rmax_pos = r.pos();
    g.range_max = r.finite("range_max");
    if (!(g.range_min >= 0.0 && g.range_max > g.range_min))
      r.fail(rmax_pos, "range window [range_min, range_max] is empty or negative");
    const std::size_t nb_pos = r.pos();
    const auto nb = r.get<std::uint32_t>("num_beams");
    if (nb == 0 || nb > kMaxBeams) r.fail(nb_pos, "num_beams " + std::to_string(nb) + " is out of range [1, 1048576]");
    g.num_beams = nb;
    s.mount.tilt_in_robot = read_pose6(r);
    s.mount.scanner_in_tilt = read_pose6(r);
    const std::size_t lat_pos = r.pos();
    s.actuator_latency_s = r.finite("actuator_latency_s");
    if (s.actuator_latency_s < 0.0 || s.actuator_latency_s > 1.0)
      r.fail(lat_pos, "actuator_latency_s is out of range [0, 1]");
    const std::size_t enc_pos = r.pos();
    const auto encoding = r.get<std::uint8_t>("range_encoding");
    if (encoding > 1) r.fail(enc_pos, "range_encoding " + std::to_string(encoding) + " is not 0 (u16) or 1 (f32)");
    const std::size_t unit_pos = r.pos();
    const double unit = r.finite("range_unit");
    if (!(unit > 0.0)) r.fail(unit_pos, "range_unit must be positive");

    const std::size_t nt_pos = r.pos();
    const auto nt = r.get<std::uint32_t>("num_tilt");
    if (static_cast<std::uint64_t>(nt) * 16 > r.left())
      r.fail(nt_pos, "num_tilt " + std::to_string(nt) + " readings do not fit in the rest of the file");
    s.tilt.resize(nt);
    for (std::uint32_t i = 0; i < nt; ++i) {
      const std::size_t at = r.pos();
      s.tilt[i].stamp = r.finite("tilt stamp");
      s.tilt[i].angle = r.finite("tilt angle");
      if (i > 0 && !(s.tilt[i].stamp > s.tilt[i - 1].stamp))
        r.fail(at, "tilt reading " + std::to_string(i) + " is not later than the one before");
    }
    const std::size_t ns_pos = r.pos();
    const auto ns = r.get<std::uint32_t>("num_scans");
    const std::uint64_t per_scan = 8 + static_cast<std::uint64_t>(nb) * (encoding == 0 ? 2 : 4);
    if (static_cast<std::uint64_t>(ns) * per_scan > r.left())
      r.fail(ns_pos, "num_scans " + std::to_string(ns) + " scans of " + std::to_string(nb) +
                         " beams do not fit in the rest of the file");
    s.scans.resize(ns);
    for (std::uint32_t k = 0; k < ns; ++k) {
      Scan2D& scan = s.scans[k];
      scan.stamp = r.finite("scan stamp");
      scan.ranges.resize(nb);
      if (encoding == 0) {
        const char* p = r.raw(2 * static_cast<std::size_t>(nb), "ranges");
        for (std::uint32_t j = 0; j < nb; ++j)
          scan.ranges[j] = static_cast<float>(static_cast<double>(io_detail::load<std::uint16_t>(p + 2 * j, false)) * unit);
      } else {
        const char* p = r.raw(4 * static_cast<std::size_t>(nb), "ranges");
        for (std::uint32_t j = 0; j < nb; ++j) scan.ranges[j] = io_detail::load<float>(p + 4 * j, false);
      }
    }
    stops.push_back(std::move(s));
  }
  return stops;
}

std::vector<RawStop> read_raw_log(const std::filesystem::path& path) {
  const std::string bytes = io_detail::read_file_bytes(path);
  return parse_raw_log(std::span<const char>(bytes.data(), bytes.size()), path.string());
}

bool is_raw_log(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;  // never open a FIFO or a device to peek
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in.gcount() == 8 && std::memcmp(magic, kMagic, 8) == 0;
}

std::string serialize_raw_log(std::span<const RawStop> stops, double range_unit) {
  require_in_range("range_unit", range_unit, 1e-6, 1.0);
  std::string out(kMagic, 8);
  put<std::uint32_t>(out, kRawLogVersion);
  for (const RawStop& s : stops) {
    const ScanGeometry& g = s.geometry;
    if (g.num_beams == 0 || g.num_beams > kMaxBeams)
      throw InvalidArgument("write_raw_log: stop " + std::to_string(s.index) + " has num_beams " +
                            std::to_string(g.num_beams) + ", allowed [1, 1048576]");
    for (const Scan2D& scan : s.scans)
      if (scan.ranges.size() != g.num_beams)
        throw InvalidArgument("write_raw_log: stop " + std::to_string(s.index) + " has a scan with " +
                              std::to_string(scan.ranges.size()) + " ranges, geometry says " +
                              std::to_string(g.num_beams));
    out.append(kStopTag, 4);
    put<std::int32_t>(out, s.index);
    for (double v : {s.stamp, s.odometry.x, s.odometry.y, s.odometry.yaw, s.imu.roll, s.imu.pitch, g.angle_min,
                     g.angle_increment, g.time_increment, g.range_min, g.range_max})
      put<double>(out, v);
    put<std::uint32_t>(out, static_cast<std::uint32_t>(g.num_beams));
    put_pose6(out, s.mount.tilt_in_robot);
    put_pose6(out, s.mount.scanner_in_tilt);
    put<double>(out, s.actuator_latency_s);
    const bool counts = fits_counts(s, range_unit);
    put<std::uint8_t>(out, counts ? 0 : 1);
    put<double>(out, range_unit);
    put<std::uint32_t>(out, static_cast<std::uint32_t>(s.tilt.size()));
    for (const ActuatorSample& a : s.tilt) {
      put<double>(out, a.stamp);
      put<double>(out, a.angle);
    }
    put<std::uint32_t>(out, static_cast<std::uint32_t>(s.scans.size()));
    for (const Scan2D& scan : s.scans) {
      put<double>(out, scan.stamp);
      for (float r : scan.ranges) {
        if (counts)
          put<std::uint16_t>(out, static_cast<std::uint16_t>(std::round(static_cast<double>(r) / range_unit)));
        else
          put<float>(out, r);
      }
    }
  }
  return out;
}

void write_raw_log(const std::filesystem::path& path, std::span<const RawStop> stops, double range_unit) {
  io_detail::write_file_atomic(path, serialize_raw_log(stops, range_unit));
}

std::vector<AssembledStop> assemble_raw_log(std::span<const RawStop> stops) {
  std::vector<AssembledStop> out;
  out.reserve(stops.size());
  for (const RawStop& s : stops) {
    AssemblyResult a = assemble_stop(s);
    AssembledStop as;
    as.index = s.index;
    as.stamp = s.stamp;
    as.cloud = std::move(a.cloud);
    as.T_odom_robot = T_odom_robot(s);
    as.invalid = a.invalid;
    out.push_back(std::move(as));
  }
  return out;
}

std::vector<AssembledStop> read_raw_log_assembled(const std::filesystem::path& path) {
  const std::vector<RawStop> stops = read_raw_log(path);
  return assemble_raw_log(stops);
}

}  // namespace rescuemap
