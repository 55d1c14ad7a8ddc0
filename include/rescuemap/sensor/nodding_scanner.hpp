#pragma once
// The whole 3D sensor: scanner + tilt actuator + mounting.

#include "rescuemap/sensor/laser_scanner.hpp"
#include "rescuemap/sensor/mount.hpp"
#include "rescuemap/sensor/tilt_actuator.hpp"

namespace rescuemap {

struct NoddingScannerParams {
  LaserScannerParams scanner;
  TiltActuatorParams tilt;
  MountParams mount;

  void validate() const {
    scanner.validate();
    tilt.validate();
    mount.validate();
  }
  // Stamps of the 2D scans recorded during a sweep that starts at t0: every
  // 1/scan_rate_hz while the whole scan (all beams) still fits into the sweep.
  std::vector<double> scan_stamps(double t0) const;
};

}  // namespace rescuemap
