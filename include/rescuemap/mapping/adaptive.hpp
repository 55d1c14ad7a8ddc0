#pragma once
// Data-adaptive mapper settings (docs/mapping.md, "Adaptive defaults"): the
// correspondence distance and the voxel size follow the data instead of
// per-data-set constants, so one set of defaults serves a 5 m arena and a 30 m
// outdoor run.
//
// Correspondence distance: KISS-ICP's adaptive threshold (Vizzo, Guadagnino,
// Mersch, Wiesmann, Behley, Stachniss 2023, "KISS-ICP: In Defense of
// Point-to-Point ICP", RA-L 8(2), Sec. III-C). The motion model (here: the
// odometry step on top of the last registered pose) predicts each scan's pose;
// the registration corrects it by the model deviation ΔT = T_pred⁻¹ · T_reg.
// Expressed as the largest point displacement it causes at the scan's range r,
//   δ = 2 r sin(θ/2) + ‖t‖      (θ the rotation angle of ΔT, t its translation; eq. 5-6),
// the deviations give σ = sqrt(mean δ²) over every registered scan so far, and
// the next scan's correspondence distance is sigma_factor · σ (KISS-ICP's 3σ,
// eq. 7): a point of the next scan lies within it of its partner unless the
// odometry errs by more than three standard deviations of what it erred so far.
//
// Voxel size: KISS-ICP derives it from the sensor's range (max_range / 100).
// A sensor's nominal range says little about the scene (a 30 m scanner in a
// 5 m arena), so here the size is the one at which the first scan keeps about
// voxel_points occupied voxels: every hand-tuned setting of this project lands
// there (hannover1 20 cm: 8-10k, the simulated arena 5 cm: 6-8k, the bunny 2 mm:
// ~8k points per scan), and the cost per registration stays bounded on dense
// 100k-point scans. A first scan with fewer points is not reduced.

#include <span>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"

namespace rescuemap {

// Used by the mapper where the fixed settings say "derive it" (icp.max_dist = 0,
// voxel.size = 0 with voxel = true).
struct AdaptiveParams {
  // --- correspondence distance (icp.max_dist = 0) ---
  double initial_max_dist = 1.0;   // m, before the first sample (KISS-ICP: initial_threshold) (0, 1e6]
  double min_max_dist = 0.0;       // m, lower bound; 0 = min_voxels x the voxel size (no voxel: the first scan's point spacing) [0, 1e6]
  double min_voxels = 1.0;         // lower bound in voxel edges when min_max_dist = 0 [0, 1000]
  double max_max_dist = 0.0;       // m, upper bound; 0 = none [0, 1e6]
  double sigma_factor = 3.0;       // distance = factor x sigma of the model deviation (KISS-ICP: 3) (0, 100]
  // A deviation smaller than this is not counted (KISS-ICP: min_motion_th = 0.1 m): a robot
  // standing still has a deviation of the noise only, which would shrink sigma below the odometry's.
  double min_motion = 0.0;         // m [0, 1e6]
  double range_quantile = 0.95;    // quantile of the point ranges that stands for "the scan's range" (0, 1]
  // With icp.shrink = 1 the distance shrinks from the adaptive value to the lower bound
  // in this many iterations, then stays (coarse to fine): 3σ catches the odometry's worst
  // error, the lower bound keeps the far field's sparse pairs. 0 = fixed at the adaptive value.
  int shrink_iterations = 10;      // [0, 100000]
  // --- voxel size (voxel.size = 0) ---
  bool voxel = true;               // derive the voxel size from the first scan; false = no reduction
  int voxel_points = 8000;         // the derived voxel keeps about this many points of the first scan [100, 1e8]
  // The sparse map's d_min when the voxel size is derived: at least this share of the
  // voxel edge (a finer map than the scans it is built from only costs time).
  double sparse_fraction = 0.5;    // [0, 10]
  void validate() const;
};

// δ of a model deviation at range r (KISS-ICP eq. 5-6): 2 r sin(θ/2) + ‖t‖, m.
double model_deviation_m(const Transform& deviation, double range);

// The q-quantile of the points' distances from the scan origin (m); 0 for no finite point.
// Deterministic (a sort of a copy); points are in the scan's own frame.
double range_quantile(std::span<const Point3f> points, double q);

// The voxel edge (m) at which `cloud` keeps about `target` voxels (bisection in log
// space, voxel_reduce's cells); 0 when the cloud has no more than `target` points.
double voxel_size_for_points(const PointCloud& cloud, int target);

// The median distance of a point to its nearest other point (m), over at most 1000
// evenly spaced finite points; 0 for fewer than 2. The scale of a cloud no voxel reduces:
// the mapper takes it for the distance floor where the first scan has no more than
// voxel_points points (a voxel edge of 0 would leave the floor at 0, and one exact
// registration, e.g. of a robot standing still, the distance at 1e-6 m: every later
// scan refused).
double median_point_spacing(std::span<const Point3f> points);

// The running estimate of the correspondence distance.
class AdaptiveThreshold {
 public:
  AdaptiveThreshold() = default;
  // `voxel` = the scale of the lower bound: the voxel size in use, or without one the
  // first scan's point spacing (0 = no floor).
  AdaptiveThreshold(const AdaptiveParams& params, double voxel);
  // One registered scan: ΔT = T_pred⁻¹ · T_reg, range = its range quantile (m).
  void add(const Transform& deviation, double range);
  int samples() const { return samples_; }
  double sigma() const;       // m, sqrt(mean δ²) (0 before the first sample)
  double max_dist() const;    // m, the correspondence distance for the next registration
  double lower_bound() const { return lower_; }

 private:
  AdaptiveParams params_;
  double lower_ = 0.0;
  double sum_sq_ = 0.0;
  int samples_ = 0;
};

}  // namespace rescuemap
