// rescuemap bench-nns: the thesis's evaluateNNS profile (SYSTEM.md §3),
// reproduced. Builds each backend over the model points, times queries for a
// sweep of query counts, and logs one CSV row per algorithm x query count x run.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <time.h>

#include "bench_nns_plot.hpp"
#include "command.hpp"
#include "rescuemap/io/atomic_file.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/search/factory.hpp"

namespace rescuemap::app {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The default columns: our kd-tree, the peers this build has, brute force.
std::string default_algorithms() {
  std::string out;
  for (const char* n : {"kdtree", "nanoflann", "ann", "flann", "brute"})
    if (nn_backend_available(n)) out += (out.empty() ? "" : ",") + std::string(n);
  return out;
}

struct BenchNnsOptions {
  std::vector<std::string> models;
  std::string queries, queries_pose, queries_pose_name, model_pose;
  long long points = 0;
  std::string algorithms = default_algorithms();
  std::string mode = "nn";
  double radius_mm = 100.0;
  long long lower = 10000, upper = 100000, step = 10000;
  int threads = 1;
  int runs = 5;
  std::string log, plot;
  bool plot_log = false;
  double min_range = 0.0, max_range = 0.0;
  int leaf_size = 0, trees = 4, checks = 64;
  long long max_results = 0;
  std::string clock = "wall";
};

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// --clock cpu: the calling thread's CPU time. On a shared, loaded machine wall
// time includes whole scheduler time slices lost to other processes (10+ ms
// steps in a 20 ms measurement); the thread's CPU time does not.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

struct Stopwatch {
  bool cpu;
  Clock::time_point t0 = Clock::now();
  double c0 = thread_cpu_ms();
  double ms() const { return cpu ? thread_cpu_ms() - c0 : ms_since(t0); }
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

int run_bench_nns(const BenchNnsOptions& o) {
  // Validate everything before reading files.
  if (o.mode != "nn" && o.mode != "radius") throw InvalidArgument("--mode must be nn or radius, got '" + o.mode + "'");
  require_in_range("--radius-mm", o.radius_mm, 0.0, 1e9);
  require_in_range("--lower", static_cast<double>(o.lower), 1, 1e9);
  require_in_range("--upper", static_cast<double>(o.upper), static_cast<double>(o.lower), 1e9);
  require_in_range("--step", static_cast<double>(o.step), 1, 1e9);
  require_in_range("--threads", o.threads, 1, 1024);
  require_in_range("--runs", o.runs, 1, 1000);
  require_in_range("--points", static_cast<double>(o.points), 0, 4e9);
  require_in_range("--max-results", static_cast<double>(o.max_results), 0, 1e9);
  if (!o.queries_pose_name.empty() && o.queries_pose.empty())
    throw InvalidArgument("--queries-pose-name needs --queries-pose (the trajectory file)");
  if (o.clock != "wall" && o.clock != "cpu") throw InvalidArgument("--clock must be wall or cpu, got '" + o.clock + "'");
  if (o.clock == "cpu" && o.threads != 1)
    throw InvalidArgument("--clock cpu measures the calling thread only: use it with --threads 1");
  const bool cpu_clock = o.clock == "cpu";
  SearchParams sp;
  sp.leaf_size = o.leaf_size;
  sp.trees = o.trees;
  sp.checks = o.checks;
  sp.validate();
  const auto algorithms = split_list(o.algorithms);
  if (algorithms.empty()) throw InvalidArgument("--algorithms: empty list");
  for (const auto& a : algorithms) (void)make_nn_index(a, sp);  // unknown names fail here, listing the valid ones
  ReadOptions ro;
  ro.min_range = o.min_range;
  ro.max_range = o.max_range;
  ro.validate();

  // Model: the union of the given files (a comma list or --model repeated), first N points.
  std::vector<Point3f> model;
  for (const auto& m : o.models)
    for (const auto& file : split_list(m)) {
      const PointCloud c = read_cloud(file, ro);
      model.insert(model.end(), c.points.begin(), c.points.end());
      if (o.points > 0 && model.size() >= static_cast<std::size_t>(o.points)) break;
    }
  if (o.points > 0) {
    if (model.size() < static_cast<std::size_t>(o.points))
      throw InvalidArgument(fmt::format("--points {}: the model files hold only {} points (give more --model files)",
                                        o.points, model.size()));
    model.resize(static_cast<std::size_t>(o.points));
  }
  if (model.empty()) throw InvalidArgument("the model has no points (after range filtering)");
  if (!o.model_pose.empty()) transform_in_place(read_pose(o.model_pose), model);
  PointCloud qc = read_cloud(o.queries, ro);
  if (qc.empty()) throw InvalidArgument("the query file has no points: " + o.queries);
  if (!o.queries_pose_name.empty()) {
    // One named pose of a trajectory file (bun.conf names its scans).
    const Trajectory tr = read_trajectory(o.queries_pose);
    const auto it = std::find_if(tr.names.begin(), tr.names.end(), [&](const std::string& n) {
      return n == o.queries_pose_name || fs::path(n).stem().string() == o.queries_pose_name;
    });
    if (it == tr.names.end())
      throw InvalidArgument("--queries-pose-name " + o.queries_pose_name + ": no such entry in " + o.queries_pose);
    transform_in_place(tr.poses[static_cast<std::size_t>(it - tr.names.begin())], qc.points);
  } else if (!o.queries_pose.empty()) {
    transform_in_place(read_pose(o.queries_pose), qc.points);
  }
  // Query counts beyond the file's size repeat the file (as the thesis's 100k queries on ~100k-point scans).
  std::vector<Point3f> queries(static_cast<std::size_t>(o.upper));
  for (std::size_t i = 0; i < queries.size(); ++i) queries[i] = qc.points[i % qc.size()];

  std::vector<long long> counts;
  for (long long q = o.lower; q <= o.upper; q += o.step) counts.push_back(q);
  const float max_dist = static_cast<float>(o.radius_mm / 1000.0);

  std::string csv = "algorithm,mode,max_dist_mm,model_points,queries,threads,run,build_ms,query_ms,found\n";
  std::map<std::string, std::map<long long, std::vector<double>>> query_ms;
  std::map<std::string, std::vector<double>> build_ms;
  std::map<std::string, std::map<long long, std::size_t>> found_of;
  std::map<std::string, double> recall;  // approximate backends, nn mode, against an exact backend
  std::vector<Neighbor> exact_result;
  std::vector<Neighbor> result(queries.size());
  std::vector<Neighbor> hits;
  for (int run = 0; run < o.runs; ++run) {
    for (const auto& name : algorithms) {
      auto index = make_nn_index(name, sp);
      const Stopwatch tb{cpu_clock};
      index->build(model);
      const double b_ms = tb.ms();
      build_ms[name].push_back(b_ms);
      for (const long long q : counts) {
        const std::span<const Point3f> qs(queries.data(), static_cast<std::size_t>(q));
        std::size_t found = 0;
        const Stopwatch tq{cpu_clock};
        if (o.mode == "nn") {
          index->nearest_batch(qs, max_dist, std::span<Neighbor>(result.data(), qs.size()), o.threads);
          const double q_ms = tq.ms();
          for (std::size_t i = 0; i < qs.size(); ++i) found += result[i].found() ? 1 : 0;
          query_ms[name][q].push_back(q_ms);
        } else {
          for (const Point3f& p : qs) {
            index->radius(p, max_dist, static_cast<std::size_t>(o.max_results), hits);
            found += hits.empty() ? 0 : 1;
          }
          query_ms[name][q].push_back(tq.ms());
        }
        found_of[name][q] = found;
        csv += fmt::format("{},{},{:g},{},{},{},{},{:.3f},{:.3f},{}\n", name, o.mode, o.radius_mm, model.size(), q,
                           o.threads, run, b_ms, query_ms[name][q].back(), found);
      }
      if (run == 0 && o.mode == "nn") {
        // Recall of approximate backends on the largest query count.
        if (index->exact() && exact_result.empty())
          exact_result.assign(result.begin(), result.begin() + static_cast<std::ptrdiff_t>(counts.back()));
      }
      if (run == 0 && o.mode == "nn" && !index->exact()) {
        auto exact = make_nn_index("kdtree");
        exact->build(model);
        std::vector<Neighbor> truth(static_cast<std::size_t>(counts.back()));
        exact->nearest_batch(std::span<const Point3f>(queries.data(), truth.size()), max_dist, truth, 1);
        std::size_t good = 0, total = 0;
        for (std::size_t i = 0; i < truth.size(); ++i) {
          if (!truth[i].found()) continue;
          ++total;
          good += result[i].found() && result[i].sq_dist == truth[i].sq_dist ? 1 : 0;
        }
        recall[name] = total == 0 ? 1.0 : static_cast<double>(good) / static_cast<double>(total);
      }
    }
  }
  if (!o.log.empty()) write_file_atomic(o.log, csv);

  fmt::print("bench-nns: mode {}, max distance {:g} mm, model {} points, {} threads, median of {} runs, {} time\n",
             o.mode, o.radius_mm, model.size(), o.threads, o.runs, o.clock);
  fmt::print("{:<12} {:>10} {:>10} {:>12} {:>10}\n", "algorithm", "build_ms", "queries", "query_ms", "found");
  for (const auto& name : algorithms)
    for (const long long q : counts)
      fmt::print("{:<12} {:>10.2f} {:>10} {:>12.2f} {:>10}\n", name, median(build_ms[name]), q,
                 median(query_ms[name][q]), found_of[name][q]);
  for (const auto& [name, r] : recall) fmt::print("recall {} (approximate): {:.4f}\n", name, r);

  if (!o.plot.empty()) {
    std::vector<PlotSeries> series;
    for (const auto& name : algorithms) {
      PlotSeries s{name, {}, {}};
      for (const long long q : counts) {
        s.x.push_back(static_cast<double>(q));
        s.y.push_back(median(query_ms[name][q]));
      }
      series.push_back(std::move(s));
    }
    PlotOptions po;
    po.title = fmt::format("{} search, max distance {:g} mm, {} model points, {} thread(s)",
                           o.mode == "nn" ? "direct NN" : "radius", o.radius_mm, model.size(), o.threads);
    po.log_y = o.plot_log;
    write_svg_plot(o.plot, series, po);
  }
  return kExitOk;
}

}  // namespace

Action add_bench_nns_command(CLI::App& app) {
  auto o = std::make_shared<BenchNnsOptions>();
  app.footer(
      "One CSV row per algorithm x query count x run: "
      "algorithm,mode,max_dist_mm,model_points,queries,threads,run,build_ms,query_ms,found "
      "(found = queries with a neighbour within the distance). Queries are the first N points of --queries "
      "(repeated when N exceeds the file). 3DTK files are converted to metres.");
  app.add_option("--model", o->models,
                 "model point file(s); repeat the flag or give a comma list to take the union (any cloud format)")
      ->required();
  app.add_option("--queries", o->queries, "query point file (any cloud format)")->required();
  app.add_option("--queries-pose", o->queries_pose,
                 "pose applied to the queries first: a 4x4 row-major matrix as text, or a 3DTK .pose/.frames");
  app.add_option("--queries-pose-name", o->queries_pose_name,
                 "read --queries-pose as a trajectory (Stanford bun.conf, TUM, KITTI) and apply its entry of this "
                 "name (bun.conf: the scan's file name without extension)");
  app.add_option("--model-pose", o->model_pose,
                 "pose applied to the model points (same formats as --queries-pose): both clouds in one frame");
  app.add_option("--points", o->points, "number of model points to use, from the start of the union (0 = all)")
      ->capture_default_str();
  app.add_option("--algorithms", o->algorithms,
                 "comma list of backends: brute,kdtree,nanoflann,ann,ann-bd,flann,flann-rand,incremental")
      ->capture_default_str();
  app.add_option("--mode", o->mode, "nn (direct nearest neighbour) or radius (all neighbours within the radius)")
      ->capture_default_str();
  app.add_option("--radius-mm", o->radius_mm, "maximum distance / search radius in millimetres")->capture_default_str();
  app.add_option("--lower", o->lower, "smallest number of queries")->capture_default_str();
  app.add_option("--upper", o->upper, "largest number of queries")->capture_default_str();
  app.add_option("--step", o->step, "step of the number of queries (the thesis's sampling rate)")
      ->capture_default_str();
  app.add_option("--threads", o->threads, "query threads (nn mode; ann always runs serially)")->capture_default_str();
  app.add_option("--runs", o->runs, "repetitions; the summary shows medians")->capture_default_str();
  app.add_option("--log", o->log, "CSV log file (written via a temporary file and rename)");
  app.add_option("--plot", o->plot, "SVG plot: median query time against the number of queries, one line each");
  app.add_flag("--plot-log", o->plot_log, "logarithmic time axis in the plot");
  app.add_option("--min-range", o->min_range, "drop points closer than this to the scanner, metres (0 = off)")
      ->capture_default_str();
  app.add_option("--max-range", o->max_range, "drop points farther than this from the scanner, metres (0 = off)")
      ->capture_default_str();
  app.add_option("--leaf-size", o->leaf_size, "bucket size for all tree backends (0 = each one's tuned default)")
      ->capture_default_str();
  app.add_option("--trees", o->trees, "flann-rand: number of randomised trees")->capture_default_str();
  app.add_option("--checks", o->checks, "flann-rand: leaves checked per query")->capture_default_str();
  app.add_option("--max-results", o->max_results, "radius mode: keep only the N closest (0 = all)")
      ->capture_default_str();
  app.add_option("--clock", o->clock,
                 "wall (elapsed time) or cpu (the calling thread's CPU time, --threads 1 only: robust on a loaded "
                 "machine); build_ms and query_ms in milliseconds of this clock")
      ->capture_default_str();
  return [o] { return run_bench_nns(*o); };
}

}  // namespace rescuemap::app
