// Scan directories: 3DTK's numbered scans (scan%03d.3d with scan%03d.pose beside
// it, -s/-e inclusive, as its scan_io readers enumerate them), and the stamped
// names other recorders write (PCL's grabber "frame_20121214T142255.814212.pcd",
// ROS pointcloud_to_pcd "<sec>.<nsec>.pcd"). The order rule is in
// scan_directory.hpp and docs/io.md.

#include "rescuemap/io/scan_directory.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <tuple>

#include "detail/text.hpp"
#include "rescuemap/core/error.hpp"

namespace rescuemap {

namespace {

// Where a file sits in the sequence. Stamps compare as (whole seconds, nanoseconds):
// the fraction is a decimal fraction, so ".60407" < ".160407" is false as text but
// 0.060407 < 0.160407 is what the digits mean once padded to nine places.
struct OrderKey {
  enum class Kind { kIndex, kStamp } kind = Kind::kIndex;
  unsigned long long whole = 0;  // index, or seconds
  unsigned long long nanos = 0;  // stamps only
  auto tie() const { return std::tie(whole, nanos); }
  bool operator<(const OrderKey& o) const { return tie() < o.tie(); }
};

std::optional<unsigned long long> digits_value(const std::string& s) {
  if (s.empty() || s.size() > 18) return std::nullopt;
  unsigned long long v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + static_cast<unsigned long long>(c - '0');
  }
  return v;
}

unsigned long long nanos_of(const std::string& frac) {
  std::string f = frac.substr(0, 9);  // finer than 1 ns is not a scanner's stamp
  f.resize(9, '0');
  return *digits_value(f);
}

// The key of a file stem, or nullopt if the stem carries no number at its end.
std::optional<OrderKey> order_key(const std::string& stem, double* stamp_s) {
  static const std::regex iso(R"((\d{4})-?(\d{2})-?(\d{2})[T_](\d{2})[:\-]?(\d{2})[:\-]?(\d{2})(?:[.,](\d+))?$)");
  static const std::regex sec_frac(R"((?:^|[^0-9.])(\d{1,12})\.(\d{1,9})$)");
  std::smatch m;
  if (std::regex_search(stem, m, iso)) {
    std::tm t{};
    t.tm_year = std::stoi(m[1]) - 1900;
    t.tm_mon = std::stoi(m[2]) - 1;
    t.tm_mday = std::stoi(m[3]);
    t.tm_hour = std::stoi(m[4]);
    t.tm_min = std::stoi(m[5]);
    t.tm_sec = std::stoi(m[6]);
    if (t.tm_mon < 0 || t.tm_mon > 11 || t.tm_mday < 1 || t.tm_mday > 31 || t.tm_hour > 23 || t.tm_min > 59 ||
        t.tm_sec > 60)
      return std::nullopt;
    const std::time_t secs = ::timegm(&t);  // UTC: a recorder's wall clock has no zone in the name
    if (secs < 0) return std::nullopt;
    OrderKey k{OrderKey::Kind::kStamp, static_cast<unsigned long long>(secs), m[7].matched ? nanos_of(m[7]) : 0};
    *stamp_s = static_cast<double>(k.whole) + static_cast<double>(k.nanos) * 1e-9;
    return k;
  }
  if (std::regex_search(stem, m, sec_frac)) {
    OrderKey k{OrderKey::Kind::kStamp, *digits_value(m[1]), nanos_of(m[2])};
    *stamp_s = static_cast<double>(k.whole) + static_cast<double>(k.nanos) * 1e-9;
    return k;
  }
  std::size_t d = stem.size();
  while (d > 0 && stem[d - 1] >= '0' && stem[d - 1] <= '9') --d;
  if (d == stem.size() || stem.size() - d > 9) return std::nullopt;  // not numbered (or not an index)
  *stamp_s = std::nan("");
  return OrderKey{OrderKey::Kind::kIndex, *digits_value(stem.substr(d)), 0};
}

// A .pose/.frames beside the cloud: absent is fine, anything but a regular file is refused
// (a directory named scan000.pose used to be ignored silently and the identity used).
std::filesystem::path sidecar(const std::filesystem::path& cloud, const char* ext) {
  std::filesystem::path p = cloud;
  p.replace_extension(ext);
  std::error_code ec;
  const auto st = std::filesystem::status(p, ec);
  if (st.type() == std::filesystem::file_type::not_found) return {};
  if (st.type() != std::filesystem::file_type::regular)
    throw ParseError(p.string(), ParseError::Where::kNone, 0,
                     std::string("is not a regular file (a directory, FIFO or device?); expected the scan's ") + ext +
                         " file or nothing");
  return p;
}

}  // namespace

