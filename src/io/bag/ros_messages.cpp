// ROS 1 and CDR decoding of the message types in ros_messages.hpp. The field
// order follows the .msg files of sensor_msgs, nav_msgs, geometry_msgs and
// tf2_msgs (identical in ROS 1 and ROS 2 except std_msgs/Header's seq).

#include "rescuemap/io/bag/ros_messages.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

namespace {

// Reads one serialised message. CDR: primitives are aligned to their size from
// `origin_` (the end of the encapsulation header); ROS 1: no alignment.
class MsgReader {
 public:
  MsgReader(const BagMessageView& m, const std::string& where, const char* type)
      : d_(m.data), where_(where), type_(type) {
    const BagConnection* c = m.connection;
    if (c->type != type)
      throw ParseError(where, ParseError::Where::kNone, 0, "topic has type " + c->type + ", expected " + type);
    if (c->encoding == MessageEncoding::kCdr) {
      cdr_ = true;
      if (d_.size() < 4) fail("CDR message shorter than its 4-byte encapsulation header");
      if (d_[0] != 0 || d_[1] > 1) fail("unknown CDR encapsulation " + std::to_string(d_[0]) + "," + std::to_string(d_[1]) +
                                         " (expected CDR_BE 0,0 or CDR_LE 0,1)");
      big_ = d_[1] == 0;
      pos_ = origin_ = 4;
    } else if (c->encoding == MessageEncoding::kRos1) {
      const std::string want = ros1_md5sum(type);
      if (!c->md5sum.empty() && c->md5sum != "*" && !want.empty() && c->md5sum != want)
        throw ParseError(where, ParseError::Where::kNone, 0,
                         "message definition of " + c->type + " differs from the standard one (md5sum " + c->md5sum +
                             ", expected " + want + ")");
    } else {
      throw ParseError(where, ParseError::Where::kNone, 0,
                       "message encoding '" + c->encoding_name + "' is not supported (ros1 or cdr)");
    }
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw ParseError(where_, ParseError::Where::kByte, pos_, std::string(type_) + ": " + what);
  }
  void align(std::size_t n) {
    if (!cdr_) return;
    const std::size_t rel = pos_ - origin_;
    const std::size_t pad = (n - rel % n) % n;
    need(pad, "alignment padding");
    pos_ += pad;
  }
  void need(std::size_t n, const char* what) const {
    if (n > d_.size() - pos_)
      fail(std::string("message ends inside ") + what + " (needs " + std::to_string(n) + " bytes, " +
           std::to_string(d_.size() - pos_) + " left)");
  }
  template <typename T>
  T get(const char* what) {
    align(sizeof(T));
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, d_.data() + pos_, sizeof(T));
    if (big_) v = swap(v);
    pos_ += sizeof(T);
    return v;
  }
  template <typename T>
  static T swap(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
  std::uint32_t length(std::size_t elem_size, const char* what) {
    const std::uint32_t n = get<std::uint32_t>(what);
    // A count is checked against the bytes left before anything is sized by it.
    if (elem_size > 0 && static_cast<std::uint64_t>(n) * elem_size > d_.size() - pos_)
      fail(std::string(what) + " claims " + std::to_string(n) + " elements, more than the message holds");
    return n;
  }
  std::string string(const char* what) {
    const std::uint32_t n = length(1, what);
    std::string s(reinterpret_cast<const char*>(d_.data() + pos_), n);
    pos_ += n;
    if (cdr_) {
      // CDR strings count and carry their terminating NUL.
      if (n == 0 || s.back() != '\0') fail(std::string(what) + ": CDR string without its terminating NUL");
      s.pop_back();
    }
    return s;
  }
  std::span<const std::uint8_t> bytes(const char* what) {
    const std::uint32_t n = length(1, what);
    auto b = d_.subspan(pos_, n);
    pos_ += n;
    return b;
  }
  RosHeader header() {
    RosHeader h;
    if (!cdr_) get<std::uint32_t>("header.seq");
    // ROS 1 time is u32 sec; ROS 2 builtin_interfaces/Time is i32 sec; both u32 nsec.
    const std::int64_t sec = cdr_ ? get<std::int32_t>("header.stamp.sec") : get<std::uint32_t>("header.stamp.sec");
    const std::uint32_t nsec = get<std::uint32_t>("header.stamp.nanosec");
    if (nsec >= 1000000000u) fail("header.stamp.nanosec = " + std::to_string(nsec));
    h.stamp_ns = sec * 1000000000 + nsec;
    h.frame_id = string("header.frame_id");
    return h;
  }
  Transform pose(const char* what) {  // geometry_msgs/Pose or Transform: 3 + 4 float64
    Eigen::Vector3d t;
    for (int i = 0; i < 3; ++i) t[i] = get<double>(what);
    double q[4];
    for (double& v : q) v = get<double>(what);
    const Eigen::Quaterniond Q(q[3], q[0], q[1], q[2]);
    const double n = Q.norm();
    if (!t.allFinite() || !std::isfinite(n) || std::abs(n - 1.0) > 1e-3)
      fail(std::string(what) + ": not a finite position and unit quaternion (|q| = " + std::to_string(n) + ")");
    Transform T = Transform::Identity();
    T.linear() = Q.normalized().toRotationMatrix();
    T.translation() = t;
    return T;
  }
  void skip_doubles(std::size_t n, const char* what) {
    for (std::size_t i = 0; i < n; ++i) get<double>(what);
  }
  void finish() const {
    // CDR writers may pad the end to 4 bytes; anything more is a different message.
    const std::size_t left = d_.size() - pos_;
    if (left > (cdr_ ? 3u : 0u))
      fail(std::to_string(left) + " bytes after the last field: the message does not match the " + type_ + " definition");
  }
  bool big_endian() const { return big_; }

 private:
  std::span<const std::uint8_t> d_;
  const std::string& where_;
  const char* type_;
  bool cdr_ = false, big_ = false;
  std::size_t pos_ = 0, origin_ = 0;
};

// sensor_msgs/PointField datatypes.
enum PointFieldType : std::uint8_t { kInt8 = 1, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };
std::size_t field_size(std::uint8_t t) {
  switch (t) {
    case kInt8: case kUint8: return 1;
    case kInt16: case kUint16: return 2;
    case kInt32: case kUint32: case kFloat32: return 4;
    case kFloat64: return 8;
    default: return 0;
  }
}

template <typename T>
T load_as(const std::uint8_t* p, bool big) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (big != (std::endian::native == std::endian::big)) v = MsgReader::swap(v);
  return v;
}

