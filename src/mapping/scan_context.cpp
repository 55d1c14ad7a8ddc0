#include "rescuemap/mapping/scan_context.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "rescuemap/core/error.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"

namespace rescuemap {

// Named as the loop: section of a profile spells them (loop.scan_context_rings, ...).
void ScanContextParams::validate() const { config::check(scan_context_schema(), *this, "loop.scan_context_"); }

ScanContext make_scan_context(std::span<const Point3f> levelled, const ScanContextParams& p) {
  p.validate();
  ScanContext sc;
  sc.rings = p.num_rings;
  sc.sectors = p.num_sectors;
  sc.bins.assign(static_cast<std::size_t>(p.num_rings * p.num_sectors), 0.0f);
  const double two_pi = 2.0 * std::numbers::pi;
  for (const Point3f& q : levelled) {
    if (!q.allFinite()) continue;
    const double r = std::hypot(static_cast<double>(q.x()), static_cast<double>(q.y()));
    if (r >= p.max_radius || r <= 0.0) continue;
    double a = std::atan2(static_cast<double>(q.y()), static_cast<double>(q.x()));
    if (a < 0) a += two_pi;
    const int ring = std::min(p.num_rings - 1, static_cast<int>(r / p.max_radius * p.num_rings));
    const int sector = std::min(p.num_sectors - 1, static_cast<int>(a / two_pi * p.num_sectors));
    const float h = static_cast<float>(std::max(0.0, static_cast<double>(q.z()) + p.height_offset));
    float& b = sc.bins[static_cast<std::size_t>(ring * p.num_sectors + sector)];
    b = std::max(b, h);
  }
  sc.ring_key.assign(static_cast<std::size_t>(p.num_rings), 0.0f);
  for (int r = 0; r < p.num_rings; ++r) {
    int filled = 0;
    for (int s = 0; s < p.num_sectors; ++s) filled += sc.bins[static_cast<std::size_t>(r * p.num_sectors + s)] > 0.0f;
    sc.ring_key[static_cast<std::size_t>(r)] = static_cast<float>(filled) / static_cast<float>(p.num_sectors);
  }
  return sc;
}

double ring_key_distance(const ScanContext& a, const ScanContext& b) {
  if (a.ring_key.size() != b.ring_key.size())
    throw InvalidArgument("ring_key_distance: descriptors of different shapes");
  double s = 0.0;
  for (std::size_t k = 0; k < a.ring_key.size(); ++k) {
    const double d = a.ring_key[k] - b.ring_key[k];
    s += d * d;
  }
  return std::sqrt(s);
}

ScanContextMatch match_scan_context(const ScanContext& q, const ScanContext& c) {
  if (q.rings != c.rings || q.sectors != c.sectors)
    throw InvalidArgument("match_scan_context: descriptors of different shapes");
  const int R = q.rings, S = q.sectors;
  // Column norms once.
  auto norms = [&](const ScanContext& sc) {
    std::vector<double> n(static_cast<std::size_t>(S), 0.0);
    for (int s = 0; s < S; ++s) {
      double acc = 0.0;
      for (int r = 0; r < R; ++r) {
        const double v = sc.bins[static_cast<std::size_t>(r * S + s)];
        acc += v * v;
      }
      n[static_cast<std::size_t>(s)] = std::sqrt(acc);
    }
    return n;
  };
  const std::vector<double> nq = norms(q), nc = norms(c);
  ScanContextMatch best;
  for (int shift = 0; shift < S; ++shift) {
    double sum = 0.0;
    int cols = 0;
    for (int s = 0; s < S; ++s) {
      const int t = (s + shift) % S;
      const double a = nq[static_cast<std::size_t>(s)], b = nc[static_cast<std::size_t>(t)];
      if (a == 0.0 || b == 0.0) continue;
      double dot = 0.0;
      for (int r = 0; r < R; ++r)
        dot += static_cast<double>(q.bins[static_cast<std::size_t>(r * S + s)]) *
               static_cast<double>(c.bins[static_cast<std::size_t>(r * S + t)]);
      sum += 1.0 - dot / (a * b);
      ++cols;
    }
    // Too little overlap (under a quarter of the columns) does not count as a match.
    if (cols < std::max(1, S / 4)) continue;
    const double d = sum / cols;
    if (d < best.distance) {
      best.distance = d;
      best.shift = shift;
    }
  }
  // Column s of the query shows what column s + shift of the candidate shows: a direction at
  // angle a in the query frame is at a + shift·width in the candidate frame.
  best.yaw = 2.0 * std::numbers::pi * best.shift / S;
  if (best.yaw > std::numbers::pi) best.yaw -= 2.0 * std::numbers::pi;
  return best;
}

}  // namespace rescuemap
