// Every exact backend against brute force on synthetic (adversarial) sets.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>

#include "rescuemap/core/error.hpp"
#include "rescuemap/search/factory.hpp"
#include "search_test_util.hpp"

namespace rescuemap {
namespace {

using testing::expect_knn_matches;
using testing::expect_nearest_matches;
using testing::expect_radius_matches;
using testing::uniform_points;

const float kInf = std::numeric_limits<float>::infinity();

std::vector<std::string> exact_backends() {
  std::vector<std::string> out;
  for (const auto& n : nn_backend_names())
    if (n != "brute" && n != "flann-rand") out.push_back(n);
  return out;
}

struct PointSet {
  std::string name;
  std::vector<Point3f> points;
};

std::vector<PointSet> adversarial_sets() {
  std::vector<PointSet> sets;
  sets.push_back({"uniform", uniform_points(3000, 1)});
  {
    // Duplicates: 40 distinct points, each 50 times, plus one huge stack.
    std::vector<Point3f> p;
    const auto base = uniform_points(40, 2);
    for (int r = 0; r < 50; ++r) p.insert(p.end(), base.begin(), base.end());
    for (int r = 0; r < 500; ++r) p.push_back(Point3f(0.25F, 0.25F, 0.25F));
    sets.push_back({"duplicates", p});
  }
  {
    std::vector<Point3f> p;
    for (int i = 0; i < 2000; ++i) p.push_back(Point3f(0.001F * static_cast<float>(i % 997), 0.5F, -0.25F));
    sets.push_back({"line", p});
  }
  {
    std::vector<Point3f> p;
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int i = 0; i < 2500; ++i) p.push_back(Point3f(u(rng), 0.3F, u(rng)));
    for (int i = 0; i < 500; ++i) p.push_back(Point3f(0.01F * static_cast<float>(i % 20), 0.3F, 0.02F * static_cast<float>(i / 20)));
    sets.push_back({"plane_grid", p});
  }
  {
    std::vector<Point3f> p;
    std::mt19937 rng(4);
    std::normal_distribution<float> g(0, 0.002F);
    const auto centres = uniform_points(6, 5, 2.0F);
    for (int i = 0; i < 3000; ++i) {
      const Point3f& c = centres[static_cast<std::size_t>(i) % centres.size()];
      p.push_back(c + Point3f(g(rng), g(rng), g(rng)));
    }
    sets.push_back({"clustered", p});
  }
  sets.push_back({"single", {Point3f(0.1F, -0.2F, 0.3F)}});
  sets.push_back({"two", {Point3f(0, 0, 0), Point3f(1, 0, 0)}});
  return sets;
}

std::vector<Point3f> queries_for(const std::vector<Point3f>& pts, unsigned seed) {
  // Random queries around the data, some exactly on data points, some far away.
  auto q = uniform_points(150, seed, 1.2F);
  for (std::size_t i = 0; i < pts.size() && i < 3000; i += 97) q.push_back(pts[i]);
  for (std::size_t i = 0; i < pts.size() && i < 3000; i += 131) q.push_back(pts[i] + Point3f(0.003F, -0.002F, 0.001F));
  q.push_back(Point3f(50, 50, 50));
  return q;
}

class ExactBackend : public ::testing::TestWithParam<std::string> {};

TEST_P(ExactBackend, NearestMatchesBruteOnAdversarialSets) {
  for (const auto& set : adversarial_sets()) {
    auto index = make_nn_index(GetParam());
    index->build(set.points);
    EXPECT_EQ(index->size(), set.points.size());
    BruteForceIndex brute;
    brute.build(set.points);
    const auto queries = queries_for(set.points, 11);
    for (const float md : {0.0F, 0.005F, 0.05F, 0.3F, kInf}) expect_nearest_matches(*index, brute, queries, md, set.name);
  }
}

TEST_P(ExactBackend, KnnAndRadiusMatchBrute) {
  for (const auto& set : adversarial_sets()) {
    auto index = make_nn_index(GetParam());
    index->build(set.points);
    BruteForceIndex brute;
    brute.build(set.points);
    auto queries = queries_for(set.points, 12);
    queries.resize(std::min<std::size_t>(queries.size(), 80));
    for (const std::size_t k : {1U, 5U, 20U}) {
      expect_knn_matches(*index, brute, queries, k, 0.2F, set.name);
      expect_knn_matches(*index, brute, queries, k, kInf, set.name);
    }
    expect_knn_matches(*index, brute, queries, set.points.size() + 3, 0.1F, set.name);
    for (const std::size_t cap : {0U, 7U}) {
      expect_radius_matches(*index, brute, queries, 0.1F, cap, set.name);
      expect_radius_matches(*index, brute, queries, 0.01F, cap, set.name);
    }
  }
}

TEST_P(ExactBackend, BatchIsIndependentOfThreads) {
  const auto pts = uniform_points(8000, 7);
  auto index = make_nn_index(GetParam());
  index->build(pts);
  const auto queries = uniform_points(2000, 8);
  std::vector<Neighbor> one(queries.size()), two(queries.size()), four(queries.size());
  index->nearest_batch(queries, 0.05F, one, 1);
  index->nearest_batch(queries, 0.05F, two, 2);
  index->nearest_batch(queries, 0.05F, four, 4);
  std::size_t found = 0;
  for (std::size_t i = 0; i < queries.size(); ++i) {
    ASSERT_EQ(one[i].index, two[i].index) << i;
    ASSERT_EQ(one[i].index, four[i].index) << i;
    ASSERT_EQ(one[i].sq_dist, four[i].sq_dist) << i;
    const Neighbor single = index->nearest(queries[i], 0.05F);
    ASSERT_EQ(single.found(), one[i].found()) << i;
    if (single.found()) {
      ASSERT_EQ(single.sq_dist, one[i].sq_dist) << i;
    }
    found += one[i].found() ? 1 : 0;
  }
  EXPECT_GT(found, 300U);  // the bound is neither trivial nor empty
  EXPECT_LT(found, queries.size());
}

TEST_P(ExactBackend, HintedBatchEqualsThePlainBatch) {
  // Hints of every quality (the true neighbour, a wrong point, a far point, none,
  // out of range) may only change the speed, never the answer. Backends without
  // a warm start take the interface's default, which ignores them.
  const auto pts = uniform_points(6000, 21);
  auto index = make_nn_index(GetParam());
  index->build(pts);
  const auto queries = uniform_points(1500, 22);
  std::vector<Neighbor> plain(queries.size()), hinted(queries.size());
  index->nearest_batch(queries, 0.06F, plain, 1);
  std::vector<std::uint32_t> hints(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) {
    switch (i % 5) {
      case 0: hints[i] = plain[i].index; break;                                  // the answer (or kNone)
      case 1: hints[i] = static_cast<std::uint32_t>((i * 7919) % pts.size()); break;  // some point
      case 2: hints[i] = 0; break;
      case 3: hints[i] = Neighbor::kNone; break;
      default: hints[i] = static_cast<std::uint32_t>(pts.size() + i); break;     // out of range
    }
  }
  for (const int threads : {1, 2}) {
    index->nearest_batch_hinted(queries, hints, 0.06F, hinted, threads);
    for (std::size_t i = 0; i < queries.size(); ++i) {
      ASSERT_EQ(hinted[i].found(), plain[i].found()) << GetParam() << " query " << i;
      if (plain[i].found()) {
        ASSERT_TRUE(testing::same_sq_dist(hinted[i].sq_dist, plain[i].sq_dist)) << GetParam() << " " << i;
      }
    }
  }
  std::vector<std::uint32_t> short_hints(queries.size() - 1, Neighbor::kNone);
  EXPECT_THROW(index->nearest_batch_hinted(queries, short_hints, 0.06F, hinted, 1), InvalidArgument);
}

TEST_P(ExactBackend, RejectsBadInput) {
  auto index = make_nn_index(GetParam());
  EXPECT_THROW(index->nearest(Point3f(0, 0, 0), 1.0F), std::logic_error);  // before build()
  EXPECT_THROW(index->build(std::vector<Point3f>{}), InvalidArgument);
  index->build(uniform_points(100, 9));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Neighbor> out;
  EXPECT_THROW(index->nearest(Point3f(nan, 0, 0), 1.0F), InvalidArgument);
  EXPECT_THROW(index->knn(Point3f(0, kInf, 0), 3, 1.0F, out), InvalidArgument);
  EXPECT_THROW(index->radius(Point3f(0, 0, nan), 0.1F, 0, out), InvalidArgument);
  EXPECT_THROW(index->nearest(Point3f(0, 0, 0), -1.0F), InvalidArgument);
  EXPECT_THROW(index->nearest(Point3f(0, 0, 0), nan), InvalidArgument);
  std::vector<Point3f> qs{Point3f(0, 0, 0), Point3f(nan, 0, 0)};
  std::vector<Neighbor> res(2);
  EXPECT_THROW(index->nearest_batch(qs, 0.1F, res, 1), InvalidArgument);
  std::vector<Neighbor> wrong(1);
  EXPECT_THROW(index->nearest_batch(qs, 0.1F, wrong, 1), InvalidArgument);
  EXPECT_THROW(index->nearest_batch(std::vector<Point3f>{Point3f(0, 0, 0)}, 0.1F, wrong, 0), InvalidArgument);
  EXPECT_THROW(index->build(std::vector<Point3f>{Point3f(nan, 0, 0)}), InvalidArgument);
}

INSTANTIATE_TEST_SUITE_P(All, ExactBackend, ::testing::ValuesIn(exact_backends()),
                         [](const auto& param_info) {
                           std::string s = param_info.param;
                           for (char& c : s)
                             if (c == '-') c = '_';
                           return s;
                         });

TEST(Factory, UnknownNameListsValidNames) {
  try {
    make_nn_index("kd-tree");
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("kd-tree"), std::string::npos);
    for (const auto& n : nn_backend_names()) EXPECT_NE(msg.find(n), std::string::npos) << n;
  }
  SearchParams bad;
  bad.leaf_size = 1000;
  EXPECT_THROW(make_nn_index("kdtree", bad), InvalidArgument);
  for (const auto& n : nn_backend_names()) EXPECT_EQ(make_nn_index(n)->name(), n);
  if (nn_backend_available("flann-rand")) {
    EXPECT_FALSE(make_nn_index("flann-rand")->exact());
  }
  if (nn_backend_available("ann-bd")) {
    EXPECT_TRUE(make_nn_index("ann-bd")->exact());
  }
}

