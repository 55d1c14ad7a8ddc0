// The mapper on a synthetic scene with known poses (oracle), its rejection
// rules, determinism, the scan graph it builds, and pairwise-iterated.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <utility>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"

namespace rescuemap {
namespace {

// A room 12 x 9 x 3 m with pillars and a ramp: enough structure to pin all six DOF.
std::vector<Point3f> make_scene(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Point3f> s;
  auto plane = [&](Point3f o, Point3f a, Point3f b, int n) {
    for (int i = 0; i < n; ++i) s.push_back(o + a * u(rng) + b * u(rng));
  };
  const Point3f X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
  plane(Point3f(0, 0, 0), 12 * X, 9 * Y, 40000);   // floor
  plane(Point3f(0, 0, 3), 12 * X, 9 * Y, 20000);   // ceiling
  plane(Point3f(0, 0, 0), 12 * X, 3 * Z, 12000);   // walls
  plane(Point3f(0, 9, 0), 12 * X, 3 * Z, 12000);
  plane(Point3f(0, 0, 0), 9 * Y, 3 * Z, 9000);
  plane(Point3f(12, 0, 0), 9 * Y, 3 * Z, 9000);
  for (int p = 0; p < 5; ++p) {  // pillars 0.4 x 0.4 m
    const Point3f c(2.0f + 2.0f * p, 2.5f + 1.3f * (p % 3), 0);
    plane(c, 0.4f * X, 3 * Z, 1200);
    plane(c + 0.4f * Y, 0.4f * X, 3 * Z, 1200);
    plane(c, 0.4f * Y, 3 * Z, 1200);
    plane(c + 0.4f * X, 0.4f * Y, 3 * Z, 1200);
  }
  plane(Point3f(5, 6, 0), 3 * X, Point3f(0, 1.5f, 0.6f), 5000);  // a ramp
  return s;
}

struct Sequence {
  std::vector<Transform> truth;
  std::vector<ScanInput> scans;
};

// Scans taken along a path through the room; each sees the scene within 6 m,
// in its own frame, with 5 mm noise. Odometry = truth with drifting errors.
Sequence make_sequence(int n, unsigned seed, double odom_noise_m = 0.05, double odom_noise_deg = 2.0) {
  const std::vector<Point3f> scene = make_scene(seed);
  std::mt19937 rng(seed + 1);
  std::normal_distribution<float> noise(0.0f, 0.005f);
  std::normal_distribution<double> on(0.0, 1.0);
  Sequence seq;
  Transform drift = Transform::Identity();
  for (int i = 0; i < n; ++i) {
    const double a = 0.25 * i;
    const Transform T = make_transform(rotation_from_rpy(0.01 * std::sin(a), 0.01 * std::cos(a), 0.15 * i),
                                       Eigen::Vector3d(3.0 + 0.6 * i, 3.5 + 0.3 * std::sin(a), 0.3));
    seq.truth.push_back(T);
    if (i > 0)
      drift = drift * make_transform(rotation_from_rpy(0, 0, odom_noise_deg * M_PI / 180.0 * on(rng)),
                                     Eigen::Vector3d(on(rng), on(rng), 0) * odom_noise_m);
    ScanInput in;
    in.T_odom_scan = i == 0 ? T : T * drift;
    in.stamp = i;
    const Transform inv = T.inverse();
    for (std::size_t k = 0; k < scene.size(); k += 2) {
      const Eigen::Vector3d p = inv * scene[k].cast<double>();
      if (p.norm() < 6.0 && (k / 2 + static_cast<std::size_t>(i)) % 3 != 0)
        in.cloud.points.push_back(p.cast<float>() + Point3f(noise(rng), noise(rng), noise(rng)));
    }
    seq.scans.push_back(std::move(in));
  }
  return seq;
}

MapperParams fast_params(Strategy s) {
  MapperParams p;
  p.strategy = s;
  p.voxel.size = 0.08;
  p.sparse_map.min_dist = 0.04;
  p.icp.max_dist = 0.5;
  p.icp.shrink = 0.85;
  p.icp.min_dist = 0.05;
  p.icp.max_iterations = 60;
  p.icp.epsilon = 1e-10;
  // The strategies alone: the global relaxation and online loop closing are tested on their own.
  p.relax.enabled = false;
  p.loop.enabled = false;
  return p;
}

// Pose error of scan i relative to scan 0 (the map frame is anchored at scan 0's odometry = truth).
void pose_error(const Transform& est, const Transform& truth, double& t_m, double& r_deg) {
  const Transform d = truth.inverse() * est;
  t_m = translation_norm(d);
  r_deg = rotation_angle(d) * 180.0 / M_PI;
}

TEST(Mapper, MetascanRecoversTheTruePosesOfASyntheticRoom) {
  Sequence seq = make_sequence(8, 11);
  Mapper m(fast_params(Strategy::kMetascan));
  for (auto& s : seq.scans) m.add_scan(s);
  m.finish();
  ASSERT_EQ(m.num_scans(), 8u);
  double worst_t = 0, worst_r = 0, odo_t = 0;
  for (int i = 0; i < 8; ++i) {
    const ScanReport& r = m.reports()[static_cast<std::size_t>(i)];
    EXPECT_TRUE(r.accepted) << i << ": " << r.reason;
    double t, rd, ot, ord;
    pose_error(m.pose(i), seq.truth[static_cast<std::size_t>(i)], t, rd);
    pose_error(seq.scans[static_cast<std::size_t>(i)].T_odom_scan, seq.truth[static_cast<std::size_t>(i)], ot, ord);
    worst_t = std::max(worst_t, t);
    worst_r = std::max(worst_r, rd);
    odo_t = std::max(odo_t, ot);
    if (i > 0) {
      EXPECT_GT(r.iterations, 0);
      EXPECT_GT(r.inlier_ratio, 0.5);
    }
  }
  EXPECT_GT(odo_t, 0.08);    // the odometry really was off
  EXPECT_LT(worst_t, 0.02);  // and registration removed it
  EXPECT_LT(worst_r, 0.3);
  EXPECT_GT(m.map_points().size(), 1000u);
}

// Point-to-plane and GICP need normals / covariances of the target: the
// mapper prepares them (target_features) for the metascan and for the
// pairwise target alike, so every minimiser works in every strategy.
TEST(Mapper, PlaneAndGicpMinimizersWorkInMetascanAndPairwise) {
  // Each minimiser once in each kind of target (the metascan and a single scan),
  // so the test stays a few seconds under ASan.
  // GICP in the metascan: the map keeps each merged point's covariance from its scan;
  // VGICP: the map keeps the cubes of those points and covariances.
  for (const auto& [k, s] : {std::pair{MinimizerKind::kPointToPlane, Strategy::kMetascan},
                             std::pair{MinimizerKind::kGicp, Strategy::kPairwise},
                             std::pair{MinimizerKind::kGicp, Strategy::kMetascan},
                             std::pair{MinimizerKind::kVgicp, Strategy::kMetascan}}) {
    {
      Sequence seq = make_sequence(3, 14);
      MapperParams p = fast_params(s);
      p.icp.minimizer = k;
      ASSERT_NO_THROW(p.validate());
      Mapper m(p);
      for (auto& in : seq.scans) m.add_scan(in);
      m.finish();
      for (int i = 1; i < 3; ++i) {
        double t, r;
        pose_error(m.pose(i), seq.truth[static_cast<std::size_t>(i)], t, r);
        EXPECT_TRUE(m.reports()[static_cast<std::size_t>(i)].accepted) << minimizer_name(k) << " " << strategy_name(s);
        EXPECT_LT(t, 0.03) << minimizer_name(k) << " " << strategy_name(s) << " scan " << i;
        EXPECT_LT(r, 0.5) << minimizer_name(k) << " " << strategy_name(s) << " scan " << i;
      }
    }
  }
}

TEST(Mapper, OdometryStrategyChainsTheOdometry) {
  Sequence seq = make_sequence(4, 12);
  Mapper m(fast_params(Strategy::kOdometry));
  for (auto& s : seq.scans) m.add_scan(s);
  for (int i = 0; i < 4; ++i) {
    const Transform expect = seq.scans[static_cast<std::size_t>(i)].T_odom_scan;
    EXPECT_LT((m.pose(i).matrix() - expect.matrix()).norm(), 1e-9);
    EXPECT_EQ(m.reports()[static_cast<std::size_t>(i)].iterations, 0);
  }
}

TEST(Mapper, PairwiseAndIteratedRegisterTheChain) {
  for (Strategy s : {Strategy::kPairwise, Strategy::kPairwiseIterated}) {
    Sequence seq = make_sequence(5, 13);
    Mapper m(fast_params(s));
    for (auto& in : seq.scans) m.add_scan(in);
    const std::uint64_t before = m.pose_version();
    m.finish();
    for (int i = 0; i < 5; ++i) {
      double t, r;
      pose_error(m.pose(i), seq.truth[static_cast<std::size_t>(i)], t, r);
      EXPECT_LT(t, 0.03) << strategy_name(s) << " scan " << i;
      EXPECT_LT(r, 0.5) << strategy_name(s) << " scan " << i;
    }
    if (s == Strategy::kPairwiseIterated) {
      EXPECT_GE(m.passes(), 1);
      // Refining changes earlier poses at least in the last bits: the version
      // says so (it only grows, so >= would hold whatever finish() did).
      EXPECT_GT(m.pose_version(), before);
    } else {
      EXPECT_EQ(m.pose_version(), before);
      EXPECT_EQ(m.passes(), 0);
    }
    // The graph: one odometry edge and one pairwise edge per later scan.
    EXPECT_EQ(m.graph().num_nodes(), 5u);
    EXPECT_EQ(m.graph().num_edges(), 8u);
  }
}

TEST(Mapper, OdometryJumpIsRejectedKeepsOdometryPoseAndTheRunGoesOn) {
  Sequence seq = make_sequence(5, 14);
  // Scan 3's odometry glitches 3 m sideways (scan 4's is fine again).
  const Transform jump = make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 3.0, 0));
  seq.scans[3].T_odom_scan = jump * seq.scans[3].T_odom_scan;
  MapperParams p = fast_params(Strategy::kMetascan);
  p.rejection.max_jump_translation = 2.0;
  Mapper m(p);
  for (int i = 0; i < 3; ++i) m.add_scan(seq.scans[static_cast<std::size_t>(i)]);
  const std::size_t map_before = m.map_points().size();
  const ScanReport r3 = m.add_scan(seq.scans[3]);
  EXPECT_FALSE(r3.accepted);
  EXPECT_NE(r3.reason.find("odometry jump"), std::string::npos) << r3.reason;
  EXPECT_EQ(m.map_points().size(), map_before);  // not merged
  const Transform guess = m.pose(2) * seq.scans[2].T_odom_scan.inverse() * seq.scans[3].T_odom_scan;
  EXPECT_LT((m.pose(3).matrix() - guess.matrix()).norm(), 1e-9);  // kept its odometry-based pose
  // The step 3 -> 4 jumps back, but 2 -> 4 is plausible: scan 4 is registered from scan 2.
  const ScanReport r4 = m.add_scan(seq.scans[4]);
  EXPECT_TRUE(r4.accepted) << r4.reason;
  EXPECT_GT(r4.iterations, 0);
  double t, r;
  pose_error(m.pose(4), seq.truth[4], t, r);
  EXPECT_LT(t, 0.02);
  // The rotation bound alone also rejects.
  p.rejection.max_jump_translation = 100.0;
  p.rejection.max_jump_rotation_deg = 5.0;
  Sequence turn = make_sequence(3, 14);
  turn.scans[2].T_odom_scan = turn.scans[2].T_odom_scan *
                              make_transform(rotation_from_rpy(0, 0, 20.0 * M_PI / 180.0), Eigen::Vector3d::Zero());
  Mapper m2(p);
  for (auto& s : turn.scans) m2.add_scan(s);
  // The 20° glitch alone no longer rejects: the scan registers from the yaw
  // hypotheses (-20° undoes the glitch) and lands on the truth.
  EXPECT_TRUE(m2.reports()[2].accepted) << m2.reports()[2].reason;
  EXPECT_NE(m2.reports()[2].start.find("after an odometry jump"), std::string::npos);
  pose_error(m2.pose(2), turn.truth[2], t, r);
  EXPECT_LT(t, 0.02);
  EXPECT_LT(r, 0.3);
  // A rotation jump whose scan does not register either is rejected, naming the bound.
  for (auto& q : turn.scans[2].cloud.points) q += Point3f(40, 0, 0);
  Mapper m3(p);
  for (auto& s : turn.scans) m3.add_scan(s);
  EXPECT_FALSE(m3.reports()[2].accepted);
  EXPECT_NE(m3.reports()[2].reason.find("deg"), std::string::npos) << m3.reports()[2].reason;
  EXPECT_NE(m3.reports()[2].reason.find("no registration passed"), std::string::npos) << m3.reports()[2].reason;
}

