#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include "rescuemap/core/error.hpp"
#include "rescuemap/terrain/dynamic_points.hpp"

using namespace rescuemap;

namespace {

// An axis-aligned box [lo, hi].
struct Box {
  Eigen::Vector3d lo, hi;
};

// The first hit of the ray o + t·u (t > 0) with the box (slab method), if any.
std::optional<double> hit_box(const Box& b, const Eigen::Vector3d& o, const Eigen::Vector3d& u) {
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (std::abs(u[k]) < 1e-12) {
      if (o[k] < b.lo[k] || o[k] > b.hi[k]) return std::nullopt;
      continue;
    }
    double a = (b.lo[k] - o[k]) / u[k], c = (b.hi[k] - o[k]) / u[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  if (t0 > t1 || t0 <= 1e-9) return std::nullopt;
  return t0;
}

// A scene of a floor (z = 0), a wall across x = 6 m and optional boxes, scanned
// from `o` by a fan of beams (azimuth −70°…70°, elevation −35°…15°, 0.5° steps) to
// 10 m, with 5 mm range noise (fixed seed). `from_box[i]` says which points hit a
// box (index + 1) or the static scene (0).
struct Scan {
  std::vector<Point3f> points;
  std::vector<int> from_box;
  Eigen::Vector3d origin;
};

Scan scan_scene(const Eigen::Vector3d& o, const std::vector<Box>& boxes, unsigned seed) {
  Scan s;
  s.origin = o;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.005);
  for (double az = -70.0; az <= 70.0; az += 0.5)
    for (double el = -35.0; el <= 15.0; el += 0.5) {
      const double a = az * std::acos(-1.0) / 180.0, e = el * std::acos(-1.0) / 180.0;
      const Eigen::Vector3d u(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      double best = 10.0;
      int what = -1;
      if (u.z() < 0.0 && -o.z() / u.z() < best) {
        best = -o.z() / u.z();
        what = 0;
      }
      if (u.x() > 0.0 && (6.0 - o.x()) / u.x() < best) {
        best = (6.0 - o.x()) / u.x();
        what = 0;
      }
      for (std::size_t b = 0; b < boxes.size(); ++b)
        if (const auto t = hit_box(boxes[b], o, u); t && *t < best) {
          best = *t;
          what = static_cast<int>(b) + 1;
        }
      if (what < 0) continue;  // nothing within 10 m
      s.points.push_back((o + (best + noise(rng)) * u).cast<float>());
      s.from_box.push_back(what);
    }
  return s;
}

std::vector<ScanBeams> beams_of(const std::vector<Scan>& scans) {
  std::vector<ScanBeams> b;
  for (const Scan& s : scans) b.push_back({s.points, s.origin});
  return b;
}

// A person-sized box at (3, 0): 0.4 × 0.4 × 1.7 m.
const Box kPerson{{2.8, -0.2, 0.0}, {3.2, 0.2, 1.7}};
// Five stops along y, the sensor 0.5 m above the floor.
std::vector<Eigen::Vector3d> stops() {
  return {{0.0, -2.0, 0.5}, {0.0, -1.0, 0.5}, {0.0, 0.0, 0.5}, {0.0, 1.0, 0.5}, {0.0, 2.0, 0.5}};
}

}  // namespace

TEST(DynamicPoints, APersonInOneScanIsRemovedAndTheStaticSceneIsKept) {
  std::vector<Scan> scans;
  const std::vector<Eigen::Vector3d> o = stops();
  for (std::size_t k = 0; k < o.size(); ++k)
    scans.push_back(scan_scene(o[k], k == 0 ? std::vector<Box>{kPerson} : std::vector<Box>{}, 7 + k));
  DynamicPointsParams p;
  p.threads = 2;
  const DynamicPointsResult r = find_dynamic_points(beams_of(scans), p);
  std::size_t person = 0, person_removed = 0, fixed = 0, fixed_removed = 0;
  for (std::size_t s = 0; s < scans.size(); ++s)
    for (std::size_t i = 0; i < scans[s].points.size(); ++i) {
      const bool removed = r.dynamic[s][i] != 0;
      if (scans[s].from_box[i] == 1) {
        ++person;
        person_removed += removed;
      } else {
        ++fixed;
        fixed_removed += removed;
      }
    }
  ASSERT_GT(person, 200u);
  // The later scans' beams pass where the person stood and end on the wall behind.
  EXPECT_GT(static_cast<double>(person_removed), 0.8 * static_cast<double>(person));
  // The floor (seen at grazing angles) and the wall are never crossed steeply.
  EXPECT_LT(static_cast<double>(fixed_removed), 1e-3 * static_cast<double>(fixed)) << fixed_removed << " of " << fixed;
  EXPECT_EQ(r.removed, person_removed + fixed_removed);
  EXPECT_EQ(r.points, person + fixed);
  std::size_t per_scan = 0;
  for (std::size_t n : r.removed_per_scan) per_scan += n;
  EXPECT_EQ(per_scan, r.removed);
}

TEST(DynamicPoints, ABoxInEveryScanIsStatic) {
  std::vector<Scan> scans;
  const std::vector<Eigen::Vector3d> o = stops();
  for (std::size_t k = 0; k < o.size(); ++k) scans.push_back(scan_scene(o[k], {kPerson}, 20 + k));
  DynamicPointsParams p;
  const DynamicPointsResult r = find_dynamic_points(beams_of(scans), p);
  EXPECT_LT(static_cast<double>(r.removed), 1e-3 * static_cast<double>(r.points)) << r.removed << " of " << r.points;
}

TEST(DynamicPoints, MinScansCountsDistinctOtherScans) {
  // The person is in scans 0 and 1: each is crossed by the beams of scans 2-4 only
  // (a scan's own beams and the other person scan do not pass through it).
  std::vector<Scan> scans;
  const std::vector<Eigen::Vector3d> o = stops();
  for (std::size_t k = 0; k < o.size(); ++k)
    scans.push_back(scan_scene(o[k], k < 2 ? std::vector<Box>{kPerson} : std::vector<Box>{}, 40 + k));
  auto removed_person = [&](int min_scans) {
    DynamicPointsParams p;
    p.min_scans = min_scans;
    const DynamicPointsResult r = find_dynamic_points(beams_of(scans), p);
    std::size_t n = 0;
    for (std::size_t s = 0; s < 2; ++s)
      for (std::size_t i = 0; i < scans[s].points.size(); ++i) n += scans[s].from_box[i] == 1 && r.dynamic[s][i];
    return n;
  };
  std::size_t person = 0;
  for (std::size_t s = 0; s < 2; ++s) person += std::count(scans[s].from_box.begin(), scans[s].from_box.end(), 1);
  const std::size_t at2 = removed_person(2), at4 = removed_person(4);
  EXPECT_GT(static_cast<double>(at2), 0.6 * static_cast<double>(person)) << at2 << " of " << person;
  // Only three scans saw the place empty; what four cross are points on the box's
  // edges, where the beams beside it pass within a disc (a few per cent).
  EXPECT_LT(static_cast<double>(at4), 0.05 * static_cast<double>(person)) << at4 << " of " << person;
}

TEST(DynamicPoints, ResultDoesNotDependOnThreads) {
  std::vector<Scan> scans;
  const std::vector<Eigen::Vector3d> o = stops();
  for (std::size_t k = 0; k < o.size(); ++k)
    scans.push_back(scan_scene(o[k], k == 2 ? std::vector<Box>{kPerson} : std::vector<Box>{}, 60 + k));
  DynamicPointsParams one, two;
  two.threads = 2;
  const DynamicPointsResult a = find_dynamic_points(beams_of(scans), one);
  const DynamicPointsResult b = find_dynamic_points(beams_of(scans), two);
  EXPECT_EQ(a.dynamic, b.dynamic);
  EXPECT_EQ(a.crossings, b.crossings);
  EXPECT_GT(a.removed, 0u);
}

TEST(DynamicPoints, FewerThanTwoScansAndNonFinitePointsAreNeverDynamic) {
  const Scan one = scan_scene({0.0, 0.0, 0.5}, {kPerson}, 1);
  const std::vector<ScanBeams> single{{one.points, one.origin}};
  const DynamicPointsResult r = find_dynamic_points(single, {});
  EXPECT_EQ(r.removed, 0u);
  ASSERT_EQ(r.dynamic.size(), 1u);
  EXPECT_EQ(r.dynamic[0].size(), one.points.size());
  EXPECT_EQ(find_dynamic_points(std::vector<ScanBeams>{}, {}).points, 0u);

  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Point3f> bad{{nan, 0.f, 0.f}, {1.f, std::numeric_limits<float>::infinity(), 0.f}};
  const std::vector<ScanBeams> two{{bad, Eigen::Vector3d::Zero()}, {one.points, one.origin}};
  const DynamicPointsResult q = find_dynamic_points(two, {});
  EXPECT_EQ(q.dynamic[0], (std::vector<std::uint8_t>{0, 0}));

  // A scan with a non-finite origin casts no beam: the person it would see through stays.
  const Scan later = scan_scene({0.0, 1.0, 0.5}, {}, 2);
  const std::vector<ScanBeams> nan_origin{{one.points, one.origin},
                                          {later.points, Eigen::Vector3d(std::nan(""), 0.0, 0.5)}};
  const DynamicPointsResult n = find_dynamic_points(nan_origin, {});
  EXPECT_EQ(n.removed, 0u);
  EXPECT_EQ(n.beams_traced, one.points.size());
}

TEST(DynamicPoints, FarReturnsCostNoMoreThanTheBeamLimit) {
  // Returns 1e5 m away (a hostile or broken scan): each beam is walked 40 m only, so
  // this takes as long as near ones; a person in front of them is still crossed.
  std::vector<Scan> scans;
  const std::vector<Eigen::Vector3d> o = stops();
  for (std::size_t k = 0; k < o.size(); ++k) {
    scans.push_back(scan_scene(o[k], k == 0 ? std::vector<Box>{kPerson} : std::vector<Box>{}, 80 + k));
    if (k > 0)
      for (Point3f& p : scans.back().points)
        if (p.z() > 0.3f) p = (o[k] + 1e5 * (p.cast<double>() - o[k]).normalized()).cast<float>();
  }
  const auto t0 = std::chrono::steady_clock::now();
  const DynamicPointsResult r = find_dynamic_points(beams_of(scans), {});
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(s, 20.0);  // walked to 1e5 m at 0.1 m voxels it would be hours
  std::size_t person = 0, removed = 0;
  for (std::size_t i = 0; i < scans[0].points.size(); ++i)
    if (scans[0].from_box[i] == 1) {
      ++person;
      removed += r.dynamic[0][i];
    }
  EXPECT_GT(static_cast<double>(removed), 0.5 * static_cast<double>(person));
}

TEST(DynamicPoints, ParamsOutOfRangeAreRefusedByName) {
  DynamicPointsParams p;
  p.min_scans = 0;
  try {
    p.validate();
    FAIL() << "accepted min_scans 0";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("dynamic.min_scans"), std::string::npos) << e.what();
  }
  p = {};
  p.min_incidence_deg = 0.0;
  EXPECT_THROW(p.validate(), InvalidArgument);
  p = {};
  p.voxel_size = 0.0;
  EXPECT_THROW(p.validate(), InvalidArgument);
  p = {};
  p.threads = 0;
  EXPECT_THROW(find_dynamic_points(std::vector<ScanBeams>{}, p), InvalidArgument);
}
