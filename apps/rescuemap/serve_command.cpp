// rescuemap serve: the live mapping server (docs/server.md). A profile picks the
// pipeline's stages (source, mapper, sinks); the HTTP server publishes the map
// to browsers while it is being built.
#include "command.hpp"

#ifdef RESCUEMAP_HAVE_SERVER

#include <pthread.h>
#include <signal.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/core.h>

#include "bag_input.hpp"
#include "config_flags.hpp"
#include "robot_profile_yaml.hpp"
#include "rescuemap/core/error.hpp"
#include "map_config.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/io/input_file.hpp"
#include "rescuemap/io/raw_log.hpp"
#include "rescuemap/mapping/mapper_params.hpp"
#include "rescuemap/server/http_server.hpp"
#include "rescuemap/server/live_map.hpp"
#include "rescuemap/pipeline/map_builder.hpp"
#include "rescuemap/pipeline/mapping_session.hpp"
#include "rescuemap/pipeline/sources.hpp"
#include "rescuemap/server/live_map_observer.hpp"
#include "rescuemap/server/live_terrain.hpp"
#include "rescuemap/server/profile.hpp"
#include "rescuemap/sim/simulation_params.hpp"

extern char** environ;

namespace rescuemap::app {

namespace {

namespace fs = std::filesystem;
using namespace rescuemap::server;
using namespace rescuemap::pipeline;

struct ServeOptions {
  std::string profile = "mapping3DServer";
  // The profile's settings as flags (config_flags.hpp): --input, --pace, --port, ... are
  // keys of serve_profile_schema(), parsed and range-checked there, applied over the profile.
  ConfigFlags<ServeProfile> profile_flags{serve_profile_schema(), ServeProfile{}};
  CLI::Option* pace_flag = nullptr;  // a bag replays at its own clock only when --pace is given
  bool print_profile = false, profile_docs = false;
  // Not profile settings: the HTTP server's resources, the robot profile file (its keys land
  // in the profile's terrain.robot.*) and the terrain layer's scanner origin.
  std::string token, web_root;
  int http_threads = 2, max_connections = 1024, http_nice = HttpServerParams{}.io_nice;
  std::string robot;          // robot profile of the terrain layer (profiles/robot-*.yaml); empty = the profile's
  // The scanner in the scan frame for the terrain layer (its height histogram counts the
  // returns that come down onto a surface); empty = the simulated robot's mount for the
  // simulated sources, (0, 0, 0) for recordings.
  std::vector<double> terrain_sensor_in_scan;
};

// Runs `prog url` detached; true if it could be started and did not fail at once.
bool try_open(const char* prog, const std::string& url) {
  pid_t pid = 0;
  std::string p = prog, u = url;
  char* argv[] = {p.data(), u.data(), nullptr};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  const int rc = posix_spawnp(&pid, prog, &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return false;
  // xdg-open returns quickly; a browser keeps running (then it started fine).
  for (int i = 0; i < 20; ++i) {
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) && WEXITSTATUS(status) == 0;
    ::usleep(50000);
  }
  return true;
}

void open_viewer(const std::string& url) {
  for (const char* prog : {"xdg-open", "chromium", "chromium-browser", "google-chrome"})
    if (try_open(prog, url)) {
      fmt::print("serve: opened the viewer with {}\n", prog);
      return;
    }
  fmt::print("serve: could not open a browser (no xdg-open/chromium); open {} yourself\n", url);
}

SourceKind infer_source(const ServeProfile& p) {
  if (p.input.empty() || (p.source != SourceKind::kSimulation && p.source != SourceKind::kSimulationRaw))
    return p.source;
  const fs::path in = p.input;
  if (is_dump(in)) return SourceKind::kDump;
  if (fs::is_regular_file(in) && is_raw_log(in)) return SourceKind::kRawLog;
  if (fs::is_directory(in)) return SourceKind::kDirectory;
  throw InvalidArgument(fmt::format("--input {} is neither a dump, a raw log nor a directory of scans", p.input));
}

// The simulated robot, or a recording read by the library's one source for every input
// kind (pipeline/sources.hpp: dumps, raw logs, scan directories, ROS bags).
std::unique_ptr<ScanSource> make_source(const ServeProfile& p, const BagCli& bag_cli, bool bag_input) {
  if (!bag_input) switch (p.source) {
    case SourceKind::kSimulation: return make_simulated_source(SimulationParams{}, p.seed, p.max_scans);
    case SourceKind::kSimulationRaw: return make_simulated_source(SimulationParams{}, p.seed, p.max_scans, true);
    case SourceKind::kRawLog:
    case SourceKind::kDump:
    case SourceKind::kDirectory: break;
  }
  SourceOptions so;
  so.max_scans = p.max_scans;
  so.bag = bag_cli.params();
  return open_scan_source(p.input, so);
}

// Every setting that changes what the run maps, as the dump's config record: the mapper's
// parameters in the map profile format (so `rescuemap map DUMP` plays the dump back) and a
// "recording" section with the source's (docs/io.md, "Dumps"). Pace, max_scans, sinks and the
// server do not change the poses of the scans that are mapped, so they are not recorded.
std::string recorded_config(const ServeProfile& p) {
  MapConfig c;
  c.mapper = p.mapper;
  YAML::Emitter e;
  e << YAML::BeginMap << YAML::Key << "recording" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "source" << YAML::Value << source_kind_name(p.source);
  e << YAML::Key << "input" << YAML::Value << p.input;
  e << YAML::Key << "seed" << YAML::Value << p.seed;
  e << YAML::EndMap << YAML::EndMap;
  return map_config_yaml(c) + e.c_str() + "\n";
}

// The settings a config record holds, whatever its comments and number spelling (records
// written before the schema's comments, issue 16, hold the same settings in other words).
std::string normalised_config(const std::string& text) {
  try {
    MapConfig c;
    apply_dump_config_text(text, c, "config");
    const YAML::Node root = YAML::Load(text);
    YAML::Emitter e;
    e << YAML::BeginMap << YAML::Key << "recording" << YAML::Value
      << (root.IsMap() && root["recording"] ? root["recording"] : YAML::Node()) << YAML::EndMap;
    return map_config_yaml(c) + e.c_str() + "\n";
  } catch (const std::exception&) {
    return text;  // not a config record this program reads: compared as it is
  }
}

// A resumed run must be the same run: refuse a dump recorded with other settings (a seed-1
// dump resumed with --seed 2 would mix two runs' scans into one map).
void check_resume_settings(const fs::path& dir, const std::string& config_text) {
  const std::string config = normalised_config(config_text);
  for (const char* name : {"dump.rmd", "dump.rmd.part", "dump.rmd.resume"}) {
    const fs::path f = dir / name;
    std::error_code ec;
    if (!fs::is_regular_file(f, ec)) continue;
    std::string recorded;
    try {
      recorded = read_dump(f).config_yaml;
    } catch (const std::exception&) {
      continue;  // unreadable: the pipeline reports it and does not resume from it
    }
    if (recorded.empty()) continue;
    recorded = normalised_config(recorded);
    if (recorded == config) continue;
    std::istringstream a(recorded), b(config);
    std::string la, lb;
    std::size_t line = 0;
    while (true) {
      const bool ha = static_cast<bool>(std::getline(a, la)), hb = static_cast<bool>(std::getline(b, lb));
      ++line;
      if (!ha && !hb) break;
      if (!ha || !hb || la != lb) break;
    }
    throw InvalidArgument(fmt::format(
        "serve: {} was recorded with other settings than this run (config line {}: recorded '{}', now '{}'); "
        "resuming would mix two runs. Use the same settings, another --dump directory, or --no-resume",
        f.string(), line, la, lb));
  }
}

int run_serve(const ServeOptions& o, const BagCli& bag_cli) {
  if (o.profile_docs) {
    std::fputs(serve_profile_table().c_str(), stdout);
    return kExitOk;
  }
  const fs::path profile_file = find_profile(o.profile);
  ServeProfile p = load_profile(profile_file);
  for (const std::string& w : p.warnings) fmt::print(stderr, "warning: {}\n", w);
  // The robot profile over the profile's terrain.robot.*, the flags and --set over both.
  if (!o.robot.empty()) p.terrain.traversability.robot = load_robot_profile(o.robot);
  o.profile_flags.apply(p);
  // Only --pace on the command line paces a bag (see below), not a profile's.
  const std::string cli_pace = o.pace_flag->count() > 0 ? p.pace : std::string();
  const bool bag_input = !p.input.empty() && is_bag_path(p.input);  // a ROS bag (its profile's source kind does not apply)
  if (!bag_input) p.source = infer_source(p);
  p.validate();
  if (o.print_profile) {
    std::fputs(serve_profile_yaml(p).c_str(), stdout);
    return kExitOk;
  }

  HttpServerParams hp;
  hp.listen = p.listen;
  hp.port = p.port;
  hp.io_threads = o.http_threads;
  hp.io_nice = o.http_nice;
  hp.max_connections = o.max_connections;
  hp.token = o.token;
  if (!is_loopback_address(hp.listen) && hp.token.empty()) {
    hp.token = generate_token();
    fmt::print("serve: listening on {} (not loopback): generated access token {}\n", hp.listen, hp.token);
  }
  if (!o.web_root.empty())
    hp.web_root = o.web_root;
  else if (fs::is_directory(RESCUEMAP_DEFAULT_WEB_ROOT_DIR))
    hp.web_root = RESCUEMAP_DEFAULT_WEB_ROOT_DIR;

  // Signals go to this thread only (sigtimedwait below): every thread started
  // from here on inherits the blocked mask.
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);

