// Packet loss (see loss_run.h).
#include "tests/experiments/faults/loss_run.h"

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <random>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "records.pb.h"
#include "tests/bench/uniform_maze.h"
#include "tests/experiments/faults/call_counts.h"
#include "tests/experiments/faults/server_child.h"

namespace trajlib::faults {

using bench::UniformMazeTrajectory;
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

StatusOr<LossResult> RunLoss(const std::string& dir, uint32_t domain, const LossOptions& options) {
  if (options.permille < 0 || options.permille > 1000) {
    return Status::InvalidArgument("--permille must be within 0..1000");
  }
  const char* base = std::getenv("CYCLONEDDS_URI");
  std::string uri = base ? std::string(base) + "," : "";
  uri += "<CycloneDDS><Domain Id=\"any\"><Internal><Test><XmitLossiness>" +
         std::to_string(options.permille) +
         "</XmitLossiness></Test></Internal></Domain></CycloneDDS>";
  setenv("CYCLONEDDS_URI", uri.c_str(), 1);

  ServerChild server(dir + "/store.db", domain, dir + "/server.log");
  TRAJLIB_RETURN_IF_ERROR(server.Start(std::chrono::seconds(60)).status());
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> setup,
                           server.Connect(std::chrono::seconds(60)));
  std::mt19937_64 rng(options.seed);
  {
    records::LibraryFile policy;
    policy.mutable_library()->set_name("policy");
    policy.mutable_library()->set_robot(records::ROBOT_MAZE);
    for (int i = 0; i < 100; ++i) *policy.add_trajectories() = UniformMazeTrajectory(100, rng);
    TRAJLIB_RETURN_IF_ERROR(setup->ImportLibrary(policy, false).status());
    records::Library busy;
    busy.set_name("busy");
    busy.set_robot(records::ROBOT_MAZE);
    TRAJLIB_RETURN_IF_ERROR(setup->CreateLibrary(busy).status());
  }

  std::atomic<bool> stop{false};
  CallTally policy, adds, imports;
  std::vector<std::string> acked_imports;
  std::mutex acked_mutex;
  std::vector<std::thread> threads;
  Status setup_error = Status::Ok();
  std::mutex setup_mutex;
  auto connect = [&](client::ClientOptions o) -> std::unique_ptr<client::Client> {
    auto c = server.Connect(o);
    if (c.ok()) return std::move(c).value();
    std::lock_guard<std::mutex> lock(setup_mutex);
    setup_error = c.status();
    return nullptr;
  };
  for (int k = 0; k < options.robots; ++k) {
    threads.emplace_back([&, k] {
      client::ClientOptions o;
      o.policy_timeout = std::chrono::duration_cast<std::chrono::nanoseconds>(
          std::chrono::duration<double>(options.policy_deadline_s));
      o.policy_first_attempt = o.policy_timeout / 4;
      o.policy_spin = {};
      auto c = connect(o);
      if (!c) return;
      std::mt19937_64 r(options.seed * 100 + static_cast<uint64_t>(k));
      std::uniform_real_distribution<double> pos(0, 0.3), vel(-0.1, 0.1);
      const auto period = std::chrono::duration<double>(1.0 / options.policy_hz);
      auto next = Clock::now();
      client::PolicyResult out;
      while (!stop.load()) {
        const double state[4] = {pos(r), pos(r), vel(r), vel(r)};
        const auto t0 = Clock::now();
        const Status answered = c->Query("policy", state, &out);
        policy.Add(answered, MsSince(t0));
        next += std::chrono::duration_cast<Clock::duration>(period);
        std::this_thread::sleep_until(next);
      }
    });
  }
  threads.emplace_back([&] {  // an operator adding trajectories one by one
    client::ClientOptions o;
    o.call_timeout = std::chrono::seconds(10);
    auto c = connect(o);
    if (!c) return;
    std::mt19937_64 r(options.seed * 7);
    while (!stop.load()) {
      const records::Trajectory t = UniformMazeTrajectory(200, r);
      const auto t0 = Clock::now();
      const Status added = c->AddTrajectories("busy", {t}).status();
      adds.Add(added, MsSince(t0));
    }
  });
  threads.emplace_back([&] {  // an operator importing libraries of about 1 MB
    client::ClientOptions o;
    o.call_timeout = std::chrono::seconds(30);
    auto c = connect(o);
    if (!c) return;
    std::mt19937_64 r(options.seed * 13);
    for (int k = 0; !stop.load(); ++k) {
      records::LibraryFile file;
      file.mutable_library()->set_name("imp-" + std::to_string(k));
      file.mutable_library()->set_robot(records::ROBOT_MAZE);
      for (int i = 0; i < 20; ++i) *file.add_trajectories() = UniformMazeTrajectory(1000, r);
      const auto t0 = Clock::now();
      const Status s = c->ImportLibrary(file, false).status();
      imports.Add(s, MsSince(t0));
      if (s.ok()) {
        std::lock_guard<std::mutex> lock(acked_mutex);
        acked_imports.push_back(file.library().name());
      }
    }
  });
  std::this_thread::sleep_for(std::chrono::duration<double>(options.seconds));
  stop = true;
  for (std::thread& t : threads) t.join();
  TRAJLIB_RETURN_IF_ERROR(setup_error);

  LossResult result;
  result.policy = policy.Counts();
  result.adds = adds.Counts();
  result.imports = imports.Counts();
  // The store against what was acknowledged: an add or import that timed out may or may not
  // have been applied (it is applied once either way).
  TRAJLIB_ASSIGN_OR_RETURN(records::LibrarySummary busy, setup->GetLibrary("busy"));
  const uint64_t low = result.adds.answered, high = low + result.adds.timed_out + result.adds.other;
  if (busy.trajectories() < low) result.lost += low - busy.trajectories();
  if (busy.trajectories() > high) result.duplicated += busy.trajectories() - high;
  for (const std::string& name : acked_imports) {
    auto lib = setup->GetLibrary(name);
    if (!lib.ok() || lib->trajectories() != 20) ++result.lost;
  }
  return result;
}

}  // namespace trajlib::faults
