#pragma once
// A place descriptor per scan, for loop candidates that position alone misses
// (drift larger than the search radius): Scan Context (Kim & Kim 2018, "Scan
// Context: Egocentric spatial descriptor for place recognition within 3D point
// cloud map", IROS).
//
// The scan, levelled by its roll and pitch (so only yaw is unknown between two
// visits), is divided into num_rings × num_sectors polar bins out to max_radius
// around the scanner; each bin holds the largest height of its points above
// `height_offset` below the scanner (0 when empty). Two descriptors are compared
// column-wise: the distance is the mean cosine distance over the sector columns
// that are non-empty in both (eq. 5 of the paper), minimised over all circular
// column shifts; the best shift is the yaw between the scans (sector width per
// shift). The ring key (the share of non-empty bins per ring, rotation invariant)
// preselects candidates cheaply.

#include <span>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap {

struct ScanContextParams {
  int num_rings = 20;          // [2, 200]
  int num_sectors = 60;        // 6° each by default [4, 720]
  double max_radius = 40.0;    // m (0, 1e4]
  double height_offset = 2.0;  // m: heights are counted from this far below the scanner [0, 100]
  void validate() const;
};

struct ScanContext {
  int rings = 0, sectors = 0;
  std::vector<float> bins;      // rings × sectors, row = ring
  std::vector<float> ring_key;  // per ring: share of non-empty sectors
  bool empty() const { return bins.empty(); }
};

// `levelled` = the scan's points rotated by its roll and pitch (scan frame, yaw kept).
ScanContext make_scan_context(std::span<const Point3f> levelled, const ScanContextParams& params);

struct ScanContextMatch {
  double distance = 1.0;   // [0, 1]; 1 when nothing overlaps
  int shift = 0;           // sectors: column c of `query` matches column c + shift of `candidate`
  double yaw = 0.0;        // rad, rotation about z that takes the query scan's frame to the candidate's
};

ScanContextMatch match_scan_context(const ScanContext& query, const ScanContext& candidate);

// L2 distance of the ring keys.
double ring_key_distance(const ScanContext& a, const ScanContext& b);

}  // namespace rescuemap