  LiveMap live;
  LiveMapObserver live_observer(live);
  SessionParams pp;
  if (p.publish) pp.observers.push_back(&live_observer);
  pp.scan_period_s = pace_period_s(p.pace);
  pp.dump_dir = p.dump;
  pp.resume = p.resume;
  pp.map_dir = p.map_out;
  pp.config_yaml = recorded_config(p);
  if (pp.resume && !pp.dump_dir.empty()) check_resume_settings(pp.dump_dir, pp.config_yaml);
  std::unique_ptr<ScanSource> source = make_source(p, bag_cli, bag_input);
  std::string pace_shown;
  if (source->paced_by_stamps()) {
    // A bag has its own clock: --pace real replays it as recorded, N times faster
    // with a factor. Only --pace on the command line applies: a profile's pace is
    // the simulated robot's (9 s a stop), and a bag without --pace runs at max.
    pp.scan_period_s = 0.0;
    if (!cli_pace.empty() && cli_pace != "max")
      pp.stamp_speedup = cli_pace == "real" ? 1.0 : kRealScanPeriodS / pace_period_s(cli_pace);
    if (pp.stamp_speedup > 0.0) pace_shown = fmt::format("the bag's clock x {:g}", pp.stamp_speedup);
  } else if (!source->live()) {
    pp.scan_period_s = p.pace == "real" ? 0.0 : pp.scan_period_s;  // recordings: as fast as possible unless paced explicitly
  }
  if (pace_shown.empty())
    pace_shown = pp.scan_period_s > 0 ? fmt::format("{:.2f} s per scan", pp.scan_period_s) : std::string("max");
  MappingSession pipeline(std::move(source), make_mapper(p.mapper), pp);