double load_field(const std::uint8_t* p, std::uint8_t type, bool big) {
  switch (type) {
    case kInt8: return static_cast<std::int8_t>(*p);
    case kUint8: return *p;
    case kInt16: return load_as<std::int16_t>(p, big);
    case kUint16: return load_as<std::uint16_t>(p, big);
    case kInt32: return load_as<std::int32_t>(p, big);
    case kUint32: return load_as<std::uint32_t>(p, big);
    case kFloat32: return load_as<float>(p, big);
    default: return load_as<double>(p, big);
  }
}

struct Field {
  std::uint32_t offset = 0;
  std::uint8_t type = 0;
  bool present = false;
};

float to_float(double v) {
  constexpr double kMax = std::numeric_limits<float>::max();
  if (v > kMax) return std::numeric_limits<float>::infinity();
  if (v < -kMax) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);  // NaN stays NaN
}

}  // namespace

DecodedPointCloud2 decode_point_cloud2(const BagMessageView& m, const std::string& where, const PointCloud2Params& params) {
  MsgReader r(m, where, kPointCloud2Type);
  DecodedPointCloud2 out;
  out.header = r.header();
  const std::uint32_t height = r.get<std::uint32_t>("height");
  const std::uint32_t width = r.get<std::uint32_t>("width");
  const std::uint32_t nfields = r.length(9, "fields");
  Field x, y, z, inten, tfield;
  for (std::uint32_t i = 0; i < nfields; ++i) {
    const std::string name = r.string("fields.name");
    Field f;
    f.offset = r.get<std::uint32_t>("fields.offset");
    f.type = r.get<std::uint8_t>("fields.datatype");
    const std::uint32_t count = r.get<std::uint32_t>("fields.count");
    f.present = true;
    if (field_size(f.type) == 0) r.fail("field '" + name + "' has unknown datatype " + std::to_string(f.type));
    if (count == 0) continue;  // PCL writes padding fields with count 0 on occasion
    if (name == "x") x = f;
    else if (name == "y") y = f;
    else if (name == "z") z = f;
    else if (name == "intensity" || name == "i") inten = f;
    else if ((name == "time" || name == "t" || name == "timestamp" || name == "offset_time") && !tfield.present) {
      tfield = f;
      out.time_field = name;
    }
  }
  const bool big = r.get<std::uint8_t>("is_bigendian") != 0;
  const std::uint32_t point_step = r.get<std::uint32_t>("point_step");
  const std::uint32_t row_step = r.get<std::uint32_t>("row_step");
  const auto data = r.bytes("data");
  r.get<std::uint8_t>("is_dense");
  r.finish();

  if (!x.present || !y.present || !z.present) r.fail("no x, y and z fields");
  for (const Field* f : {&x, &y, &z, &inten, &tfield})
    if (f->present && static_cast<std::uint64_t>(f->offset) + field_size(f->type) > point_step)
      r.fail("a field at offset " + std::to_string(f->offset) + " lies beyond point_step " + std::to_string(point_step));
  for (const Field* f : {&x, &y, &z})
    if (f->type != kFloat32 && f->type != kFloat64) r.fail("x/y/z must be float32 or float64");
  if (static_cast<std::uint64_t>(width) * point_step > row_step)
    r.fail("row_step " + std::to_string(row_step) + " < width " + std::to_string(width) + " * point_step " +
           std::to_string(point_step));
  if (static_cast<std::uint64_t>(height) * row_step > data.size())
    r.fail("data holds " + std::to_string(data.size()) + " bytes, height * row_step = " +
           std::to_string(static_cast<std::uint64_t>(height) * row_step));
  out.width = width;
  out.height = height;
  out.payload_bytes = data.size();
  out.xyz_double = x.type == kFloat64;
  const bool want_i = params.keep_intensity && inten.present;
  const bool want_t = params.keep_time && tfield.present;
  const double t_unit = tfield.type == kFloat32 || tfield.type == kFloat64 ? 1.0 : 1e-9;
  if (want_t) out.time_s.reserve(static_cast<std::size_t>(width) * height);
  if (!want_t) out.time_field.clear();
  const std::size_t n = static_cast<std::size_t>(width) * height;
  out.cloud.points.reserve(n);
  if (want_i) out.cloud.intensity.reserve(n);
  // The common layout (float32 x, y, z at 0, 4, 8 in host order) without per-field dispatch.
  const bool fast = x.type == kFloat32 && y.type == kFloat32 && z.type == kFloat32 && x.offset + 4 == y.offset &&
                    y.offset + 4 == z.offset && big == (std::endian::native == std::endian::big);
  for (std::uint32_t row = 0; row < height; ++row) {
    const std::uint8_t* rp = data.data() + static_cast<std::size_t>(row) * row_step;
    for (std::uint32_t col = 0; col < width; ++col) {
      const std::uint8_t* p = rp + static_cast<std::size_t>(col) * point_step;
      Point3f q;
      if (fast) {
        std::memcpy(q.data(), p + x.offset, 12);
      } else {
        q = Point3f(to_float(load_field(p + x.offset, x.type, big)), to_float(load_field(p + y.offset, y.type, big)),
                    to_float(load_field(p + z.offset, z.type, big)));
      }
      if (params.drop_non_finite && !q.allFinite()) {
        ++out.dropped;
        continue;
      }
      out.cloud.points.push_back(q);
      if (want_i) out.cloud.intensity.push_back(to_float(load_field(p + inten.offset, inten.type, big)));
      if (want_t) out.time_s.push_back(load_field(p + tfield.offset, tfield.type, big) * t_unit);
    }
  }
  return out;
}

