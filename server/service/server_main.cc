// trajlib-server: the long-running library server.
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "idl/dds/participant.h"
#include "server/maze/planner_presets.h"
#include "server/service/server.h"

int main(int argc, char** argv) {
  const pid_t parent_at_start = getppid();
  trajlib::service::ServerOptions options;
  std::string config;
  std::string log_level = "info";
  CLI::App app{
      "trajlib-server: stores trajectory libraries and answers policy queries over DDS.\n"
      "Serves trajlib/{policy,status,library,trajectories,feedback,grow,terrain,footstep,transfer,"
      "transfer/control}/request on one DDS domain, and announces itself on trajlib/servers: it "
      "refuses to start while another server serves that domain."};
  app.name("trajlib-server");
  app.footer(
      "EXIT STATUS\n"
      "  0 after SIGTERM or SIGINT, the requests in hand finished; 1 when it cannot start\n"
      "  (another server on the domain, an unusable store or security folder), with one line\n"
      "  on stderr; 2 for an unusable --config file; a bad option: one line on stderr and\n"
      "  CLI11's code (above 100)\n"
      "ENVIRONMENT\n"
      "  CYCLONEDDS_URI         the Cyclone DDS profile (file://PATH) unless --config names one\n"
      "  TRAJLIB_DDS_INTERFACE  the network interface of lan.xml and secure.xml (default eth0)\n"
      "FILES\n"
      "  /etc/trajlib/loopback.xml, lan.xml, secure.xml  the package's DDS profiles\n"
      "  /etc/default/trajlib-server  the unit's profile, domain and options\n"
      "  /var/lib/trajlib/trajlib.db  the unit's store (systemctl status trajlib-server;\n"
      "                               journalctl -u trajlib-server: its log)\n"
      "SEE ALSO\n"
      "  trajlib --help; /usr/share/doc/trajlib/README.md");
  app.add_option("--store", options.store_path,
                 "SQLite store file (created when missing), or a PostgreSQL URL "
                 "(postgresql://[user@]host/db or postgresql:///db?host=SOCKET_DIR)")
      ->capture_default_str();
  app.add_option("--domain", options.domain, "DDS domain id")->capture_default_str();
  app.add_flag("--shared-store", options.shared_store,
               "let this server share its DDS domain with other servers started with this flag "
               "for one shared store (without it a server refuses to start while another serves "
               "the domain); on a PostgreSQL store, the servers of it (on any domain or host) "
               "reload what each other changes");
  app.add_option("--config", config,
                 "Cyclone DDS XML configuration file (default: $CYCLONEDDS_URI, else Cyclone's "
                 "defaults)");
  app.add_option("--security", options.security,
                 "the server's security folder (deploy/security/make-certs DIR/server): DDS "
                 "Security on (authentication, access control, encryption; library and terrain "
                 "operations checked by the client's role)");
  app.add_option("--planner-threads", options.planner_threads,
                 "threads each planning service (maze growth, footstep plans, transfer) runs "
                 "requests on at once (default: one per core but one)")
      ->capture_default_str()
      ->check(CLI::Range(size_t{1}, size_t{64}));
  app.add_option("--worker-nice", options.worker_priority.nice,
                 "how much nicer than the server's policy queries (answered on DDS's threads) "
                 "its other services' threads run (not status or transfer control): imports, "
                 "growth, plans and transfer give way to the robots when cores are short, and "
                 "time-limited plans get less CPU within their limit")
      ->capture_default_str()
      ->check(CLI::Range(0, 19));
  app.add_flag("--worker-idle", options.worker_priority.idle,
               "run those threads in Linux's SCHED_IDLE class: only when no other thread wants "
               "the CPU (a fleet on few cores; a busy machine can starve them)");
  size_t max_request_mib = options.max_request_bytes_in_flight >> 20;
  app.add_option("--max-request-mib", max_request_mib,
                 "MiB of requests (imports, uploads, plans) the server holds at once, taken and "
                 "not yet answered; one beyond it is refused at once with RESOURCE_EXHAUSTED "
                 "(0: no bound)")
      ->capture_default_str()
      ->check(CLI::Range(size_t{0}, size_t{1} << 20));
  app.add_option("--batch-terrains", options.handlers.transfer.batch_terrains,
                 "terrains of batch transfers this server works on at once, its batch workers "
                 "(0: one per core); on a shared store they work on every server's batches")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  app.add_option("--batch-match-threads", options.handlers.transfer.batch_match_threads,
                 "matching threads of each terrain of a batch (0: the cores shared out)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  double work_lease_s = 10;
  app.add_option("--work-lease", work_lease_s,
                 "seconds a worker holds shared work (a growth request, a batch's terrain) "
                 "without renewing it (every quarter of it): a server that dies leaves its work "
                 "to the others of a shared store this long after")
      ->capture_default_str()
      ->check(CLI::Range(0.2, 3600.0));
  app.add_option("--gap-time", options.handlers.transfer.gap_time_s,
                 "seconds per 0.1 m of a gap's length that the footstep planner may take to "
                 "fill one gap of a transfer search")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 60.0));
  app.add_option("--discount-step", options.handlers.feedback.default_discount_step,
                 "discount added to a segment used in a failed trial")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  // Before the single A* options and --plan-time: CLI11 runs the callbacks of the options given
  // in the order they are defined here, so that those options change values of the preset.
  std::vector<std::string> preset_names;
  for (const trajlib::maze::PlannerPreset& p : trajlib::maze::PlannerPresets()) {
    preset_names.push_back(p.name);
  }
  std::string maze_planner_help = "maze growth's planner settings, one of:";
  for (const trajlib::maze::PlannerPreset& p : trajlib::maze::PlannerPresets()) {
    maze_planner_help += "\n  " + p.name + ": " + p.description;
  }
  app.add_option_function<std::string>(
         "--maze-planner",
         [&options](const std::string& name) {
           const trajlib::maze::PlannerPreset p = *trajlib::maze::FindPlannerPreset(name);
           options.handlers.grow.astar = p.astar;
           options.handlers.grow.default_plan_time_s = p.plan_time_s;
         },
         maze_planner_help + "\nthe A* options below change single values of it")
      ->check(CLI::IsMember(preset_names))
      ->default_str(trajlib::maze::DefaultPlannerPreset().name);
  app.add_option("--plan-time", options.handlers.grow.default_plan_time_s,
                 "time limit of one maze plan when a growth request gives none (s)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 3600.0));
  app.add_option("--max-growth-time", options.handlers.grow.max_growth_request_s,
                 "time limit of a whole growth request of many plans (s); past it the plans made "
                 "so far are added")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e6));
  app.add_option("--hole-cost", options.handlers.grow.astar.hole_cost,
                 "A*: cost added per period, divided by the squared distance (m) to the nearest "
                 "hole's rim (thesis 3.3.1)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--hole-cost-speed", options.handlers.grow.astar.hole_cost_speed,
                 "A*: scale each period's hole cost by the marble's speed over this (m/s), a cost "
                 "per distance near a hole instead of per time (not in the thesis; 0: off)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--hole-cost-speed-exponent", options.handlers.grow.astar.hole_cost_speed_exponent,
                 "A*: with --hole-cost-speed, the speed factor is (speed / that)^this; 2 charges "
                 "a fast pass near a hole more per distance than a slow one (not in the thesis)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 4.0));
  app.add_option("--wall-cost", options.handlers.grow.astar.wall_cost,
                 "A*: cost added per period, divided by the squared clearance (m) to the nearest "
                 "wall (not in the thesis; 0: off)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--hole-heuristic,!--no-hole-heuristic", options.handlers.grow.astar.hole_heuristic,
               "A*: the heuristic includes the least hole cost to the goal through free space "
               "(not in the thesis; pair it with a low --heuristic-weight; on in the default "
               "preset)");
  app.add_option("--heuristic-weight", options.handlers.grow.astar.heuristic_weight,
                 "A*: inflation of the heuristic (1: admissible)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 100.0));
  app.add_option("--metrics-port", options.metrics_port,
                 "serve the metrics of `trajlib status --json` as Prometheus text on "
                 "http://127.0.0.1:N/metrics (0: off). Localhost only: the endpoint has no "
                 "authentication; scrape it from this host or through a tunnel")
      ->capture_default_str();
  // Only for measuring what counting costs (bench-policy-query --metrics-ab).
  bool no_metrics = false;
  app.add_flag("--no-metrics", no_metrics, "count no requests, errors or latency")->group("");
  bool exit_with_parent = false;
  app.add_flag("--exit-with-parent", exit_with_parent,
               "finish as on SIGTERM when the process that started this one ends (for programs "
               "that bring their own server, so that none outlives them)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {  // one line with its code, as every error of trajlib's
    std::fprintf(stderr, "trajlib-server: INVALID_ARGUMENT: %s\n", e.what());
    return e.get_exit_code();
  }

  options.handlers.metrics = !no_metrics;
  options.max_request_bytes_in_flight = max_request_mib << 20;
  options.handlers.work.lease =
      std::chrono::milliseconds(static_cast<int64_t>(work_lease_s * 1000));
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ trajlib-server: %v");
  if (!config.empty()) {
    const trajlib::Status st = trajlib::dds::UseConfigFile(config);
    if (!st.ok()) {
      std::fprintf(stderr, "trajlib-server: %s\n", st.ToString().c_str());
      return 2;
    }
  }
  // SIGINT and SIGTERM are taken by sigwait below; block them before any thread starts so that
  // no DDS thread receives them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  if (exit_with_parent) {
    // The parent may have ended before the request took effect: then this process has been
    // reparented already and SIGTERM is sent by hand.
    if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0 || getppid() != parent_at_start) {
      kill(getpid(), SIGTERM);
    }
  }

  auto server = trajlib::service::Server::Start(options);
  if (!server.ok()) {
    std::fprintf(stderr, "trajlib-server: %s\n", server.status().ToString().c_str());
    return 1;
  }
  int sig = 0;
  sigwait(&signals, &sig);
  spdlog::info("{} received: finishing requests in hand", sig == SIGINT ? "SIGINT" : "SIGTERM");
  (*server)->Stop();
  return 0;
}