  // The traversability layer (GET /api/terrain): computed when asked, from the live map.
  std::unique_ptr<LiveTerrain> terrain;
  if (p.publish && p.terrain_layer) {
    LiveTerrainParams tp = p.terrain;
    if (!o.terrain_sensor_in_scan.empty()) {
      tp.sensor_in_scan = Eigen::Vector3d(o.terrain_sensor_in_scan[0], o.terrain_sensor_in_scan[1],
                                          o.terrain_sensor_in_scan[2]);
    } else if (!bag_input && (p.source == SourceKind::kSimulation || p.source == SourceKind::kSimulationRaw)) {
      // The simulated scans are in the robot frame (origin on the ground): the scanner sits
      // at the mount's offset, 0.45 m up (docs/terrain.md, "Live").
      tp.sensor_in_scan = SimulationParams{}.sensor.mount.T_robot_scanner(0.0).translation();
    }
    terrain = std::make_unique<LiveTerrain>(live, tp);
  }
  std::unique_ptr<HttpServer> http;
  if (p.publish) {
    http = std::make_unique<HttpServer>(live, hp, terrain.get());
    http->start();
    fmt::print("serve: profile {} ({}); watch the map at {}\n", p.name, profile_file.string(), http->url());
  }
  fmt::print("serve: source {}{}, pace {}, strategy {}\n", pipeline.source_description(),
             pipeline.resumed() ? fmt::format(" ({} scans resumed from {})", pipeline.resumed(), p.dump) : "",
             pace_shown, strategy_name(p.mapper.strategy));
  std::fflush(stdout);
  if (http && p.open_viewer) open_viewer(http->url());

