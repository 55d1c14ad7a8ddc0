#pragma once
// The schema of SimulationParams (rescuemap/config/schema.hpp): the keys of a
// simulator profile (profiles/sim-*.yaml; sim-default.yaml is the defaults as
// `rescuemap simulate --print-profile` writes them). Mount angles are degrees
// in the file (roll_deg, pitch_deg, yaw_deg) and radians in Pose6. Ranges are
// checked by the structs' validate() (ArenaParams, LaserScannerParams, ...),
// which the simulator calls; the schema carries units and help.

#include <string>

#include "rescuemap/config/schema.hpp"
#include "rescuemap/core/units.hpp"
#include "rescuemap/sim/simulation_params.hpp"

namespace rescuemap {

inline const config::Schema<Pose6>& pose6_schema() {
  static const config::Schema<Pose6> s = [] {
    config::Schema<Pose6> x;
    x.num("x", &Pose6::x, "m", {}, "offset along x")
        .num("y", &Pose6::y, "m", {}, "offset along y")
        .num("z", &Pose6::z, "m", {}, "offset along z")
        .num("roll_deg", &Pose6::roll, "deg", {}, "rotation about x", kDeg)
        .num("pitch_deg", &Pose6::pitch, "deg", {}, "rotation about y", kDeg)
        .num("yaw_deg", &Pose6::yaw, "deg", {}, "rotation about z", kDeg);
    return x;
  }();
  return s;
}

inline const config::Schema<SimulationParams>& simulation_schema() {
  using A = ArenaParams;
  using L = LaserScannerParams;
  using T = TiltActuatorParams;
  using Pa = PathParams;
  using O = OdometryNoiseParams;
  static const config::Schema<SimulationParams> s = [] {
    config::Schema<ArenaParams> a;
    a.num("path_width", &A::path_width, "m", {}, "lane between blocks and outer walls")
        .num("block_length", &A::block_length, "m", {}, "each block along x")
        .num("block_width", &A::block_width, "m", {}, "blocks along y (= middle region width)")
        .num("stepfield_length", &A::stepfield_length, "m", {}, "between the blocks")
        .num("wall_height", &A::wall_height, "m", {}, "height of every wall")
        .num("wall_thickness", &A::wall_thickness, "m", {}, "thickness of every wall")
        .num("ramp_deg", &A::ramp_deg, "deg", {}, "slope of the sideways and ridge ramps")
        .num("ramp_length", &A::ramp_length, "m", {}, "one ramp panel along the lane")
        .num("steep_ramp_deg", &A::steep_ramp_deg, "deg", {}, "slope of the steep ridge")
        .num("stepfield_cell", &A::stepfield_cell, "m", {}, "post size of the stepfield")
        .num("stepfield_max_height", &A::stepfield_max_height, "m", {}, "tallest stepfield post")
        .num("fiducial_size", &A::fiducial_size, "m", {}, "fiducial cube edge")
        .boolean("sideways_ramps", &A::sideways_ramps, "sideways ramps on the south side")
        .boolean("ridge_ramps", &A::ridge_ramps, "north side: four ramps meeting pairwise")
        .boolean("steep_ramps", &A::steep_ramps, "a steep ridge on the east side")
        .boolean("stairs", &A::stairs, "stairs instead of the stepfield, up to the east block's roof")
        .boolean("second_level", &A::second_level, "railing and objects on the east block's roof")
        .boolean("pit_and_step", &A::pit_and_step,
                 "west lane: a pit against the outer wall and a stair step across the lane")
        .num("pit_depth", &A::pit_depth, "m", {}, "depth of the pit")
        .num("stair_step_height", &A::stair_step_height, "m", {}, "a platform the robot climbs up and down")
        .integer("clutter_boxes", &A::clutter_boxes, "", {}, "boxes against the walls, seeded")
        .integer("fiducials", &A::fiducials, "", {}, "cubes on the walls, seeded");
    config::Schema<LaserScannerParams> l;
    l.num("fov_deg", &L::fov_deg, "deg", {}, "total field of view, centred on the scanner's x axis")
        .num("step_deg", &L::step_deg, "deg", {}, "angular resolution")
        .num("range_min", &L::range_min, "m", {}, "shortest reading")
        .num("range_max", &L::range_max, "m", {}, "longest reading")
        .num("scan_rate_hz", &L::scan_rate_hz, "Hz", {}, "2D scans per second")
        .num("mirror_fraction", &L::mirror_fraction, "", {}, "part of a mirror turn spent measuring the FOV")
        .num("noise_sigma_near", &L::noise_sigma_near, "m", {}, "range noise sigma up to noise_near_limit")
        .num("noise_near_limit", &L::noise_near_limit, "m", {}, "end of the near noise zone")
        .num("noise_relative_far", &L::noise_relative_far, "", {},
             "sigma as a fraction of the range beyond noise_near_limit")
        .num("range_resolution", &L::range_resolution, "m", {}, "readings are quantised to this; 0 = off")
        .num("dropout_probability", &L::dropout_probability, "", {},
             "chance that a beam with a target reports no return")
        .enumeration_fn(
            "no_return", &L::no_return, {NoReturn::kZero, NoReturn::kAboveMax},
            [](NoReturn n) { return std::string(n == NoReturn::kZero ? "zero" : "above_max"); },
            [](const std::string& n) {
              if (n == "zero") return NoReturn::kZero;
              if (n == "above_max") return NoReturn::kAboveMax;
              throw InvalidArgument("must be zero or above_max, not '" + n + "'");
            },
            "what a beam without return reads: 0 (Hokuyo) or range_max + 1 m (SICK)")
        .boolean("noise", &L::noise, "false: exact ranges, dropouts off too");
    config::Schema<TiltActuatorParams> t;
    t.num("start_deg", &T::start_deg, "deg", {}, "tilted back (scanner looking up)")
        .num("end_deg", &T::end_deg, "deg", {}, "tilted forward (looking down)")
        .num("sweep_time_s", &T::sweep_time_s, "s", {}, "duration of the uniform sweep")
        .num("sample_rate_hz", &T::sample_rate_hz, "Hz", {}, "angle readings per second")
        .num("angle_noise_deg", &T::angle_noise_deg, "deg", {}, "sigma of each reading")
        .num("latency_s", &T::latency_s, "s", {}, "reading stamped t is the angle at t - latency_s")
        .num("resolution_deg", &T::resolution_deg, "deg", {}, "readings quantised to this (RX-10: 0.29); 0 = off")
        .boolean("noise", &T::noise, "false: exact readings (latency still applies)");
    config::Schema<MountParams> m;
    m.nest("tilt_in_robot.", &MountParams::tilt_in_robot, pose6_schema(), "T_robot_tilt")
        .nest("scanner_in_tilt.", &MountParams::scanner_in_tilt, pose6_schema(), "T_tilt_scanner");
    config::Schema<PathParams> p;
    p.num("stop_spacing_m", &Pa::stop_spacing_m, "m", {}, "distance driven between stops")
        .integer("laps", &Pa::laps, "", {}, "laps of a long run: laps - 1 more loops before the final `loops`, revisiting every place")
        .num("loops", &Pa::loops, "", {}, "how far to drive, in loops of the lane centre line")
        .num("lateral_jitter_m", &Pa::lateral_jitter_m, "m", {}, "sigma of the offset from the centre line")
        .num("yaw_jitter_deg", &Pa::yaw_jitter_deg, "deg", {}, "sigma of the heading offset from the lane direction")
        .num("speed_mps", &Pa::speed_mps, "m/s", {}, "driving speed (for the stamps)")
        .num("settle_s", &Pa::settle_s, "s", {}, "pause before each sweep")
        .num("footprint_half_length", &Pa::footprint_half_length, "m", {}, "wheel contact points for the ground pose")
        .num("footprint_half_width", &Pa::footprint_half_width, "m", {}, "wheel contact points for the ground pose");
    config::Schema<OdometryNoiseParams> o;
    o.boolean("enabled", &O::enabled, "false: odometry = planar truth, IMU exact")
        .num("trans_bias", &O::trans_bias, "", {}, "systematic distance over-read, fraction of distance")
        .num("trans_noise", &O::trans_noise, "", {}, "sigma, fraction of distance")
        .num("lateral_noise", &O::lateral_noise, "m/m", {}, "sigma per m driven")
        .num("rot_noise", &O::rot_noise, "rad/rad", {}, "sigma per rad turned")
        .num("rot_noise_per_m_deg", &O::rot_noise_per_m_deg, "deg/m", {}, "sigma per m driven")
        .num("heading_drift_deg_per_m", &O::heading_drift_deg_per_m, "deg/m", {}, "systematic, per m driven")
        .num("slip_probability", &O::slip_probability, "", {}, "per step on flat floor")
        .num("slip_probability_rough", &O::slip_probability_rough, "", {}, "per step touching a rough zone")
        .num("slip_trans_m", &O::slip_trans_m, "m", {}, "largest extra distance of a slip event")
        .num("slip_yaw_deg", &O::slip_yaw_deg, "deg", {}, "largest heading error of a slip event")
        .num("imu_sigma_deg", &O::imu_sigma_deg, "deg", {}, "roll/pitch noise");
    config::Schema<NoddingScannerParams> sensor;
    sensor.nest("scanner.", &NoddingScannerParams::scanner, l, "the 2D laser scanner (Hokuyo URG-04LX by default)")
        .nest("tilt.", &NoddingScannerParams::tilt, t, "the tilt actuator that nods the scanner")
        .nest("mount.", &NoddingScannerParams::mount, m, "where the scanner sits on the robot");
    config::Schema<SimulationParams> x;
    x.integer("threads", &SimulationParams::threads, "", config::Range::closed(1, 256), "threads for the ray casting")
        .nest("arena.", &SimulationParams::arena, a, "the NIST-style arena (SYSTEM.md section 8)")
        .nest("", &SimulationParams::sensor, sensor)
        .nest("path.", &SimulationParams::path, p, "the robot's drive through the arena")
        .nest("odometry.", &SimulationParams::odometry, o, "the odometry and IMU error model");
    return x;
  }();
  return s;
}

}  // namespace rescuemap