DecodedOdometry decode_odometry(const BagMessageView& m, const std::string& where) {
  MsgReader r(m, where, kOdometryType);
  DecodedOdometry o;
  o.header = r.header();
  o.child_frame_id = r.string("child_frame_id");
  o.T_frame_child = r.pose("pose.pose");
  r.skip_doubles(36, "pose.covariance");
  r.skip_doubles(6, "twist.twist");
  r.skip_doubles(36, "twist.covariance");
  r.finish();
  return o;
}

std::vector<DecodedTransform> decode_tf_message(const BagMessageView& m, const std::string& where) {
  MsgReader r(m, where, kTfMessageType);
  // Each TransformStamped is at least 4+4+4+4+56 bytes.
  const std::uint32_t n = r.length(72, "transforms");
  std::vector<DecodedTransform> out(n);
  for (DecodedTransform& t : out) {
    t.header = r.header();
    t.child_frame_id = r.string("child_frame_id");
    t.T_parent_child = r.pose("transform");
  }
  r.finish();
  return out;
}

DecodedLaserScan decode_laser_scan(const BagMessageView& m, const std::string& where) {
  MsgReader r(m, where, kLaserScanType);
  DecodedLaserScan s;
  s.header = r.header();
  s.angle_min = r.get<float>("angle_min");
  s.angle_max = r.get<float>("angle_max");
  s.angle_increment = r.get<float>("angle_increment");
  s.time_increment = r.get<float>("time_increment");
  s.scan_time = r.get<float>("scan_time");
  s.range_min = r.get<float>("range_min");
  s.range_max = r.get<float>("range_max");
  const std::uint32_t n = r.length(4, "ranges");
  s.ranges.resize(n);
  for (float& v : s.ranges) v = r.get<float>("ranges");
  const std::uint32_t ni = r.length(4, "intensities");
  for (std::uint32_t i = 0; i < ni; ++i) r.get<float>("intensities");
  r.finish();
  return s;
}