  pipeline.start();
  bool stopping = false, reported_done = false;
  std::size_t shown = 0;
  const timespec tick{0, 100'000'000};
  for (;;) {
    const int sig = sigtimedwait(&sigs, nullptr, &tick);
    if (sig == SIGINT || sig == SIGTERM) {
      if (stopping) {
        fmt::print(stderr, "serve: second signal, exiting at once\n");
        std::_Exit(130);
      }
      stopping = true;
      fmt::print("serve: {} received: finishing the scan in progress, flushing dump and map\n",
                 sig == SIGINT ? "SIGINT" : "SIGTERM");
      std::fflush(stdout);
      pipeline.request_stop();
    }
    live.tick();
    if (const std::size_t n = live.num_scans(); n != shown) {
      fmt::print("serve: {} scans, {} points in the map\n", n, live.num_points());
      std::fflush(stdout);
      shown = n;
    }
    if (pipeline.finished() && !reported_done) {
      reported_done = true;
      const SessionResult& r = pipeline.wait();
      fmt::print("serve: mapping {}: {} scans ({} resumed, {} rejected), {:.2f} s in the mapper, {:.2f} s wall\n",
                 r.stopped ? "stopped" : "done", r.scans, r.resumed, r.rejected, r.mapping_s, r.wall_s);
      for (const auto& f : r.files) fmt::print("serve: wrote {}\n", f.string());
      if (http && !stopping && !p.exit_when_done)
        fmt::print("serve: still serving the finished map at {} (Ctrl-C to quit)\n", http->url());
      std::fflush(stdout);
      if (r.exception) {
        // Exit by the failure's kind like every subcommand (main.cpp: 2 bad input, 1 I/O).
        if (http) http->stop();
        fmt::print(stderr, "serve: the {} stage failed\n", r.error.substr(0, r.error.find(':')));
        std::rethrow_exception(r.exception);
      }
    }
    if (reported_done && (stopping || p.exit_when_done || !http)) break;
  }
  live.close();
  if (http) http->stop();
  return kExitOk;
}

}  // namespace

