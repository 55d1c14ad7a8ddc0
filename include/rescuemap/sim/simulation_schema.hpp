#pragma once
// The schema of SimulationParams (rescuemap/config/schema.hpp): the keys of a
// simulator profile (profiles/sim-*.yaml; sim-default.yaml is the defaults as
// `rescuemap simulate --print-profile` writes them). Mount angles are degrees
// in the file (roll_deg, pitch_deg, yaw_deg) and radians in Pose6. The ranges of
// the simulator's own structs (arena, path, odometry, threads) are spelled here
// and checked through the schema by their validate() (src/sim/), which keeps only
// the cross-field rules; the sensor layer's structs (scanner, tilt, mount) have
// theirs in rescuemap/sensor/sensor_schema.hpp, nested here.

#include <string>

#include "rescuemap/config/schema.hpp"
#include "rescuemap/core/units.hpp"
#include "rescuemap/sensor/sensor_schema.hpp"
#include "rescuemap/sim/simulation_params.hpp"

namespace rescuemap {

inline const config::Schema<ArenaParams>& arena_schema() {
  using config::Range;
  using P = ArenaParams;
  static const config::Schema<ArenaParams> s = [] {
    config::Schema<ArenaParams> x;
    x.num("path_width", &P::path_width, "m", Range::closed(0.6, 5), "lane between blocks and outer walls")
        .num("block_length", &P::block_length, "m", Range::closed(0.5, 20), "each block along x")
        .num("block_width", &P::block_width, "m", Range::closed(0.5, 20), "blocks along y (= middle region width)")
        .num("stepfield_length", &P::stepfield_length, "m", Range::closed(0.2, 10), "between the blocks")
        .num("wall_height", &P::wall_height, "m", Range::closed(0.3, 5), "height of every wall")
        .num("wall_thickness", &P::wall_thickness, "m", Range::closed(0.01, 0.5), "thickness of every wall")
        .num("ramp_deg", &P::ramp_deg, "deg", Range::closed(1, 35), "slope of the sideways and ridge ramps")
        .num("ramp_length", &P::ramp_length, "m", Range::closed(0.3, 5), "one ramp panel along the lane")
        .num("steep_ramp_deg", &P::steep_ramp_deg, "deg", Range::closed(1, 45), "slope of the steep ridge")
        .num("stepfield_cell", &P::stepfield_cell, "m", Range::closed(0.05, 1), "post size of the stepfield")
        .num("stepfield_max_height", &P::stepfield_max_height, "m", Range::closed(0, 1), "tallest stepfield post")
        .num("fiducial_size", &P::fiducial_size, "m", Range::closed(0.02, 0.5), "fiducial cube edge")
        .boolean("sideways_ramps", &P::sideways_ramps, "sideways ramps on the south side")
        .boolean("ridge_ramps", &P::ridge_ramps, "north side: four ramps meeting pairwise")
        .boolean("steep_ramps", &P::steep_ramps, "a steep ridge on the east side")
        .boolean("stairs", &P::stairs, "stairs instead of the stepfield, up to the east block's roof")
        .boolean("second_level", &P::second_level, "railing and objects on the east block's roof")
        .boolean("pit_and_step", &P::pit_and_step,
                 "west lane: a pit against the outer wall and a stair step across the lane")
        .num("pit_depth", &P::pit_depth, "m", Range::closed(0.02, 2), "depth of the pit")
        .num("stair_step_height", &P::stair_step_height, "m", Range::closed(0.01, 0.5), "a platform the robot climbs up and down")
        .integer("clutter_boxes", &P::clutter_boxes, "", Range::closed(0, 1000), "boxes against the walls, seeded")
        .integer("fiducials", &P::fiducials, "", Range::closed(0, 1000), "cubes on the walls, seeded");
    return x;
  }();
  return s;
}

inline const config::Schema<PathParams>& path_schema() {
  using config::Range;
  using P = PathParams;
  static const config::Schema<PathParams> s = [] {
    config::Schema<PathParams> x;
    x.num("stop_spacing_m", &P::stop_spacing_m, "m", Range::closed(0.1, 10), "distance driven between stops")
        .integer("laps", &P::laps, "", Range::closed(1, 50), "laps of a long run: laps - 1 more loops before the final `loops`, revisiting every place")
        .num("loops", &P::loops, "", Range::closed(0, 20), "how far to drive, in loops of the lane centre line")
        .num("lateral_jitter_m", &P::lateral_jitter_m, "m", Range::closed(0, 0.2), "sigma of the offset from the centre line")
        .num("yaw_jitter_deg", &P::yaw_jitter_deg, "deg", Range::closed(0, 45), "sigma of the heading offset from the lane direction")
        .num("speed_mps", &P::speed_mps, "m/s", Range::closed(0.01, 10), "driving speed (for the stamps)")
        .num("settle_s", &P::settle_s, "s", Range::closed(0, 60), "pause before each sweep")
        .num("footprint_half_length", &P::footprint_half_length, "m", Range::closed(0.05, 1), "wheel contact points for the ground pose")
        .num("footprint_half_width", &P::footprint_half_width, "m", Range::closed(0.05, 1), "wheel contact points for the ground pose");
    return x;
  }();
  return s;
}

inline const config::Schema<OdometryNoiseParams>& odometry_noise_schema() {
  using config::Range;
  using P = OdometryNoiseParams;
  static const config::Schema<OdometryNoiseParams> s = [] {
    config::Schema<OdometryNoiseParams> x;
    x.boolean("enabled", &P::enabled, "false: odometry = planar truth, IMU exact")
        .num("trans_bias", &P::trans_bias, "", Range::closed(-0.5, 0.5), "systematic distance over-read, fraction of distance")
        .num("trans_noise", &P::trans_noise, "", Range::closed(0, 0.5), "sigma, fraction of distance")
        .num("lateral_noise", &P::lateral_noise, "m/m", Range::closed(0, 0.5), "sigma per m driven")
        .num("rot_noise", &P::rot_noise, "rad/rad", Range::closed(0, 0.5), "sigma per rad turned")
        .num("rot_noise_per_m_deg", &P::rot_noise_per_m_deg, "deg/m", Range::closed(0, 20), "sigma per m driven")
        .num("heading_drift_deg_per_m", &P::heading_drift_deg_per_m, "deg/m", Range::closed(-20, 20), "systematic, per m driven")
        .num("slip_probability", &P::slip_probability, "", Range::closed(0, 1), "per step on flat floor")
        .num("slip_probability_rough", &P::slip_probability_rough, "", Range::closed(0, 1), "per step touching a rough zone")
        .num("slip_trans_m", &P::slip_trans_m, "m", Range::closed(0, 2), "largest extra distance of a slip event")
        .num("slip_yaw_deg", &P::slip_yaw_deg, "deg", Range::closed(0, 45), "largest heading error of a slip event")
        .num("imu_sigma_deg", &P::imu_sigma_deg, "deg", Range::closed(0, 10), "roll/pitch noise");
    return x;
  }();
  return s;
}

inline const config::Schema<SimulationParams>& simulation_schema() {
  static const config::Schema<SimulationParams> s = [] {
    config::Schema<NoddingScannerParams> sensor;
    sensor.nest("scanner.", &NoddingScannerParams::scanner, laser_scanner_schema(),
                "the 2D laser scanner (Hokuyo URG-04LX by default)")
        .nest("tilt.", &NoddingScannerParams::tilt, tilt_actuator_schema(), "the tilt actuator that nods the scanner")
        .nest("mount.", &NoddingScannerParams::mount, mount_schema(), "where the scanner sits on the robot");
    config::Schema<SimulationParams> x;
    x.integer("threads", &SimulationParams::threads, "", config::Range::closed(1, 256), "threads for the ray casting")
        .nest("arena.", &SimulationParams::arena, arena_schema(), "the NIST-style arena (SYSTEM.md section 8)")
        .nest("", &SimulationParams::sensor, sensor)
        .nest("path.", &SimulationParams::path, path_schema(), "the robot's drive through the arena")
        .nest("odometry.", &SimulationParams::odometry, odometry_noise_schema(), "the odometry and IMU error model");
    return x;
  }();
  return s;
}

}  // namespace rescuemap