TEST(Mapper, LowCorrespondenceShareIsRejected) {
  Sequence seq = make_sequence(3, 15);
  // Scan 2 sees something else entirely: points 40 m away from everything mapped.
  for (auto& p : seq.scans[2].cloud.points) p += Point3f(40, 0, 0);
  MapperParams p = fast_params(Strategy::kMetascan);
  Mapper m(p);
  for (auto& s : seq.scans) m.add_scan(s);
  const ScanReport& r = m.reports()[2];
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("correspondence share"), std::string::npos) << r.reason;
  EXPECT_LT(r.inlier_ratio, 0.30);
  // With the threshold at 0 the same scan is accepted (the rule is configurable).
  p.rejection.min_inlier_ratio = 0.0;
  Mapper m2(p);
  for (auto& s : seq.scans) m2.add_scan(s);
  EXPECT_TRUE(m2.reports()[2].accepted || m2.reports()[2].reason.find("registration failed") != std::string::npos)
      << m2.reports()[2].reason;
}

// The bridge over a shortfall (RejectionParams::bridge). Scans 3 and 4 also see a corner
// (a floor and two walls) far outside the room, which no earlier scan saw: scan 3 mostly
// the corner, so its share against the map ends between the bridge's floor and the bound
// (rejected, at its right pose), scan 4 more so, below the bridge's floor. Scan 4 fits
// scan 3, the corner included: with the bridge it is placed by that pair, on the truth,
// and the map holds the corner; without it, scan 4 is lost as well.
TEST(Mapper, TheBridgePlacesAScanAfterAShortfallByItsPredecessor) {
  Sequence seq = make_sequence(6, 15);
  // The corner on a 10 cm grid (world frame), 5 mm noise, in a seeded random order.
  std::vector<Point3f> corner;
  for (int a = 0; a < 150; ++a)
    for (int b = 0; b < 150; ++b) corner.emplace_back(0.1f * a, 20.0f + 0.1f * b, 0.0f);
  for (int a = 0; a < 150; ++a)
    for (int b = 1; b < 30; ++b) {
      corner.emplace_back(0.1f * a, 35.0f, 0.1f * b);
      corner.emplace_back(0.0f, 20.0f + 0.1f * a, 0.1f * b);
    }
  std::mt19937 rng(7);
  std::shuffle(corner.begin(), corner.end(), rng);
  std::normal_distribution<float> noise(0.0f, 0.005f);
  MapperParams p = fast_params(Strategy::kMetascan);
  // Scans 3 and 4 keep every 10th room point; how many reduced points that leaves sets
  // how much of the corner each gets (its share against the map: room / (room + corner)).
  for (int k : {3, 4}) {
    auto& pts = seq.scans[static_cast<std::size_t>(k)].cloud.points;
    std::vector<Point3f> kept;
    for (std::size_t q = 0; q < pts.size(); q += 10) kept.push_back(pts[q]);
    pts = std::move(kept);
  }
  const std::size_t room[2] = {voxel_reduce(seq.scans[3].cloud, p.voxel).size(),
                               voxel_reduce(seq.scans[4].cloud, p.voxel).size()};
  const double share[2] = {0.22, 0.10};  // 0.15 (bridge floor) < scan 3 < 0.3 (bound); scan 4 below both
  for (int k : {3, 4}) {
    const std::size_t want =
        std::min(corner.size(), static_cast<std::size_t>(static_cast<double>(room[k - 3]) * (1.0 / share[k - 3] - 1.0)));
    const Transform inv = seq.truth[static_cast<std::size_t>(k)].inverse();
    for (std::size_t q = 0; q < want; ++q)
      seq.scans[static_cast<std::size_t>(k)].cloud.points.push_back(
          (inv * corner[q].cast<double>()).cast<float>() + Point3f(noise(rng), noise(rng), noise(rng)));
  }
  auto run = [&](bool bridge) {
    MapperParams q = p;
    q.rejection.bridge = bridge;
    auto m = std::make_unique<Mapper>(q);
    for (auto& s : seq.scans) m->add_scan(s);
    return m;
  };
  const auto with = run(true), without = run(false);
  // The setting: scan 3 falls short of the bound but not of the bridge's floor, scan 4 of both.
  for (const Mapper* m : {with.get(), without.get()}) {
    const ScanReport& r3 = m->reports()[3];
    EXPECT_FALSE(r3.accepted);
    EXPECT_GT(r3.inlier_ratio, p.rejection.bridge_min_inlier_ratio);
    EXPECT_LT(r3.inlier_ratio, p.rejection.min_inlier_ratio);
    EXPECT_TRUE(m->reports()[5].accepted) << m->reports()[5].reason;
  }
  const ScanReport& lost = without->reports()[4];
  EXPECT_FALSE(lost.accepted);
  EXPECT_LT(lost.inlier_ratio, p.rejection.bridge_min_inlier_ratio);
  const ScanReport& r4 = with->reports()[4];
  std::printf("  shares: scan 3 %.3f, scan 4 %.3f against the map, %.3f against scan 3 (%s)\n",
              with->reports()[3].inlier_ratio, lost.inlier_ratio, r4.inlier_ratio, r4.start.c_str());
  ASSERT_TRUE(r4.accepted) << r4.reason;
  EXPECT_EQ(r4.start.rfind("the bridge: registered against scan 3", 0), 0u) << r4.start;
  EXPECT_GE(r4.inlier_ratio, p.rejection.min_inlier_ratio);  // the pair's share
  double t, r;
  pose_error(with->pose(4), seq.truth[4], t, r);
  EXPECT_LT(t, 0.02);
  EXPECT_LT(r, 0.3);
  // Scan 3's node sits at its best registration now (the pair's edge starts there), on the truth too,
  // and the pose version says an earlier pose moved.
  pose_error(with->pose(3), seq.truth[3], t, r);
  EXPECT_LT(t, 0.02);
  EXPECT_GT(with->pose_version(), without->pose_version());
  // The map holds the corner (scan 4's points), the one without the bridge does not.
  auto corner_points = [](const Mapper& m) {
    int n = 0;
    for (const Point3f& q : m.map_points()) n += q.y() > 19.0f;
    return n;
  };
  EXPECT_GT(corner_points(*with), 1000);
  EXPECT_EQ(corner_points(*without), 0);
  // A floor above scan 3's share: no bridge, scan 4 is lost.
  MapperParams high = p;
  high.rejection.bridge_min_inlier_ratio = 0.28;
  Mapper m3(high);
  for (int k = 0; k < 5; ++k) m3.add_scan(seq.scans[static_cast<std::size_t>(k)]);
  EXPECT_FALSE(m3.reports()[4].accepted);
}

