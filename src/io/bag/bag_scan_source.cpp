// From a bag's messages to the mapper's scan sequence (bag_scan_source.hpp).

#include "rescuemap/io/bag/bag_scan_source.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/bag/ros_messages.hpp"
#include "rescuemap/io/bag/tf_tree.hpp"
#include "rescuemap/sensor/pose6.hpp"

#include <Eigen/Geometry>

namespace rescuemap {

namespace {

constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

[[noreturn]] void bag_fail(const std::string& file, const std::string& what) {
  throw ParseError(file, ParseError::Where::kNone, 0, what);
}

// The one topic of `type`, or the named one (checked to exist and have that type);
// "" when there is none and it is not required; several candidates are an error.
std::string pick_topic(const std::string& file, const std::vector<const BagConnection*>& conns, const std::string& want,
                       const char* type, const char* flag, bool required) {
  std::vector<std::string> found;
  for (const BagConnection* c : conns) {
    if (!want.empty() && c->topic == want) {
      if (c->type != type) bag_fail(file, "topic " + want + " has type " + c->type + ", " + flag + " needs " + type);
      return want;
    }
    if (c->type == type && std::find(found.begin(), found.end(), c->topic) == found.end()) found.push_back(c->topic);
  }
  if (!want.empty()) bag_fail(file, std::string("has no topic ") + want + " (" + flag + ")");
  if (found.size() == 1) return found[0];
  if (found.empty()) {
    if (required) bag_fail(file, std::string("has no ") + type + " topic");
    return {};
  }
  std::string list;
  for (const auto& t : found) list += " " + t;
  bag_fail(file, std::string("has several ") + type + " topics (" + list.substr(1) + "): choose one with " + flag);
}

struct TiltSample {
  std::int64_t stamp_ns;
  double angle;
};

// Monotonic runs of the tilt angle: [first, last] sample indices of each nod. A
// run turns when the angle has come back more than nod_hysteresis_deg from the
// run's extreme (reading noise does not split a sweep). A run starts at its first
// reading (after a gap, the first of the stop; 2D scans at rest before the sweep
// become lines at one tilt) and ends at its extreme.
std::vector<std::pair<std::size_t, std::size_t>> find_nods(const std::vector<TiltSample>& tilt,
                                                           const BagScanSourceParams& p) {
  std::vector<std::pair<std::size_t, std::size_t>> nods;
  if (tilt.size() < 2) return nods;
  const double h = p.nod_hysteresis_deg * kRadPerDeg;
  const std::int64_t max_gap = to_ns(p.max_tilt_gap_s);
  std::size_t s = 0, e = 0;
  int dir = 0;
  auto close = [&]() {
    if (dir == 0 || e <= s) return;
    if (std::abs(tilt[e].angle - tilt[s].angle) >= p.min_nod_deg * kRadPerDeg) nods.emplace_back(s, e);
  };
  for (std::size_t i = 1; i < tilt.size(); ++i) {
    const double a = tilt[i].angle;
    if (stamp_distance(tilt[i].stamp_ns, tilt[i - 1].stamp_ns) > static_cast<std::uint64_t>(max_gap)) {
      close();
      s = e = i;
      dir = 0;
      continue;
    }
    if (dir == 0) {
      if (std::abs(a - tilt[s].angle) > h) {
        dir = a > tilt[s].angle ? 1 : -1;
        e = i;
      }
      continue;
    }
    if ((a - tilt[e].angle) * dir >= 0) {
      e = i;
    } else if ((tilt[e].angle - a) * dir > h) {
      close();
      s = e;
      e = i;
      dir = -dir;
    }
  }
  close();
  return nods;
}

}  // namespace

void BagScanSourceParams::validate() const {
  require_in_range("max_pose_gap_s", max_pose_gap_s, 0.0, 60.0);
  require_in_range("min_nod_deg", min_nod_deg, 0.1, 360.0);
  require_in_range("max_tilt_gap_s", max_tilt_gap_s, 0.001, 60.0);
  require_in_range("nod_hysteresis_deg", nod_hysteresis_deg, 0.01, 45.0);
  if (start_s >= 0 && end_s >= 0 && end_s < start_s) throw InvalidArgument("end_s < start_s");
  mount.validate();
  assembly.validate();
}

BagScanSet read_bag_scans(BagReader& bag, const BagScanSourceParams& p) {
  p.validate();
  const std::string& file = bag.file();
  BagScanSet out;
  out.file = file;

  // Pass 1: the bag's first stamp (for --start/--end), tf, every Odometry topic and
  // every joint (ROS 1 bags name their connections only inside the chunks, so the
  // topics are chosen after this pass, not before it).
  TfTree tf;
  struct OdomTrack {
    PoseSeries series;
    std::string frame, child;
    std::int64_t last_ns = INT64_MIN;
  };
  std::map<std::string, OdomTrack> odoms;           // by topic
  std::map<std::string, std::vector<TiltSample>> joints;  // by joint name
  std::int64_t first_ns = INT64_MAX;
  // --tilt-frame: the angle of parent -> tilt link about the mount's tilt axis (y):
  // R_rel = R_robot_tilt^T · R_parent_link = Ry(θ); anything off that axis by more
  // than 1 degree means the frame is not the tilt link as mounted.
  PoseSeries imu;  // rotation only
  std::int64_t imu_last_ns = INT64_MIN;
  std::vector<TiltSample> tf_tilt;
  std::string tilt_parent;
  const Eigen::Matrix3d R_robot_tilt = to_transform(p.mount.tilt_in_robot).rotation();
  auto tilt_from_link = [&](const DecodedTransform& t, const std::string& where) {
    if (tilt_parent.empty()) tilt_parent = t.header.frame_id;
    const Eigen::Matrix3d R = R_robot_tilt.transpose() * t.T_parent_child.rotation();
    const double theta = std::atan2(R(0, 2), R(0, 0));
    const Eigen::Matrix3d Ry = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const double off = (R - Ry).cwiseAbs().maxCoeff();
    if (!(off <= std::sin(kRadPerDeg)))
      throw ParseError(where, ParseError::Where::kNone, 0,
                       "tf " + t.header.frame_id + " -> " + t.child_frame_id +
                           " is not a rotation about the mount's tilt axis (y; off by " + std::to_string(off) + ")");
    return theta;
  };
  bag.read([&](const BagMessageView& m) {
    first_ns = std::min(first_ns, m.stamp_ns);
    const BagConnection& c = *m.connection;
    if (c.type == kOdometryType && p.odom_frame.empty() && (p.odom_topic.empty() || c.topic == p.odom_topic)) {
      const std::string where = describe_message(file, m);
      DecodedOdometry o = decode_odometry(m, where);
      OdomTrack& tr = odoms[c.topic];
      if (o.header.stamp_ns < tr.last_ns)
        throw ParseError(where, ParseError::Where::kNone, 0, "odometry clock goes backwards (" +
                                                                 std::to_string(o.header.stamp_ns) + " ns after " +
                                                                 std::to_string(tr.last_ns) + " ns)");
      tr.last_ns = o.header.stamp_ns;
      if (tr.series.empty()) {
        tr.frame = o.header.frame_id;
        tr.child = o.child_frame_id;
      }
      tr.series.add(o.header.stamp_ns, o.T_frame_child);
    } else if (c.type == kTfMessageType && (c.topic == "/tf" || c.topic == "/tf_static" || c.topic == "tf" ||
                                            c.topic == "tf_static")) {
      const bool is_static = c.topic.find("static") != std::string::npos;
      for (const DecodedTransform& t : decode_tf_message(m, describe_message(file, m))) {
        tf.add(t.header.frame_id, t.child_frame_id, t.header.stamp_ns, t.T_parent_child, is_static);
        if (!p.tilt_frame.empty() && t.child_frame_id == p.tilt_frame && !is_static)
          tf_tilt.push_back({t.header.stamp_ns, tilt_from_link(t, describe_message(file, m))});
      }
    } else if (c.type == kImuType && !p.imu_topic.empty() && c.topic == p.imu_topic) {
      const std::string where = describe_message(file, m);
      const DecodedImu u = decode_imu(m, where);
      if (u.header.stamp_ns <= imu_last_ns)
        throw ParseError(where, ParseError::Where::kNone, 0, "Imu clock goes backwards or repeats (" +
                                                                 std::to_string(u.header.stamp_ns) + " ns)");
      imu_last_ns = u.header.stamp_ns;
      Transform R = Transform::Identity();
      R.linear() = u.orientation.toRotationMatrix();
      imu.add(u.header.stamp_ns, R);
    } else if (c.type == kJointStateType && (p.cloud_topic.empty() || !p.scan_topic.empty())) {
      const std::string where = describe_message(file, m);
      DecodedJointState j = decode_joint_state(m, where);
      for (std::size_t k = 0; k < j.name.size() && k < j.position.size(); ++k) {
        if (!p.tilt_joint.empty() && j.name[k] != p.tilt_joint) continue;
        std::vector<TiltSample>& series = joints[j.name[k]];
        if (!series.empty() && j.header.stamp_ns <= series.back().stamp_ns)
          throw ParseError(where, ParseError::Where::kNone, 0, "joint " + j.name[k] + ": clock goes backwards or repeats (" +
                                                                   std::to_string(j.header.stamp_ns) + " ns)");
        series.push_back({j.header.stamp_ns, j.position[k]});
      }
    }
    return true;
  });
  if (first_ns == INT64_MAX) bag_fail(file, "has no messages");
  tf.sort();

  // The topics: named, or the only candidate.
  std::string cloud_topic, scan_topic, odom_topic, joint_name;
  const auto conns = bag.connections();
  auto has_type = [&](const char* type) {
    return std::any_of(conns.begin(), conns.end(), [&](const BagConnection* c) { return c->type == type; });
  };
  // A LaserScan topic is the scanner only when asked for, or when there is no PointCloud2 at all.
  if (!p.scan_topic.empty() || (p.cloud_topic.empty() && !has_type(kPointCloud2Type) && has_type(kLaserScanType)))
    scan_topic = pick_topic(file, conns, p.scan_topic, kLaserScanType, "--scan-topic", true);
  else
    cloud_topic = pick_topic(file, conns, p.cloud_topic, kPointCloud2Type, "--cloud-topic", true);
  if (p.odom_frame.empty()) odom_topic = pick_topic(file, conns, p.odom_topic, kOdometryType, "--odom-topic", !p.odom_topic.empty());
  static const OdomTrack kNoOdom;
  const OdomTrack& track = odoms.count(odom_topic) ? odoms.at(odom_topic) : kNoOdom;
  const PoseSeries& odom = track.series;
  const std::string& odom_child = track.child;
  out.odom_frame = track.frame;
  std::vector<TiltSample> tilt;
  if (!scan_topic.empty() && !p.tilt_frame.empty()) {
    std::stable_sort(tf_tilt.begin(), tf_tilt.end(),
                     [](const TiltSample& a, const TiltSample& b) { return a.stamp_ns < b.stamp_ns; });
    for (std::size_t i = 1; i < tf_tilt.size(); ++i)
      if (tf_tilt[i].stamp_ns == tf_tilt[i - 1].stamp_ns)
        bag_fail(file, "tf of the tilt link " + p.tilt_frame + " repeats stamp " + std::to_string(tf_tilt[i].stamp_ns) + " ns");
    joint_name = "tf " + tilt_parent + " -> " + p.tilt_frame;
    tilt = std::move(tf_tilt);
    if (tilt.size() < 2)
      bag_fail(file, "has " + std::to_string(tilt.size()) + " /tf transforms to the tilt link " + p.tilt_frame +
                         " (--tilt-frame): a nodding scanner needs its tilt");
  } else if (!scan_topic.empty()) {
    if (!p.tilt_joint.empty()) {
      joint_name = p.tilt_joint;
    } else if (joints.size() > 1) {
      std::string list;
      for (const auto& [n, v] : joints) list += " " + n;
      bag_fail(file, "has several joints (" + list.substr(1) + "): choose the tilt with --tilt-joint");
    } else if (joints.size() == 1) {
      joint_name = joints.begin()->first;
    }
    if (joints.count(joint_name)) tilt = std::move(joints[joint_name]);
    if (tilt.size() < 2)
      bag_fail(file, "has " + std::to_string(tilt.size()) + " readings of the tilt joint " +
                         (joint_name.empty() ? std::string("(none found)") : joint_name) + ": a nodding scanner needs its tilt");
  }

  // Where the pose guesses come from.
  std::string base = p.base_frame;
  if (!p.odom_frame.empty()) {
    if (base.empty()) bag_fail(file, "--odom-frame needs --base-frame");
    out.odom_frame = p.odom_frame;
    out.pose_source = "tf " + p.odom_frame + " -> " + base;
  } else if (!odom_topic.empty()) {
    if (odom.empty()) bag_fail(file, "odometry topic " + odom_topic + " has no messages");
    if (base.empty()) base = odom_child;
    out.pose_source = "odometry " + odom_topic;
  } else {
    out.pose_source = "none";
  }
  out.base_frame = base;
  const bool have_pose = out.pose_source != "none";
  if (!p.imu_topic.empty()) {
    (void)pick_topic(file, conns, p.imu_topic, kImuType, "--imu-topic", true);
    if (imu.empty()) bag_fail(file, "Imu topic " + p.imu_topic + " has no messages");
    out.pose_source += " + roll/pitch from Imu " + p.imu_topic;
  }
  const std::int64_t max_gap = to_ns(p.max_pose_gap_s);
  // Roll and pitch of the Imu at t (slerp between its bracketing samples) with
  // the yaw and position of T: R = Rz(yaw_odom) · Ry(pitch_imu) · Rx(roll_imu).
  auto with_imu_tilt = [&](const Transform& T, std::int64_t t, const std::string& where) -> Transform {
    const std::optional<Transform> Ri = imu.at(t, max_gap);
    if (!Ri)
      throw ParseError(where, ParseError::Where::kNone, 0,
                       "no Imu orientation on " + p.imu_topic + " within " + std::to_string(p.max_pose_gap_s) +
                           " s of the scan");
    const Pose6 odo = pose6_from_transform(T), att = pose6_from_transform(*Ri);
    Pose6 g = odo;
    g.roll = att.roll;
    g.pitch = att.pitch;
    return to_transform(g);
  };
  // T_odom_base at t, or an error naming the scan.
  auto base_pose = [&](std::int64_t t, const std::string& where) -> Transform {
    if (!have_pose) return Transform::Identity();
    std::optional<Transform> T;
    std::string why;
    if (!p.odom_frame.empty()) {
      T = tf.lookup(p.odom_frame, base, t, max_gap, &why);
    } else {
      T = odom.at(t, max_gap);
      if (!T) why = "no odometry on " + odom_topic + " within " + std::to_string(p.max_pose_gap_s) + " s of the scan";
      else if (!base.empty() && base != odom_child) {
        // Odometry of another child frame: chain to the base frame through tf.
        auto T_child_base = tf.lookup(odom_child, base, t, max_gap, &why);
        if (!T_child_base) T.reset();
        else T = (*T) * (*T_child_base);
      }
    }
    if (!T) throw ParseError(where, ParseError::Where::kNone, 0, "no pose guess: " + why);
    return *T;
  };
  auto base_guess = [&](std::int64_t t, const std::string& where) -> Transform {
    const Transform T = base_pose(t, where);
    return p.imu_topic.empty() ? T : with_imu_tilt(T, t, where);
  };
  auto in_window = [&](std::int64_t t) {
    const double rel = static_cast<double>(stamp_diff(t, first_ns)) * 1e-9;
    return !((p.start_s >= 0 && rel < p.start_s) || (p.end_s >= 0 && rel > p.end_s));
  };

  if (!cloud_topic.empty()) {
    out.kind = "pointcloud2";
    out.scan_topic = cloud_topic;
    PointCloud2Params pc;
    pc.keep_intensity = p.keep_intensity;
    pc.keep_time = p.deskew;
    if (p.deskew && !have_pose) bag_fail(file, "--deskew needs odometry (an Odometry topic or --odom-frame)");
    std::int64_t last = INT64_MIN;
    bag.read([&](const BagMessageView& m) {
      if (m.connection->topic != cloud_topic) return true;
      const std::string where = describe_message(file, m);
      DecodedPointCloud2 d = decode_point_cloud2(m, where, pc);
      std::int64_t t = d.header.stamp_ns != 0 ? d.header.stamp_ns : m.stamp_ns;
      if (t < last)
        throw ParseError(where, ParseError::Where::kNone, 0, "clock goes backwards (stamp " + std::to_string(t) +
                                                                 " ns after " + std::to_string(last) + " ns)");
      last = t;
      if (!in_window(t)) return true;
      const std::string frame = d.header.frame_id;
      if (out.sensor_frame.empty()) out.sensor_frame = frame;
      Transform T = base_guess(t, where);
      Transform T_bs = Transform::Identity();
      if (have_pose && !frame.empty() && !base.empty() && frame != base) {
        std::string why;
        auto T_base_sensor = tf.lookup(base, frame, t, max_gap, &why);
        if (!T_base_sensor)
          throw ParseError(where, ParseError::Where::kNone, 0, "cloud frame " + frame + " is not linked to " + base + ": " + why);
        T_bs = *T_base_sensor;
        T = T * T_bs;
      }
      if (p.deskew && !d.cloud.empty()) {
        if (d.time_s.size() != d.cloud.size())
          throw ParseError(where, ParseError::Where::kNone, 0,
                           "--deskew needs a per-point time field (time, t, timestamp or offset_time); the cloud has none");
        // p_scan = (T_odom_sensor(t))^-1 · T_odom_sensor(t + τ) · p: the odometry's
        // motion between the stamp and each point's time (the mount is rigid over
        // one revolution). Points of one firing share τ: one transform per run.
        const Transform T_inv = (base_pose(t, where) * T_bs).inverse();
        double last_tau = std::numeric_limits<double>::quiet_NaN();
        Eigen::Matrix3f R = Eigen::Matrix3f::Identity();
        Eigen::Vector3f x = Eigen::Vector3f::Zero();
        for (std::size_t i = 0; i < d.cloud.size(); ++i) {
          const double tau = d.time_s[i];
          if (!std::isfinite(tau) || std::abs(tau) > 10.0)
            throw ParseError(where, ParseError::Where::kNone, 0,
                             "point " + std::to_string(i) + ": time " + std::to_string(tau) + " s is not within 10 s of the stamp");
          if (tau != last_tau) {
            const Transform M = T_inv * base_pose(t + to_ns(tau), where) * T_bs;
            R = M.rotation().cast<float>();
            x = M.translation().cast<float>();
            last_tau = tau;
          }
          d.cloud.points[i] = R * d.cloud.points[i] + x;
        }
      }
      out.dropped_points += d.dropped;
      out.payload_bytes += d.payload_bytes;
      out.scans.push_back(BagScan{std::move(d.cloud), T, static_cast<double>(t) * 1e-9, frame, m.index});
      return true;
    });
    if (out.scans.empty()) bag_fail(file, "topic " + cloud_topic + " has no scans in the chosen time window");
    return out;
  }

  // The nodding scanner: the 2D scans of each nod, assembled in the robot frame.
  out.kind = "nodding";
  out.scan_topic = scan_topic;
  const auto nods = find_nods(tilt, p);
  if (nods.empty())
    bag_fail(file, "tilt joint " + joint_name + " never sweeps " + std::to_string(p.min_nod_deg) + " deg: no nods found");
  struct Pending {
    std::vector<Scan2D> scans;
    std::size_t first_index = 0;
    std::int64_t first_ns = 0;
    std::string first_where;
  };
  std::vector<Pending> pending(nods.size());
  std::optional<ScanGeometry> geom;
  std::int64_t last = INT64_MIN;
  std::string frame;
  bag.read([&](const BagMessageView& m) {
    if (m.connection->topic != scan_topic) return true;
    const std::string where = describe_message(file, m);
    DecodedLaserScan s = decode_laser_scan(m, where);
    const std::int64_t t = s.header.stamp_ns;
    if (t <= last)
      throw ParseError(where, ParseError::Where::kNone, 0, "clock goes backwards or repeats (stamp " + std::to_string(t) +
                                                               " ns after " + std::to_string(last) + " ns)");
    last = t;
    ScanGeometry g;
    g.angle_min = s.angle_min;
    g.angle_increment = s.angle_increment;
    g.time_increment = s.time_increment;
    g.range_min = s.range_min;
    g.range_max = s.range_max;
    g.num_beams = s.ranges.size();
    if (!geom) {
      geom = g;
      frame = s.header.frame_id;
    } else if (g.num_beams != geom->num_beams || g.angle_min != geom->angle_min ||
               g.angle_increment != geom->angle_increment) {
      throw ParseError(where, ParseError::Where::kNone, 0, "scan geometry changes within the bag (beams " +
                                                               std::to_string(g.num_beams) + " vs " +
                                                               std::to_string(geom->num_beams) + ")");
    }
    // The nod whose tilt span holds the scan's beam 0 (its last beams may lie a little
    // beyond the extreme reading; the assembly interpolates them from the readings after it).
    for (std::size_t k = 0; k < nods.size(); ++k) {
      if (t >= tilt[nods[k].first].stamp_ns && t <= tilt[nods[k].second].stamp_ns) {
        if (!in_window(t)) break;
        if (pending[k].scans.empty()) {
          pending[k].first_index = m.index;
          pending[k].first_ns = t;
          pending[k].first_where = where;
        }
        pending[k].scans.push_back(Scan2D{static_cast<double>(stamp_diff(t, first_ns)) * 1e-9, std::move(s.ranges)});
        break;
      }
    }
    return true;
  });
  if (!geom) bag_fail(file, "topic " + scan_topic + " has no messages");
  out.sensor_frame = frame;
  for (std::size_t k = 0; k < nods.size(); ++k) {
    Pending& pn = pending[k];
    if (pn.scans.size() < p.min_scans_per_nod) continue;
    // Tilt readings from 1 s before to 1 s after the nod (interpolation is local; beams
    // just past the extreme need the readings after it), stamps relative to the bag's
    // start (seconds since the epoch would lose the beam times' microseconds in the sum).
    std::vector<ActuatorSample> ts;
    const std::int64_t lo = tilt[nods[k].first].stamp_ns, hi = tilt[nods[k].second].stamp_ns;
    for (const TiltSample& r : tilt)
      if ((r.stamp_ns >= lo || stamp_distance(lo, r.stamp_ns) <= 1000000000u) &&
          (r.stamp_ns <= hi || stamp_distance(r.stamp_ns, hi) <= 1000000000u))
        ts.push_back({static_cast<double>(stamp_diff(r.stamp_ns, first_ns)) * 1e-9, r.angle});
    AssemblyResult a = assemble_scan(pn.scans, *geom, ts, p.mount, p.assembly);
    const std::int64_t t0 = pn.first_ns;
    out.scans.push_back(BagScan{std::move(a.cloud), base_guess(t0, pn.first_where), static_cast<double>(t0) * 1e-9,
                                base.empty() ? std::string("base_link") : base, pn.first_index});
  }
  if (out.scans.empty()) bag_fail(file, "no nod of the tilt joint holds " + std::to_string(p.min_scans_per_nod) + " scans of " + scan_topic);
  return out;
}

}  // namespace rescuemap
