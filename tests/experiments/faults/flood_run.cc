// A flood of bulk imports (see flood_run.h).
#include "tests/experiments/faults/flood_run.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <random>
#include <thread>

#include "clients/common/client.h"
#include "tests/bench/bench_support.h"
#include "tests/bench/uniform_maze.h"
#include "tests/experiments/faults/call_counts.h"
#include "tests/experiments/faults/proc_usage.h"
#include "tests/experiments/faults/robot_process.h"
#include "tests/experiments/faults/server_child.h"

namespace trajlib::faults {

using bench::UniformMazeLibrary;
using bench::UniformMazeTrajectory;
namespace {

using Clock = std::chrono::steady_clock;

/// A maze library "flood" whose records.LibraryFile is about `mib` MiB.
records::LibraryFile FloodLibrary(double mib) {
  std::mt19937_64 rng(5);
  const records::Trajectory one = UniformMazeTrajectory(1000, rng);
  const double per = static_cast<double>(one.ByteSizeLong()) + 4;  // the field's tag and length
  const int count = std::max(1, static_cast<int>(mib * (1 << 20) / per));
  return UniformMazeLibrary("flood", count, 1000, rng);
}

/// The robots' minutes [first, last) as one phase.
FloodPhase Phase(const std::vector<RobotReport>& reports, size_t first, size_t last) {
  FloodPhase phase;
  std::vector<double> p50, p99;
  for (const RobotReport& r : reports) {
    double worst = 0, median = 0;
    for (size_t m = first; m < last && m < r.minutes.size(); ++m) {
      const RobotMinute& rm = r.minutes[m];
      phase.answered += rm.answered;
      phase.lost += rm.failed;
      worst = std::max(worst, rm.p99_ms);
      median = std::max(median, rm.p50_ms);
      phase.max_ms = std::max(phase.max_ms, rm.max_ms);
    }
    p50.push_back(median);
    p99.push_back(worst);
  }
  phase.p50_ms = Median(p50);
  phase.p99_ms = Median(p99);
  return phase;
}

}  // namespace

StatusOr<FloodResult> RunFlood(const std::string& dir, uint32_t domain,
                               const FloodOptions& options) {
  if (options.senders < 1) return Status::InvalidArgument("--senders must be at least 1");
  if (!(options.mib > 0) || options.mib > 64) {
    return Status::InvalidArgument("--mib must be within (0, 64]");
  }
  if (!(options.quiet_s >= 5 && options.quiet_s <= 60)) {
    return Status::InvalidArgument("--quiet must be within 5..60 s");
  }
  ServerChild server(dir + "/store.db", domain, dir + "/server.log", options.server_args);
  TRAJLIB_RETURN_IF_ERROR(server.Start().status());
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> setup,
                           server.Connect(std::chrono::seconds(120)));
  TRAJLIB_RETURN_IF_ERROR(setup->ImportLibrary(PolicyLibrary(), false).status());
  const records::LibraryFile payload = FloodLibrary(options.mib);
  FloodResult result;
  result.payload_mib = static_cast<double>(payload.ByteSizeLong()) / (1 << 20);
  // The flood library is in the store and in memory before the quiet time, so that the
  // server's RSS before the flood holds it once (each import replaces it).
  TRAJLIB_RETURN_IF_ERROR(setup->ImportLibrary(payload, true).status());
  result.one_import_mib = UsageOf(server.pid()).hwm_mib;

  // The robots connect in the first 5 s. Their minute 0 ends when the flood starts and holds
  // the quiet time (no query of theirs comes before its start); minutes 1.. the flood.
  const double flood_start = MonotonicSeconds() + 5 + options.quiet_s;
  const double epoch = flood_start - 60, flood_end = flood_start + 60 * options.minutes;
  TRAJLIB_ASSIGN_OR_RETURN(const std::vector<pid_t> robots,
                           SpawnRobots(dir, options.robots, domain, flood_end, options.hz,
                                       options.policy_deadline_s, epoch));

  CallTally imports;
  std::atomic<uint64_t> refused{0};
  std::mutex mutex;
  Status setup_error = Status::Ok();
  std::vector<std::thread> senders;
  for (int k = 0; k < options.senders; ++k) {
    senders.emplace_back([&] {
      if (options.sender_nice != 0) {
        (void)setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), options.sender_nice);
      }
      client::ClientOptions o;
      o.call_timeout = std::chrono::seconds(300);
      auto c = server.Connect(o);
      if (!c.ok()) {
        std::lock_guard<std::mutex> lock(mutex);
        setup_error = c.status();
        return;
      }
      while (MonotonicSeconds() < flood_start)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      while (MonotonicSeconds() < flood_end) {
        const auto t0 = Clock::now();
        const Status s = (*c)->ImportLibrary(payload, true).status();
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        if (s.code() == StatusCode::kResourceExhausted) {
          if (refused.fetch_add(1) == 0) {
            std::lock_guard<std::mutex> lock(mutex);
            result.first_refusal = s.ToString();
          }
        } else {
          imports.Add(s, ms);
        }
      }
    });
  }
  // The server's memory from the flood's start until every sender has its last answer.
  std::atomic<bool> senders_done{false};
  std::thread sampler([&] {
    while (MonotonicSeconds() < flood_start)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const double cpu_before = bench::ProcessCpuSeconds(server.pid());
    result.rss_before_mib = UsageOf(server.pid()).rss_mib;
    while (!senders_done.load()) {
      result.rss_peak_mib = std::max(result.rss_peak_mib, UsageOf(server.pid()).rss_mib);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    const ProcessUsage after = UsageOf(server.pid());
    result.rss_after_mib = after.rss_mib;
    result.rss_peak_mib = std::max(result.rss_peak_mib, after.rss_mib);
    result.server_cpu_s = bench::ProcessCpuSeconds(server.pid()) - cpu_before;
  });
  for (std::thread& t : senders) t.join();
  senders_done = true;
  sampler.join();
  TRAJLIB_RETURN_IF_ERROR(setup_error);
  const std::vector<RobotReport> reports = CollectRobots(dir, robots);
  result.robots_reported = static_cast<int>(reports.size());
  const size_t flood_minutes = static_cast<size_t>(std::max(1.0, options.minutes + 0.5));
  result.quiet = Phase(reports, 0, 1);
  result.flood = Phase(reports, 1, 1 + flood_minutes);
  result.imports = imports.Counts();
  result.refused = refused.load();
  // The server serves on: a query after the flood.
  client::PolicyResult out;
  const double state[4] = {0.1, 0.1, 0, 0};
  TRAJLIB_RETURN_IF_ERROR(setup->Query("policy", state, &out).WithContext("after the flood"));
  server.Terminate();
  return result;
}

}  // namespace trajlib::faults
