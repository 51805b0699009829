// A server restart under a fleet's load (see restart_run.h).
#include "tests/experiments/faults/restart_run.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "clients/common/client.h"
#include "records.pb.h"
#include "tests/experiments/faults/server_child.h"

extern char** environ;

namespace trajlib::faults {
namespace {

using json = nlohmann::json;

constexpr int kStates = 100;  // the cycle of states every robot queries

std::vector<std::array<double, 4>> States() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(0, 0.3), vel(-0.1, 0.1);
  std::vector<std::array<double, 4>> states(kStates);
  for (auto& s : states) s = {pos(rng), pos(rng), vel(rng), vel(rng)};
  return states;
}

records::LibraryFile PolicyLibrary() {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> pos(0, 0.3), vel(-0.1, 0.1), act(-0.007, 0.007);
  records::LibraryFile file;
  file.mutable_library()->set_name("policy");
  file.mutable_library()->set_robot(records::ROBOT_MAZE);
  for (int k = 0; k < 200; ++k) {
    records::Trajectory* t = file.add_trajectories();
    t->set_state_dim(4);
    t->set_action_dim(2);
    t->set_origin(records::ORIGIN_PLANNER);
    for (int i = 0; i < 100; ++i) {
      for (double v : {pos(rng), pos(rng), vel(rng), vel(rng)}) t->add_states(v);
      for (double v : {act(rng), act(rng)}) t->add_actions(v);
    }
  }
  return file;
}

}  // namespace

double MonotonicSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

StatusOr<RobotReport> RunRobot(uint32_t domain, double seconds, double hz, double deadline_s) {
  client::ClientOptions o;
  o.domain = domain;
  o.connect_timeout = std::chrono::seconds(30);
  o.policy_timeout = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(deadline_s));
  o.policy_first_attempt = o.policy_timeout / 2;
  o.policy_spin = {};
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> c, client::Client::Connect(o));
  const auto states = States();
  RobotReport report;
  std::map<int, uint64_t> segment_of;
  const double period = 1.0 / hz, start = MonotonicSeconds(), end = start + seconds;
  double next = start, last_ok = -1;
  client::PolicyResult out;
  for (uint64_t k = 0; MonotonicSeconds() < end; ++k) {
    const int i = static_cast<int>(k % kStates);
    const Status s = c->Query("policy", states[static_cast<size_t>(i)], &out);
    const double now = MonotonicSeconds();
    if (s.ok()) {
      ++report.answered;
      auto [it, fresh] = segment_of.emplace(i, out.segment);
      if (!fresh && it->second != out.segment) ++report.changed;
      if (last_ok >= 0 && now - last_ok > 10 * period) report.outages.push_back({last_ok, now});
      last_ok = now;
    } else {
      ++report.failed;
    }
    next += period;
    const double wait = next - MonotonicSeconds();
    if (wait > 0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    } else if (wait < -10 * period) {
      next = MonotonicSeconds();  // behind after an outage: go on at the rate, not in a burst
    }
  }
  return report;
}

std::string RobotReportJson(const RobotReport& r) {
  json outages = json::array();
  for (const auto& [a, b] : r.outages) outages.push_back({a, b});
  return json{
      {"answered", r.answered}, {"failed", r.failed}, {"changed", r.changed}, {"outages", outages}}
      .dump();
}

StatusOr<RobotReport> ParseRobotReport(const std::string& line) {
  try {
    const json doc = json::parse(line);
    RobotReport r;
    r.answered = doc.at("answered").get<uint64_t>();
    r.failed = doc.at("failed").get<uint64_t>();
    r.changed = doc.at("changed").get<uint64_t>();
    for (const json& o : doc.at("outages"))
      r.outages.push_back({o[0].get<double>(), o[1].get<double>()});
    return r;
  } catch (const json::exception& e) {
    return Status::DataLoss(std::string("a robot's report does not parse: ") + e.what());
  }
}

StatusOr<RestartResult> RunRestart(const std::string& dir, uint32_t domain,
                                   const RestartOptions& options) {
  ServerChild server(dir + "/store.db", domain, dir + "/server.log");
  TRAJLIB_RETURN_IF_ERROR(server.Start().status());
  {
    TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> setup,
                             server.Connect(std::chrono::seconds(30)));
    TRAJLIB_RETURN_IF_ERROR(setup->ImportLibrary(PolicyLibrary(), false).status());
  }
  const std::string exe = std::filesystem::read_symlink("/proc/self/exe").string();
  const double robot_seconds = options.warmup_s + options.down_s + 5 + options.after_s;
  std::vector<pid_t> robots;
  for (int k = 0; k < options.robots; ++k) {
    std::vector<std::string> args = {exe,
                                     "robot",
                                     "--domain",
                                     std::to_string(domain),
                                     "--seconds",
                                     std::to_string(robot_seconds),
                                     "--hz",
                                     std::to_string(options.hz),
                                     "--policy-deadline",
                                     std::to_string(options.policy_deadline_s)};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string out = dir + "/robot-" + std::to_string(k) + ".json";
    const std::string err = dir + "/robot-" + std::to_string(k) + ".err";
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
      for (pid_t p : robots) kill(p, SIGKILL);
      return Status::Unavailable("cannot start robot process " + std::to_string(k));
    }
    robots.push_back(pid);
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(options.warmup_s));
  RestartResult result;
  result.robots = options.robots;
  result.killed_at = MonotonicSeconds();
  server.Kill();
  std::this_thread::sleep_for(std::chrono::duration<double>(options.down_s));
  result.spawned_at = MonotonicSeconds();
  const auto started = server.Start(std::chrono::seconds(60));
  result.serving_at = MonotonicSeconds();
  for (pid_t p : robots) waitpid(p, nullptr, 0);
  TRAJLIB_RETURN_IF_ERROR(started.status());
  for (int k = 0; k < options.robots; ++k) {
    std::ifstream in(dir + "/robot-" + std::to_string(k) + ".json");
    std::string line;
    std::getline(in, line);
    auto report = ParseRobotReport(line);
    if (!report.ok()) continue;
    ++result.robots_reported;
    result.answered += report->answered;
    result.failed += report->failed;
    result.changed += report->changed;
    double resumed = -1;
    for (const auto& [from, to] : report->outages) {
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