TEST(Mapper, PosesAreBitIdenticalAcrossRunsAndThreadCounts) {
  Sequence seq = make_sequence(5, 16);
  std::vector<std::vector<Transform>> runs;
  for (int threads : {1, 1, 2}) {
    MapperParams p = fast_params(Strategy::kMetascan);
    p.threads = threads;
    Mapper m(p);
    for (auto& s : seq.scans) m.add_scan(s);
    m.finish();
    runs.emplace_back();
    for (int i = 0; i < 5; ++i) runs.back().push_back(m.pose(i));
  }
  for (std::size_t r = 1; r < runs.size(); ++r)
    for (int i = 0; i < 5; ++i)
      EXPECT_TRUE(runs[0][static_cast<std::size_t>(i)].matrix() == runs[r][static_cast<std::size_t>(i)].matrix())
          << "run " << r << " scan " << i;
}

// The metascan crop (MapperParams::metascan_crop): late scans register against the map
// points within reach only, and the poses are those of the whole-map registrations (the
// same final correspondences; a different tree can break exact distance ties otherwise).
// With no margin, every registration that moves the scan's farthest point outwards
// cannot be vouched for and runs again against the whole map.
TEST(Mapper, MetascanCropRegistersAgainstTheMapWithinReach) {
  Sequence seq = make_sequence(14, 21);
  auto run = [&](bool crop, double margin) {
    MapperParams p = fast_params(Strategy::kMetascan);
    p.metascan_crop = crop;
    p.metascan_crop_margin = margin;
    auto m = std::make_unique<Mapper>(p);
    for (auto& s : seq.scans) m->add_scan(s);
    return m;
  };
  const auto whole = run(false, 2.0), cropped = run(true, 2.0), tight = run(true, 0.0);
  int smaller = 0, fallbacks = 0, tight_fallbacks = 0;
  for (int i = 1; i < 14; ++i) {
    const auto& w = whole->reports()[static_cast<std::size_t>(i)];
    const auto& c = cropped->reports()[static_cast<std::size_t>(i)];
    ASSERT_TRUE(w.accepted && c.accepted) << "scan " << i;
    EXPECT_LE(c.target_points, w.target_points) << "scan " << i;
    smaller += c.target_points < w.target_points;
    fallbacks += c.crop_fallbacks;
    tight_fallbacks += tight->reports()[static_cast<std::size_t>(i)].crop_fallbacks;
    EXPECT_EQ(w.crop_fallbacks, 0);
    for (const Mapper* m : {cropped.get(), tight.get()}) {
      const Transform d = whole->pose(i).inverse() * m->pose(i);
      EXPECT_LT(d.translation().norm(), 1e-4) << "scan " << i;
      EXPECT_LT(Eigen::AngleAxisd(d.linear()).angle(), 1e-5) << "scan " << i;
    }
  }
  EXPECT_GE(smaller, 4) << "the crop never left out map points: the test's sequence does not reach beyond a scan";
  EXPECT_EQ(fallbacks, 0) << "with the default margin no registration here moves a point by 1 m";
  EXPECT_GT(tight_fallbacks, 0);
}