Action add_serve_command(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  app.add_option("--profile", o->profile,
                 "Profile NAME (profiles/NAME.yaml: mapping3DServer, mapping3DServerAlone, mapping3DPlayback, "
                 "mapping3DDump, mapping3DDumpPlayback) or a YAML FILE; default mapping3DServer");
  ConfigFlags<ServeProfile>& f = o->profile_flags;
  f.option(app, "--input", {"source.input"},
           "Source: a dump (directory or .rmd), a raw 2D log (.rmlog), a directory of scans or a ROS bag "
           "(.bag .db3 .mcap, docs/ros.md); default: the profile's source (the simulated robot in the default "
           "arena). " + f.describe("source.input"))
      ->type_name("PATH");
  f.option(app, "--port", {"server.port"});
  f.option(app, "--listen", {"server.listen"});
  app.add_option("--token", o->token,
                 "Access token for every request (Authorization: Bearer TOKEN or ?token=TOKEN); generated and "
                 "printed when --listen is not loopback and none is given");
  app.add_option("--web-root", o->web_root,
                 "Directory with the viewer's files; default the build's web/dist (" RESCUEMAP_DEFAULT_WEB_ROOT_DIR
                 ") if it exists, else a built-in page");
  o->pace_flag = f.option(app, "--pace", {"source.pace"},
                          "Pace of a live (simulated) source: real (9 s per scan), max, or a speed-up factor N (9/N "
                          "s per scan); recordings run at max unless a factor is given; a ROS bag: real = at the "
                          "bag's own clock (its stamps), N = N times faster, max or no --pace = as fast as possible. " +
                              f.describe("source.pace"));
  f.option(app, "--strategy", {"mapper.strategy"});
  f.option(app, "--threads", {"mapper.threads"});
  app.add_option("--robot", o->robot,
                 "Robot profile (profiles/robot-*.yaml) the live terrain layer judges traversability for: its keys "
                 "replace the serve profile's terrain.robot.*, and the flags and --set come after it (default: the "
                 "profile's, the RobotProfile defaults; docs/terrain.md)")
      ->check(CLI::ExistingFile);
  f.option(app, "--terrain-cell", {"terrain.elevation.cell_size"});
  f.flag(app, "!--no-terrain", "terrain.enabled", "No terrain layer (GET /api/terrain answers 404; terrain.enabled)");
  app.add_option("--terrain-sensor-in-scan", o->terrain_sensor_in_scan,
                 "The scanner's origin in the scan frame for the terrain layer, X Y Z in m (default: the simulated "
                 "robot's mount, 0.17 0 0.45, for the simulated sources; 0 0 0 for recordings; hannover1: 0 0 1.1)")
      ->expected(3);
  f.option(app, "--terrain-stand-radius", {"terrain.stand.radius"});
  app.add_option("--http-nice", o->http_nice,
                 fmt::format("Niceness added to the HTTP threads, [0, 19]: the mapper keeps the CPU when clients "
                             "keep the server busy (default {})", HttpServerParams{}.io_nice))
      ->check(CLI::Range(0, 19));
  app.add_option("--http-threads", o->http_threads,
                 "Threads of the HTTP event loop (connections do not hold a thread); default 2")
      ->check(CLI::Range(1, 64));
  app.add_option("--max-connections", o->max_connections,
                 "Open HTTP connections at once (SSE streams included); more are answered 503; default 1024")
      ->check(CLI::Range(8, 100000));
  f.option(app, "--seed", {"source.seed"});
  f.option(app, "--max-scans", {"source.max_scans"});
  f.option(app, "--dump", {"sinks.dump"},
           "Dump sink directory (all 3D scans and pose changes, io/dump.hpp); a dump already there is resumed. " +
               f.describe("sinks.dump"))
      ->type_name("DIR");
  f.flag(app, "--resume,!--no-resume", "sinks.resume",
         "--no-resume: start a fresh dump even if --dump holds one. " + f.describe("sinks.resume"));
  f.option(app, "--map-out", {"sinks.map"},
           "Write the final map (map.ply) and trajectory (trajectory.tum) here. " + f.describe("sinks.map"))
      ->type_name("DIR");
  f.flag(app, "--exit-when-done", "server.exit_when_done");
  f.flag(app, "--open", "server.open_viewer");
  f.set_option(app);
  app.add_flag("--print-profile", o->print_profile,
               "Print the effective profile (--profile, then the flags) as YAML and exit");
  app.add_flag("--profile-docs", o->profile_docs, "Print the serve profile's key table (docs/server.md) and exit");
  app.footer("Flags override the profile. The defaults shown are the parameter structs'; a profile may set others "
             "(mapping3DServer: the simulated robot at real pace on 127.0.0.1:8080): --print-profile shows the "
             "effective values. --set KEY=VALUE reaches every profile key (docs/server.md, docs/config.md: "
             "mapper.KEY).");
  auto bag_cli = std::make_shared<BagCli>();
  add_bag_flags(app, *bag_cli);
  return [o, bag_cli] { return run_serve(*o, *bag_cli); };
}

}  // namespace rescuemap::app

#else  // built without Boost.Beast

#include <fmt/core.h>

namespace rescuemap::app {
Action add_serve_command(CLI::App& app) {
  app.allow_extras();
  return [] {
    fmt::print(stderr, "error: rescuemap was built without Boost.Beast (apt-get install libboost-dev)\n");
    return kExitBadInput;
  };
}
}  // namespace rescuemap::app

#endif
