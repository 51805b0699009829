// A fleet's load for minutes (see fleet_load.h).
#include "tests/experiments/faults/fleet_load.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <random>
#include <thread>

#include "clients/common/client.h"
#include "tests/bench/uniform_maze.h"
#include "tests/experiments/faults/proc_usage.h"
#include "tests/experiments/faults/robot_process.h"
#include "tests/experiments/faults/server_child.h"

namespace trajlib::faults {

using bench::UniformMazeTrajectory;

StatusOr<LoadResult> RunLoad(const std::string& dir, uint32_t domain, const std::string& board_json,
                             const LoadOptions& options) {
  ServerChild server(dir + "/store.db", domain, dir + "/server.log", options.server_args);
  TRAJLIB_RETURN_IF_ERROR(server.Start().status());
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> setup,
                           server.Connect(std::chrono::seconds(30)));
  TRAJLIB_RETURN_IF_ERROR(setup->ImportLibrary(PolicyLibrary(), false).status());
  for (const char* name : {"uploads", "grown"}) {
    records::Library lib;
    lib.set_name(name);
    lib.set_robot(records::ROBOT_MAZE);
    if (std::string(name) == "grown") lib.set_environment(board_json);
    TRAJLIB_RETURN_IF_ERROR(setup->CreateLibrary(lib).status());
  }
  // Every robot's minutes count from one epoch, the end of the warm-up.
  const double t0 = MonotonicSeconds(), epoch = t0 + options.warmup_s;
  const double end = epoch + 60 * options.minutes;
  TRAJLIB_ASSIGN_OR_RETURN(
      const std::vector<pid_t> robots,
      SpawnRobots(dir, options.robots, domain, end, options.hz, options.policy_deadline_s, epoch));
  LoadResult result;
  result.robots = options.robots;
  std::atomic<bool> stop{false};
  std::mutex mutex;
  auto note = [&](const Status& s, uint64_t* ok, uint64_t* errors) {
    std::lock_guard<std::mutex> lock(mutex);
    if (s.ok()) {
      ++*ok;
    } else {
      ++*errors;
      if (result.first_error.empty()) result.first_error = s.ToString();
    }
  };
  std::thread operator_thread([&] {
    auto c = server.Connect(std::chrono::seconds(30));
    if (!c.ok()) return note(c.status(), &result.uploads, &result.upload_errors);
    std::mt19937_64 rng(11);
    for (int k = 0; !stop.load(); ++k) {
      if (k % 30 == 29) {
        records::LibraryFile file;
        file.mutable_library()->set_name("upload-" + std::to_string(k));
        file.mutable_library()->set_robot(records::ROBOT_MAZE);
        for (int i = 0; i < 20; ++i)
          *file.add_trajectories() = UniformMazeTrajectory(200, rng, records::ORIGIN_DEMONSTRATION);
        note((*c)->ImportLibrary(file, false).status(), &result.uploads, &result.upload_errors);
      } else {
        note((*c)->AddTrajectories("uploads",
                                   {UniformMazeTrajectory(200, rng, records::ORIGIN_DEMONSTRATION)})
                 .status(),
             &result.uploads, &result.upload_errors);
      }
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
  });
  std::thread growth_thread([&] {
    auto c = server.Connect(std::chrono::seconds(120));
    if (!c.ok()) return note(c.status(), &result.growths, &result.growth_errors);
    for (uint64_t seed = 1; !stop.load(); ++seed) {
      note((*c)->Grow("grown", client::GrowMode::kInitial, {}, 20, seed, 1.0).status(),
           &result.growths, &result.growth_errors);
    }
  });
  // The server's RSS and descriptors at the end of each minute.
  std::vector<ProcessUsage> usage;
  for (int m = 1; m <= static_cast<int>(options.minutes + 0.5); ++m) {
    const double at = epoch + 60.0 * m;
    while (MonotonicSeconds() < at) std::this_thread::sleep_for(std::chrono::milliseconds(200));
    usage.push_back(UsageOf(server.pid()));
  }
  const std::vector<RobotReport> reports = CollectRobots(dir, robots);
  stop = true;
  operator_thread.join();
  growth_thread.join();
  result.robots_reported = static_cast<int>(reports.size());
  for (size_t m = 0; m < usage.size(); ++m) {
    LoadMinute row;
    row.minute = static_cast<int>(m + 1);
    std::vector<double> p50, p99;
    for (const RobotReport& r : reports) {
      if (m >= r.minutes.size()) continue;
      const RobotMinute& rm = r.minutes[m];
      row.answered += rm.answered;
      row.lost += rm.failed;
      p50.push_back(rm.p50_ms);
      p99.push_back(rm.p99_ms);
      row.worst_p99_ms = std::max(row.worst_p99_ms, rm.p99_ms);
      row.max_ms = std::max(row.max_ms, rm.max_ms);
    }
    row.p50_ms = Median(p50);
    row.p99_ms = Median(p99);
    row.rss_mib = usage[m].rss_mib;
    row.fds = usage[m].fds;
    result.minutes.push_back(row);
  }
  if (usage.size() > 1 && usage[0].rss_mib > 0) {
    double peak = 0;
    for (size_t m = 1; m < usage.size(); ++m) peak = std::max(peak, usage[m].rss_mib);
    result.rss_growth = (peak - usage[0].rss_mib) / usage[0].rss_mib;
  }
  server.Terminate();
  return result;
}

}  // namespace trajlib::faults