DecodedJointState decode_joint_state(const BagMessageView& m, const std::string& where) {
  MsgReader r(m, where, kJointStateType);
  DecodedJointState j;
  j.header = r.header();
  const std::uint32_t nn = r.length(4, "name");
  j.name.reserve(nn);
  for (std::uint32_t i = 0; i < nn; ++i) j.name.push_back(r.string("name"));
  const std::uint32_t np = r.length(8, "position");
  j.position.resize(np);
  for (double& v : j.position) v = r.get<double>("position");
  const std::uint32_t nv = r.length(8, "velocity");
  for (std::uint32_t i = 0; i < nv; ++i) r.get<double>("velocity");
  const std::uint32_t ne = r.length(8, "effort");
  for (std::uint32_t i = 0; i < ne; ++i) r.get<double>("effort");
  r.finish();
  return j;
}

DecodedImu decode_imu(const BagMessageView& m, const std::string& where) {
  MsgReader r(m, where, kImuType);
  DecodedImu o;
  o.header = r.header();
  double q[4];
  for (double& v : q) v = r.get<double>("orientation");
  const Eigen::Quaterniond Q(q[3], q[0], q[1], q[2]);
  const double n = Q.norm();
  const double cov0 = r.get<double>("orientation_covariance");
  r.skip_doubles(8, "orientation_covariance");
  r.skip_doubles(3 + 9 + 3 + 9, "angular_velocity, linear_acceleration");
  r.finish();
  if (cov0 == -1.0) r.fail("no orientation estimate (orientation_covariance[0] = -1)");
  if (!std::isfinite(n) || std::abs(n - 1.0) > 1e-3)
    r.fail("orientation is not a unit quaternion (|q| = " + std::to_string(n) + ")");
  o.orientation = Q.normalized();
  return o;
}

std::string ros1_md5sum(const std::string& type) {
  // genmsg md5sums of the standard definitions (as rosmsg md5 prints them).
  if (type == kPointCloud2Type) return "1158d486dd51d683ce2f1be655c3c181";
  if (type == kOdometryType) return "cd5e73d190d741a2f92e81eda573aca7";
  if (type == kTfMessageType) return "94810edda583a504dfda3829e70d7eec";
  if (type == kLaserScanType) return "90c7ef2dc6895d81024acba2ac42f369";
  if (type == kJointStateType) return "3066dcd76a6cfaef579bd0f34173e9fd";
  if (type == kImuType) return "6a62c6daae103f4ff57a132d6f95cec2";
  return {};
}

}  // namespace rescuemap