TEST(Mapper, GraphChainsMatchThePoses) {
  Sequence seq = make_sequence(4, 17);
  Mapper m(fast_params(Strategy::kMetascan));
  for (auto& s : seq.scans) m.add_scan(s);
  const ScanGraph& g = m.graph();
  const auto path = g.shortest_path(0, 3, {EdgeType::kMetascanIcp});
  ASSERT_TRUE(path);
  const Transform expect = m.pose(0).inverse() * m.pose(3);
  EXPECT_LT((path->T_from_to.matrix() - expect.matrix()).norm(), 1e-9);
  EXPECT_EQ(g.node(2).cloud.size(), seq.scans[2].cloud.size());
}

TEST(Mapper, BadParametersAreRefusedWithTheirRange) {
  MapperParams p;
  p.threads = 0;
  EXPECT_THROW(Mapper{p}, InvalidArgument);
  p = MapperParams{};
  p.icp.max_iterations = 0;
  try {
    Mapper m(p);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("icp."), std::string::npos) << e.what();
  }
  EXPECT_THROW(strategy_from_name("loopy"), InvalidArgument);
  EXPECT_EQ(strategy_from_name("pairwise-iterated"), Strategy::kPairwiseIterated);
}

}  // namespace
}  // namespace rescuemap

namespace rescuemap {
namespace {

// Global relaxation in finish(): loop edges are found among scans far apart in the
// sequence, the graph error drops, the first scan stays where it was, and the
// poses stay (at least) as accurate as the sequential pass left them.
TEST(Mapper, RelaxationWithLoopClosingKeepsTheFirstScanAndImprovesTheGraph) {
  Sequence seq = make_sequence(6, 21, 0.08, 3.0);
  MapperParams p = fast_params(Strategy::kPairwise);
  Mapper plain(p);
  p.relax.enabled = true;
  p.relax.link_dist = 4.0;
  p.relax.link_min_gap = 3;
  p.relax.link_max_per_scan = 2;
  p.relax.link_iterations = 0;  // the mapper's own ICP schedule
  p.relax.rounds = 1;
  Mapper relaxed(p);
  for (auto& s : seq.scans) {
    plain.add_scan(s);
    relaxed.add_scan(s);
  }
  const Transform first = relaxed.pose(0);
  const std::uint64_t version = relaxed.pose_version();
  plain.finish();
  relaxed.finish();
  const RelaxSummary& rs = relaxed.relax_summary();
  EXPECT_TRUE(rs.ran);
  EXPECT_FALSE(plain.relax_summary().ran);
  EXPECT_GE(rs.loop_candidates, 3);
  EXPECT_GE(rs.loop_edges, 3);
  EXPECT_LE(rs.final_error, rs.initial_error);
  // relax.outlier_m 0: the outlier bound is derived, twice the final correspondence distance (2 × 5 cm).
  EXPECT_DOUBLE_EQ(rs.outlier_bound_m, 0.1);
  EXPECT_EQ(relaxed.pose(0).matrix(), first.matrix());
  EXPECT_GT(relaxed.pose_version(), version);
  int loops = 0;
  for (const ScanEdge& e : relaxed.graph().edges()) loops += e.type == EdgeType::kLumLink ? 1 : 0;
  EXPECT_EQ(loops, rs.loop_edges);
  double worst_plain = 0, worst_relaxed = 0;
  for (int i = 0; i < 6; ++i) {
    double t, r;
    pose_error(plain.pose(i), seq.truth[static_cast<std::size_t>(i)], t, r);
    worst_plain = std::max(worst_plain, t);
    pose_error(relaxed.pose(i), seq.truth[static_cast<std::size_t>(i)], t, r);
    worst_relaxed = std::max(worst_relaxed, t);
    EXPECT_LT(r, 0.3) << i;
  }
  // With 8 cm / 3° odometry noise two pairwise registrations (0-1, 2-3) land ~3° off in
  // the GCC Release build (plain worst > 3 cm); the loop edges contradict them, they are
  // switched off, and the relaxation fixes the chain. Whether those two registrations
  // fail depends on the last bits of the arithmetic (the clang sanitizer build gets
  // them right: plain worst 2.9 mm), so the outlier path is asserted only when it is
  // taken; the relaxed result must be accurate either way. The correction itself is
  // covered exactly by tests/mapping/test_pose_graph.cpp.
  if (worst_plain > 0.03) {
    EXPECT_GE(rs.outlier_edges, 1);
  }
  EXPECT_LT(worst_relaxed, 0.01) << "plain " << worst_plain << " relaxed " << worst_relaxed;
  EXPECT_LE(worst_relaxed, std::max(worst_plain, 0.01));
  EXPECT_GT(relaxed.map_points().size(), 1000u);  // the map was rebuilt from the relaxed poses
}

TEST(Mapper, RelaxOutlierBoundIsGivenOrTwiceTheFinalDistance) {
  RelaxMapperParams r;
  IcpParams icp;
  icp.max_dist = 0.5;
  icp.shrink = 0.9;
  icp.min_dist = 0.03;
  EXPECT_DOUBLE_EQ(relax_outlier_bound(r, icp), 0.06);  // shrinking: 2 × min_dist
  icp.shrink = 1.0;
  icp.max_dist = 0.3;
  EXPECT_DOUBLE_EQ(relax_outlier_bound(r, icp), 0.6);  // fixed distance: 2 × max_dist
  r.outlier_m = 0.25;
  EXPECT_DOUBLE_EQ(relax_outlier_bound(r, icp), 0.25);  // given
}

TEST(Mapper, RelaxParametersAreRefusedWithTheirRange) {
  MapperParams p;
  p.relax.link_dist = -1.0;
  EXPECT_THROW(Mapper{p}, InvalidArgument);
  p = MapperParams{};
  p.relax.link_min_gap = 0;
  EXPECT_THROW(Mapper{p}, InvalidArgument);
  p = MapperParams{};
  p.relax.link_min_overlap = 1.5;
  EXPECT_THROW(Mapper{p}, InvalidArgument);
  p = MapperParams{};
  p.relax.rounds = 0;
  EXPECT_THROW(Mapper{p}, InvalidArgument);
  p = MapperParams{};
  p.loop.max_radius = 1.0;  // below min_radius
  EXPECT_THROW(Mapper{p}, InvalidArgument);
  p = MapperParams{};
  p.loop.min_overlap = -0.1;
  EXPECT_THROW(Mapper{p}, InvalidArgument);
}

}  // namespace
}  // namespace rescuemap

