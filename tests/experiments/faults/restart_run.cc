// A server restart under a fleet's load (see restart_run.h).
#include "tests/experiments/faults/restart_run.h"

#include <thread>

#include "clients/common/client.h"
#include "tests/experiments/faults/robot_process.h"
#include "tests/experiments/faults/server_child.h"

namespace trajlib::faults {

StatusOr<RestartResult> RunRestart(const std::string& dir, uint32_t domain,
                                   const RestartOptions& options) {
  ServerChild server(dir + "/store.db", domain, dir + "/server.log");
  TRAJLIB_RETURN_IF_ERROR(server.Start().status());
  {
    TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> setup,
                             server.Connect(std::chrono::seconds(30)));
    TRAJLIB_RETURN_IF_ERROR(setup->ImportLibrary(PolicyLibrary(), false).status());
  }
  const double robot_seconds = options.warmup_s + options.down_s + 5 + options.after_s;
  TRAJLIB_ASSIGN_OR_RETURN(
      const std::vector<pid_t> robots,
      SpawnRobots(dir, options.robots, domain, MonotonicSeconds() + robot_seconds, options.hz,
                  options.policy_deadline_s));
  std::this_thread::sleep_for(std::chrono::duration<double>(options.warmup_s));
  RestartResult result;
  result.robots = options.robots;
  result.killed_at = MonotonicSeconds();
  server.Kill();
  std::this_thread::sleep_for(std::chrono::duration<double>(options.down_s));
  result.spawned_at = MonotonicSeconds();
  const auto started = server.Start(std::chrono::seconds(60));
  result.serving_at = MonotonicSeconds();
  const std::vector<RobotReport> reports = CollectRobots(dir, robots);
  TRAJLIB_RETURN_IF_ERROR(started.status());
  for (const RobotReport& report : reports) {
    ++result.robots_reported;
    result.answered += report.answered;
    result.failed += report.failed;
    result.changed += report.changed;
    double resumed = -1;
    for (const auto& [from, to] : report.outages) {
      if (from <= result.killed_at + 0.1 && to >= result.killed_at) {
        resumed = to - result.spawned_at;
      }
    }
    result.resumed_after_spawn_s.push_back(resumed);
  }
  server.Terminate();
  return result;
}

}  // namespace trajlib::faults
