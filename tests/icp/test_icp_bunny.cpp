// ICP accuracy on the Stanford bunny against the bun.conf ground truth
// (conjugated quaternion, see ../shared/data/README.md). Clouds are subsampled
// to keep the tests fast (also under ASan).

#include <map>

#include <gtest/gtest.h>

#include "common/test_data.hpp"
#include "icp_data_util.hpp"
#include "rescuemap/io/trajectory_io.hpp"

namespace rescuemap {
namespace {

using namespace rescuemap::testing;

std::map<std::string, Transform> bunny_truth() {
  const Trajectory tr = read_trajectory(data_dir() / "stanford_bunny/bun.conf");
  std::map<std::string, Transform> out;
  // Names as in the file ("bun045.ply"), keyed by stem.
  for (std::size_t i = 0; i < tr.size(); ++i) out[std::filesystem::path(tr.names[i]).stem().string()] = tr.poses[i];
  return out;
}

std::vector<Point3f> bunny(const std::string& name, std::size_t step) {
  return every_nth(read_cloud(data_dir() / "stanford_bunny" / (name + ".ply")).points, step);
}

// The schedule these tests (and the CLI examples) use on the bunny: start at
// 2 cm, shrink by 0.8 per iteration down to 2.5 mm.
IcpParams bunny_params(MinimizerKind kind) {
  IcpParams p;
  p.minimizer = kind;
  p.max_dist = 0.02;
  p.shrink = 0.8;
  p.min_dist = 0.0025;
  p.max_iterations = 100;
  p.epsilon = 1e-12;
  return p;
}

TEST(IcpBunny, Bun045ToBun000FromPerturbedStartsEveryMinimizer) {
  REQUIRE_DATA("stanford_bunny/bun.conf");
  const auto truth = bunny_truth();
  ASSERT_EQ(truth.count("bun045"), 1u);
  const Transform T_true = truth.at("bun000").inverse() * truth.at("bun045");
  EXPECT_NEAR(rotation_angle(T_true) * 180.0 / std::numbers::pi, 34.28, 0.05);
  const OwnedTarget target = make_target(bunny("bun000", 2));
  const std::vector<Point3f> source = bunny("bun045", 3);
  // Normals of the (subsampled) model for point-to-plane.
  RegistrationTarget view = target.view();
  NormalParams np;
  const std::vector<Point3f> normals = estimate_normals(target.points, *target.index, np);
  view.normals = normals;
  std::mt19937_64 rng(2024);
  const Eigen::Vector3d c = centroid(source);
  for (int start = 0; start < 3; ++start) {
    const Transform T_init = perturbed(T_true, c, 5.0, 0.005, rng);
    for (const char* name : {"svd", "ortho", "quat", "dualquat", "plane"}) {
      const IcpResult r = icp(view, source, T_init, bunny_params(minimizer_from_name(name)));
      EXPECT_TRUE(r.converged) << name << " start " << start << " " << r.failure;
      EXPECT_LT(angle_deg(r.T_target_source, T_true), 0.2) << name << " start " << start;
      EXPECT_LT(trans_m(r.T_target_source, T_true), 0.001) << name << " start " << start;
    }
  }
}

// Issue 13's command with the default stopping rules (no epsilon): bun045
// onto bun000 from the truth turned 3° and moved 3 mm, 2 mm correspondence
// distance, at most 200 iterations. The old absolute rule (|ΔMSE| < 1e-8 m²)
// stopped this after 6 iterations 2.86° from the truth, reporting "converged".
TEST(IcpBunny, DefaultStoppingRulesConvergeOnTheMillimetreScale) {
  REQUIRE_DATA("stanford_bunny/bun.conf");
  const auto truth = bunny_truth();
  const Transform T_true = truth.at("bun000").inverse() * truth.at("bun045");
  const OwnedTarget target = make_target(bunny("bun000", 2));
  const std::vector<Point3f> source = bunny("bun045", 2);
  std::mt19937_64 rng(13);
  for (MinimizerKind k : {MinimizerKind::kSvd, MinimizerKind::kGicp}) {
    IcpParams p;
    p.minimizer = k;
    p.max_dist = 0.002;
    p.max_iterations = 200;
    const Transform T_init = perturbed(T_true, centroid(source), 3.0, 0.003, rng);
    const IcpResult r = icp(target.view(), source, T_init, p);
    EXPECT_TRUE(r.converged) << minimizer_name(k);
    EXPECT_NE(r.stop, IcpStop::kMaxIterations) << minimizer_name(k);
    EXPECT_LT(angle_deg(r.T_target_source, T_true), 0.2) << minimizer_name(k) << " " << r.iterations;
    EXPECT_LT(trans_m(r.T_target_source, T_true), 0.001) << minimizer_name(k);
  }
}

TEST(IcpBunny, ForwardAndInverseAreConsistent) {
  REQUIRE_DATA("stanford_bunny/bun.conf");
  const auto truth = bunny_truth();
  const Transform T_true = truth.at("bun000").inverse() * truth.at("bun045");
  const OwnedTarget t000 = make_target(bunny("bun000", 3));
  const OwnedTarget t045 = make_target(bunny("bun045", 3));
  std::mt19937_64 rng(77);
  const IcpParams p = bunny_params(MinimizerKind::kDualQuaternion);
  for (int start = 0; start < 2; ++start) {
    const Transform fwd = icp(t000.view(), t045.points, perturbed(T_true, centroid(t045.points), 5.0, 0.005, rng), p)
                              .T_target_source;
    const Transform bwd = icp(t045.view(), t000.points,
                              perturbed(T_true.inverse(), centroid(t000.points), 5.0, 0.005, rng), p)
                              .T_target_source;
    EXPECT_LT(angle_deg(fwd, bwd.inverse()), 0.2);
    EXPECT_LT(trans_m(fwd, bwd.inverse()), 0.001);
    EXPECT_LT(angle_deg(fwd, T_true), 0.2);
  }
}

// Each of the ten scans against its ground-truth neighbours: the union of the
// other nine scans, placed by bun.conf (a single pairwise neighbour leaves
// some 45-degree pairs with too little overlap: bun090 -> bun045 converges
// consistently to 0.31 deg off bun.conf).
class IcpBunnyAll : public ::testing::TestWithParam<const char*> {};

TEST_P(IcpBunnyAll, AgainstTheOtherNineScans) {
  REQUIRE_DATA("stanford_bunny/bun.conf");
  const auto truth = bunny_truth();
  const std::string src = GetParam();
  std::vector<Point3f> others;
  for (const auto& [name, T] : truth) {
    if (name == src) continue;
    std::vector<Point3f> pts = bunny(name, 6);
    transform_in_place(T, pts);  // into the common frame
    others.insert(others.end(), pts.begin(), pts.end());
  }
  const Transform T_true = truth.at(src);  // T_common_src
  const OwnedTarget target = make_target(std::move(others));
  const std::vector<Point3f> source = bunny(src, 4);
  std::mt19937_64 rng(std::hash<std::string>{}(src) & 0xffff);
  const Eigen::Vector3d c = centroid(source);
  for (int start = 0; start < 2; ++start) {
    const Transform T_init = perturbed(T_true, c, 5.0, 0.005, rng);
    for (MinimizerKind k : {MinimizerKind::kSvd, MinimizerKind::kDualQuaternion}) {
      const IcpResult r = icp(target.view(), source, T_init, bunny_params(k));
      EXPECT_LT(angle_deg(r.T_target_source, T_true), 0.2) << src << " " << minimizer_name(k);
      EXPECT_LT(trans_m(r.T_target_source, T_true), 0.001) << src << " " << minimizer_name(k);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(TenScans, IcpBunnyAll,
                         ::testing::Values("bun000", "bun045", "bun090", "bun180", "bun270", "bun315", "chin",
                                           "ear_back", "top2", "top3"));

}  // namespace
}  // namespace rescuemap