// The peers are optional at build time: a name the build lacks fails with an
// error naming the missing library, not as an unknown name.
TEST(Factory, PeerBackendsBuiltOrReportedUnavailable) {
  for (const char* core : {"brute", "kdtree", "nanoflann", "incremental"}) EXPECT_TRUE(nn_backend_available(core));
  EXPECT_FALSE(nn_backend_available("kd-tree"));
  const auto known = nn_backend_known_names();
  EXPECT_EQ(known.size(), 8U);
  for (const auto& n : known) {
    if (nn_backend_available(n)) {
      EXPECT_EQ(make_nn_index(n)->name(), n);
      continue;
    }
    try {
      make_nn_index(n);
      FAIL() << n << ": no exception";
    } catch (const Unavailable& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("not built"), std::string::npos) << msg;
      EXPECT_NE(msg.find(n.rfind("ann", 0) == 0 ? "libann-dev" : "libflann-dev"), std::string::npos) << msg;
    }
  }
}

TEST(FlannRandomized, RecallIsHighAtDefaultChecks) {
  if (!nn_backend_available("flann-rand")) GTEST_SKIP() << "FLANN is not built into this rescuemap";
  const auto pts = uniform_points(30000, 21);
  auto index = make_nn_index("flann-rand");
  index->build(pts);
  BruteForceIndex brute;
  brute.build(pts);
  const auto queries = uniform_points(2000, 22);
  int hits = 0, total = 0;
  for (const auto& q : queries) {
    const Neighbor b = brute.nearest(q, 0.1F);
    if (!b.found()) continue;
    ++total;
    const Neighbor a = index->nearest(q, 0.1F);
    if (a.found() && testing::same_sq_dist(a.sq_dist, b.sq_dist)) ++hits;
    if (a.found()) {
      EXPECT_TRUE(a.sq_dist >= b.sq_dist || testing::same_sq_dist(a.sq_dist, b.sq_dist))  // never better than the truth
          << a.sq_dist << " < " << b.sq_dist;
    }
  }
  ASSERT_GT(total, 1000);
  const double recall = static_cast<double>(hits) / total;
  RecordProperty("recall", std::to_string(recall));
  EXPECT_GT(recall, 0.9);
}

}  // namespace
}  // namespace rescuemap