std::vector<ScanEntry> list_scan_directory(const std::filesystem::path& dir, int start, int end) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw ParseError(dir.string(), ParseError::Where::kNone, 0, "not a directory");
  static constexpr const char* kPriority[] = {".3d", ".asc", ".ply", ".pcd", ".bin", ".xyz"};
  auto rank = [](const std::string& ext) {
    for (int i = 0; i < 6; ++i)
      if (ext == kPriority[i]) return i;
    return -1;
  };
  struct Best {
    int rank;
    std::filesystem::path path;
    double stamp_s;
  };
  std::map<OrderKey, Best> best;
  std::optional<std::pair<OrderKey::Kind, std::filesystem::path>> first_kind;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::filesystem::path& p = entry.path();
    const int r = rank(io_detail::lower(p.extension().string()));
    if (r < 0) continue;
    double stamp_s = 0.0;
    const std::optional<OrderKey> key = order_key(p.stem().string(), &stamp_s);
    if (!key) continue;
    if (!first_kind) {
      first_kind.emplace(key->kind, p);
    } else if (first_kind->first != key->kind) {
      throw ParseError(dir.string(), ParseError::Where::kNone, 0,
                       "mixes numbered and time-stamped scan names (" + first_kind->second.filename().string() +
                           " and " + p.filename().string() + "): no order between them is safe to assume");
    }
    auto it = best.find(*key);
    if (it == best.end()) {
      best.emplace(*key, Best{r, p, stamp_s});
      continue;
    }
    // The same scan in two formats (scan001.3d and scan001.ply): the priority list decides.
    // Two different names for one slot (a_001.pcd, b_001.pcd) would lose one: refuse.
    const std::filesystem::path& other = it->second.path;
    if (p.stem() != other.stem() || r == it->second.rank) {
      std::string a = p.filename().string(), b = other.filename().string();
      if (b < a) std::swap(a, b);
      throw ParseError(dir.string(), ParseError::Where::kNone, 0,
                       "two scans for one place in the sequence: " + a + " and " + b +
                           " (same number or stamp); rename or remove one");
    }
    if (r < it->second.rank) it->second = Best{r, p, stamp_s};
  }
  if (ec) throw ParseError(dir.string(), ParseError::Where::kNone, 0, "cannot list directory: " + ec.message());
  std::vector<ScanEntry> out;
  int index = 0;
  for (const auto& [key, b] : best) {
    // Stamped names are numbered by their place in time; indices keep their own number.
    const long long number = key.kind == OrderKey::Kind::kIndex ? static_cast<long long>(key.whole) : index;
    ++index;
    if (number > 0x7fffffffLL) continue;
    const int n = static_cast<int>(number);
    if ((start >= 0 && n < start) || (end >= 0 && n > end)) continue;
    out.push_back(ScanEntry{n, b.path, sidecar(b.path, ".pose"), sidecar(b.path, ".frames"), b.stamp_s});
  }
  if (out.empty()) {
    std::string range;
    if (start >= 0 || end >= 0) range = " in range " + std::to_string(start) + ".." + std::to_string(end);
    throw ParseError(dir.string(), ParseError::Where::kNone, 0,
                     "no numbered scans" + range +
                         " (expected scanNNN.3d/.asc, numbered or time-stamped .ply/.pcd/.bin/.xyz)");
  }
  return out;
}

}  // namespace rescuemap