namespace rescuemap {
namespace {

// Online loop closing on a drifted loop: the scanner circles the room twice
// (radius 2.5 m, 40 scans), pairwise with ICP cut short so that the heading error
// of each step is only partly corrected and the chain drifts. With loop closing the
// revisits of the first lap are found while mapping, the error is distributed and
// the graph relaxed, and the poses of the second lap land on the truth.
// Two laps of a circle whose odometry turns 1.5° too far per step (a biased gyro).
Sequence drifted_circle(int n) {
  const std::vector<Point3f> scene = make_scene(7);
  std::mt19937 rng(8);
  std::normal_distribution<float> noise(0.0f, 0.005f);
  Sequence seq;
  Transform odom_drift = Transform::Identity();
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / 20.0;
    const Transform T = make_transform(rotation_from_rpy(0, 0, a + M_PI / 2),
                                       Eigen::Vector3d(6.0 + 2.5 * std::cos(a), 4.5 + 2.5 * std::sin(a), 1.0));
    seq.truth.push_back(T);
    // Odometry: 1.5° of heading error per step, always the same way (a biased gyro).
    if (i > 0)
      odom_drift = odom_drift * make_transform(rotation_from_rpy(0, 0, 1.5 * M_PI / 180.0), Eigen::Vector3d(0.03, 0, 0));
    ScanInput in;
    in.T_odom_scan = i == 0 ? T : T * odom_drift;
    in.stamp = i;
    const Transform inv = T.inverse();
    for (std::size_t k = 0; k < scene.size(); k += 6) {
      const Eigen::Vector3d p = inv * scene[k].cast<double>();
      if (p.norm() < 6.0) in.cloud.points.push_back(p.cast<float>() + Point3f(noise(rng), noise(rng), noise(rng)));
    }
    seq.scans.push_back(std::move(in));
  }
  return seq;
}

// Pairwise with ICP cut to 2 iterations: each step keeps part of its odometry error, so
// the chain drifts. With `loop`, online loop closing by the scan-gap rule alone (the first
// closure comes at scan 15 or later): the circle (2.5 m radius, every scan sees the whole
// scene) leaves the 4 m search radius and comes back within 11 scans, where the excursion
// rule would close it earlier.
MapperParams drifted_circle_params(bool loop) {
  MapperParams p = fast_params(Strategy::kPairwise);
  // Point-to-point: two iterations of it leave most of each step's error (GICP's Gauss-Newton
  // steps would take nearly all of it, and the circle would not drift).
  p.icp.minimizer = MinimizerKind::kSvd;
  p.icp.max_iterations = 2;
  p.icp.shrink = 1.0;
  p.icp.max_dist = 0.5;
  p.rejection.max_jump_rotation_deg = 90.0;
  if (loop) {
    p.loop.enabled = true;
    p.loop.min_gap = 15;
    p.loop.excursion = false;
  }
  return p;
}

TEST(Mapper, OnlineLoopClosingCorrectsADriftedLoop) {
  const int n = 40;
  Sequence seq = drifted_circle(n);
  Mapper drifted(drifted_circle_params(false));
  MapperParams p = drifted_circle_params(true);
  // The relaxation at the end re-registers the overlapping pairs with a full ICP, so
  // it can also undo the bias the sequential edges carry (online closing cannot).
  p.relax.enabled = true;
  p.relax.link_dist = 3.0;
  p.relax.link_min_gap = 1;
  p.relax.link_iterations = 40;
  p.loop.async = false;  // the synchronous order: scan j's closure inside add_scan(j)
  Mapper closed(p);
  // The same with the detection beside the mapper (loop.async): scan j's closure is
  // applied during add_scan(j + 1), so the last scan's is still pending when the run
  // ends; settle_loop_detection() applies it, and the online figure is taken after it.
  // (Taken before it, the clang build once read 0.68 m here: scan 39's closure, which the
  // synchronous order had applied, was simply not in yet.)
  p.loop.async = true;
  Mapper closed_async(p);
  std::uint64_t version_during = 0;
  int closed_at = -1;
  for (auto& s : seq.scans) {
    drifted.add_scan(s);
    closed.add_scan(s);
    closed_async.add_scan(s);
    // loop.async: scan j's detection (and a closure) completes during add_scan(j + 1),
    // and reports() then carries it.
    for (const ScanReport& r : closed.reports())
      if (r.loop_closed && closed_at < 0) {
        closed_at = r.index;
        version_during = closed.pose_version();
      }
  }
  ASSERT_GE(closed_at, 15) << "no loop closed while mapping";
  EXPECT_GE(version_during, 1u);  // online: the poses moved before the end of the run
  EXPECT_GE(closed.loop_closures(), 1);
  // The map's consistency where the run comes back: scan i + 20 stands where scan i
  // stood, so their relative pose must match the truth's (the map doubles otherwise).
  auto worst_revisit = [&](const Mapper& m) {
    double worst = 0;
    for (int i = 0; i + 20 < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      double t, r;
      pose_error(m.pose(i).inverse() * m.pose(i + 20), seq.truth[k].inverse() * seq.truth[k + 20], t, r);
      worst = std::max(worst, t);
    }
    return worst;
  };
  const double worst_drifted = worst_revisit(drifted), worst_online = worst_revisit(closed);
  const int closures_async_before = closed_async.loop_closures();
  closed_async.settle_loop_detection();
  const double worst_online_async = worst_revisit(closed_async);
  closed_async.settle_loop_detection();  // nothing pending: a no-op
  EXPECT_EQ(worst_revisit(closed_async), worst_online_async);
  EXPECT_GE(closed_async.loop_closures(), closures_async_before);
  closed.finish();
  const double worst_final = worst_revisit(closed);
  std::printf("  revisit (i, i+20) worst relative error: drifted %.3f m, loop closing online %.3f m (async, settled: "
              "%.3f m), after the relaxation %.3f m (first closure at scan %d, %d closures)\n",
              worst_drifted, worst_online, worst_online_async, worst_final, closed_at, closed.loop_closures());
  // The sequential edges keep their bias (ICP cut short), so the online result cannot be
  // exact, but it must be clearly tighter; the relaxation's full re-registration fixes it.
  EXPECT_GT(worst_drifted, 0.2);
  EXPECT_LT(worst_online, 0.75 * worst_drifted);
  EXPECT_LT(worst_online_async, 0.75 * worst_drifted);
  EXPECT_LT(worst_final, 0.05);
  // Every refusal and acceptance is logged with its reason.
  int accepted = 0;
  for (const LoopEvent& e : closed.loop_events()) {
    EXPECT_FALSE(e.outcome.empty());
    accepted += e.outcome.rfind("accepted", 0) == 0;
  }
  EXPECT_GE(accepted, 2);
}

// LUM takes every edge from point pairs under the current poses: in the relaxation each
// online loop edge's pair is registered again as a link (whatever its distance) and the
// link stands in for the coarse verification's edge. With link_dist too small for any
// nearest-pair link, the links tried are exactly the loop pairs.
TEST(Mapper, RelaxationRegistersTheLoopPairsAgainAsLinks) {
  Sequence seq = drifted_circle(40);
  MapperParams p = drifted_circle_params(true);
  p.relax.enabled = true;
  p.relax.link_dist = 1e-3;  // no two scans this close: only the loop pairs are linked
  p.relax.link_min_gap = 1;
  p.relax.link_iterations = 40;
  p.relax.rounds = 1;
  Mapper m(p);
  for (const auto& s : seq.scans) m.add_scan(s);
  m.finish();
  int loop_edges = 0;
  for (const ScanEdge& e : m.graph().edges()) loop_edges += e.type == EdgeType::kLoopClosure ? 1 : 0;
  ASSERT_GE(loop_edges, 2);
  const RelaxSummary& rs = m.relax_summary();
  EXPECT_EQ(rs.loop_candidates, loop_edges);
  EXPECT_GE(rs.loop_edges, 1);
  EXPECT_LE(rs.loop_edges, loop_edges);
}

// loop.async: a closure's correction (ELCH and the graph) is computed beside the next
// scan on a copy of the graph, and add_scan(j + 1) only applies it. Scan j + 1, registered
// against the uncorrected map meanwhile, moves rigidly with scan j: right after the
// closure their relative pose is exactly the one scan j + 1's registration found (its
// edge to j), and the report splits the correction's time from the part the mapper's
// thread spent applying it.
TEST(Mapper, TheCorrectionRunsBesideTheNextScanWhichMovesWithItsPartner) {
  const int n = 40;
  Sequence seq = drifted_circle(n);
  MapperParams p = drifted_circle_params(true);
  p.loop.async = true;
  Mapper m(p);
  int checked = 0;
  int closures = 0;
  for (int i = 0; i < n; ++i) {
    m.add_scan(seq.scans[static_cast<std::size_t>(i)]);
    if (m.loop_closures() == closures) continue;
    closures = m.loop_closures();
    ASSERT_GE(i, 1);
    const ScanReport& closed = m.reports()[static_cast<std::size_t>(i - 1)];
    ASSERT_TRUE(closed.loop_closed) << "scan " << i - 1;
    EXPECT_GT(closed.loop_apply_ms, 0.0);
    EXPECT_GE(closed.loop_correct_ms, closed.loop_apply_ms);
    EXPECT_GE(closed.loop_wait_ms, closed.loop_apply_ms);
    EXPECT_GE(closed.loop_ms, closed.loop_correct_ms);
    if (!m.reports()[static_cast<std::size_t>(i)].accepted) continue;
    const ScanEdge* edge = nullptr;  // scan i's registration edge from scan i - 1
    for (const ScanEdge& e : m.graph().edges())
      if (e.from == i - 1 && e.to == i && e.type == EdgeType::kPairwiseIcp) edge = &e;
    ASSERT_NE(edge, nullptr);
    const Transform rel = m.pose(i - 1).inverse() * m.pose(i);
    double dt = 0.0, dr = 0.0;
    pose_error(rel, edge->T_from_to, dt, dr);
    EXPECT_LT(dt, 1e-9) << "scan " << i;
    EXPECT_LT(dr, 1e-7) << "scan " << i;
    ++checked;
  }
  EXPECT_GE(closures, 1);
  EXPECT_GE(checked, 1);
}

// A scan after an on-the-spot turn larger than the jump bound is registered from
// the odometry guess (and yaw hypotheses) and kept, not rejected unseen.

// loop.async: scan j's detection runs beside scan j + 1's registration and is applied
// after its merge, at a fixed point of the sequence, so the result does not depend on
// how the two threads' timing falls: another run with another thread count gives the
// same poses bit for bit and the same closures and loop events; the synchronous order
// closes the loop too, and every closure is in its scan's report.
TEST(Mapper, LoopDetectionBesideTheMapperIsDeterministic) {
  const int n = 40;
  Sequence seq = drifted_circle(n);
  MapperParams p = drifted_circle_params(true);
  p.loop.async = true;  // the default, spelled out: this test is about it
  auto run = [&](int threads, bool async) {
    MapperParams q = p;
    q.threads = threads;
    q.loop.async = async;
    auto m = std::make_unique<Mapper>(q);
    for (const auto& s : seq.scans) m->add_scan(s);
    m->finish();
    return m;
  };
  const auto a = run(1, true), c = run(2, true), sync = run(1, false);
  EXPECT_GE(a->loop_closures(), 1);
  EXPECT_GE(sync->loop_closures(), 1);
  // Another run (and another thread count, whose timing differs most): the same.
  for (int i = 0; i < n; ++i) ASSERT_EQ(a->pose(i).matrix(), c->pose(i).matrix()) << "scan " << i;
  EXPECT_EQ(a->loop_closures(), c->loop_closures());
  EXPECT_EQ(a->loop_events().size(), c->loop_events().size());
  int reported = 0;
  for (const ScanReport& r : a->reports()) reported += r.loop_closed ? 1 : 0;
  EXPECT_EQ(reported, a->loop_closures());  // every closure is in its scan's report
  // The detection's time is in the reports: at least one scan waited for or ran it.
  double loop_ms = 0.0;
  for (const ScanReport& r : a->reports()) loop_ms += r.loop_ms;
  EXPECT_GT(loop_ms, 0.0);
}
TEST(Mapper, OdometryJumpAloneDoesNotRejectAScanThatRegisters) {
  Sequence seq = make_sequence(4, 31, 0.02, 0.5);
  const Transform turn = make_transform(rotation_from_rpy(0, 0, 70.0 * M_PI / 180.0), Eigen::Vector3d::Zero());
  for (int i = 2; i < 4; ++i) {
    // Scans 2 and 3 are taken after the robot turned 70° on the spot at scan 1's place.
    const Transform T = seq.truth[1] * turn * (seq.truth[1].inverse() * seq.truth[static_cast<std::size_t>(i)]);
    const Transform T_old = seq.truth[static_cast<std::size_t>(i)];
    transform_in_place(T.inverse() * T_old, seq.scans[static_cast<std::size_t>(i)].cloud.points);
    seq.scans[static_cast<std::size_t>(i)].T_odom_scan = T;
    seq.truth[static_cast<std::size_t>(i)] = T;
  }
  MapperParams p = fast_params(Strategy::kMetascan);
  p.rejection.max_jump_rotation_deg = 60.0;
  Mapper m(p);
  for (auto& s : seq.scans) m.add_scan(s);
  EXPECT_TRUE(m.reports()[2].accepted) << m.reports()[2].reason;
  EXPECT_NE(m.reports()[2].start.find("odometry jump"), std::string::npos) << m.reports()[2].start;
  double t, r;
  pose_error(m.pose(2), seq.truth[2], t, r);
  EXPECT_LT(t, 0.02);
  EXPECT_LT(r, 0.3);
}

}  // namespace
}  // namespace rescuemap
