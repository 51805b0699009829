// One simulated robot as a process of its own (see robot_process.h).
#include "tests/experiments/faults/robot_process.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "clients/common/client.h"
#include "tests/bench/uniform_maze.h"

extern char** environ;

namespace trajlib::faults {

using bench::UniformMazeLibrary;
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

RobotMinute Summarise(std::vector<double>& ms, uint64_t failed) {
  RobotMinute m;
  m.answered = ms.size();
  m.failed = failed;
  if (!ms.empty()) {
    std::sort(ms.begin(), ms.end());
    m.p50_ms = ms[ms.size() / 2];
    m.p99_ms = ms[static_cast<size_t>(0.99 * static_cast<double>(ms.size() - 1))];
    m.max_ms = ms.back();
  }
  return m;
}

}  // namespace

double MonotonicSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

records::LibraryFile PolicyLibrary() {
  std::mt19937_64 rng(3);
  return UniformMazeLibrary("policy", 200, 100, rng);
}

StatusOr<RobotReport> RunRobot(uint32_t domain, double end, double hz, double deadline_s,
                               double epoch) {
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
  const double period = 1.0 / hz, start = MonotonicSeconds();
  if (epoch <= 0) epoch = start;
  double next = start, last_ok = -1, minute_end = epoch + 60;
  std::vector<double> minute_ms;
  uint64_t minute_failed = 0;
  minute_ms.reserve(static_cast<size_t>(60 * hz) + 16);
  client::PolicyResult out;
  for (uint64_t k = 0; MonotonicSeconds() < end; ++k) {
    const int i = static_cast<int>(k % kStates);
    const double t0 = MonotonicSeconds();
    const Status s = c->Query("policy", states[static_cast<size_t>(i)], &out);
    const double now = MonotonicSeconds();
    const bool counted = t0 >= epoch;
    if (s.ok()) {
      ++report.answered;
      if (counted) minute_ms.push_back(1e3 * (now - t0));
      auto [it, fresh] = segment_of.emplace(i, out.segment);
      if (!fresh && it->second != out.segment) ++report.changed;
      if (last_ok >= 0 && now - last_ok > 10 * period) report.outages.push_back({last_ok, now});
      last_ok = now;
    } else {
      ++report.failed;
      if (counted) ++minute_failed;
    }
    if (now >= minute_end) {
      report.minutes.push_back(Summarise(minute_ms, minute_failed));
      minute_ms.clear();
      minute_failed = 0;
      minute_end += 60;
    }
    next += period;
    const double wait = next - MonotonicSeconds();
    if (wait > 0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    } else if (wait < -10 * period) {
      next = MonotonicSeconds();  // behind after an outage: go on at the rate, not in a burst
    }
  }
  if (!minute_ms.empty() || minute_failed > 0) {
    report.minutes.push_back(Summarise(minute_ms, minute_failed));
  }
  // A second answer to the last query is taken (and counted) by one more query, not counted
  // itself, once it has had time to come.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  (void)c->Query("policy", states[0], &out);
  const client::Client::PolicyCounters counters = c->policy_counters();
  report.stale_replies = counters.stale_replies;
  report.retries = counters.retries;
  return report;
}

std::string RobotReportJson(const RobotReport& r) {
  json outages = json::array(), minutes = json::array();
  for (const auto& [a, b] : r.outages) outages.push_back({a, b});
  for (const RobotMinute& m : r.minutes) {
    minutes.push_back({m.answered, m.failed, m.p50_ms, m.p99_ms, m.max_ms});
  }
  return json{{"answered", r.answered}, {"failed", r.failed},
              {"changed", r.changed},   {"stale_replies", r.stale_replies},
              {"retries", r.retries},   {"outages", outages},
              {"minutes", minutes}}
      .dump();
}

StatusOr<RobotReport> ParseRobotReport(const std::string& line) {
  try {
    const json doc = json::parse(line);
    RobotReport r;
    r.answered = doc.at("answered").get<uint64_t>();
    r.failed = doc.at("failed").get<uint64_t>();
    r.changed = doc.at("changed").get<uint64_t>();
    r.stale_replies = doc.value("stale_replies", uint64_t{0});
    r.retries = doc.value("retries", uint64_t{0});
    for (const json& o : doc.at("outages")) {
      r.outages.push_back({o[0].get<double>(), o[1].get<double>()});
    }
    for (const json& m : doc.at("minutes")) {
      r.minutes.push_back({m[0].get<uint64_t>(), m[1].get<uint64_t>(), m[2].get<double>(),
                           m[3].get<double>(), m[4].get<double>()});
    }
    return r;
  } catch (const json::exception& e) {
    return Status::DataLoss(std::string("a robot's report does not parse: ") + e.what());
  }
}

StatusOr<std::vector<pid_t>> SpawnRobots(const std::string& dir, int count, uint32_t domain,
                                         double end, double hz, double deadline_s, double epoch) {
  const std::string exe = std::filesystem::read_symlink("/proc/self/exe").string();
  std::vector<pid_t> robots;
  for (int k = 0; k < count; ++k) {
    std::vector<std::string> args = {exe,
                                     "robot",
                                     "--domain",
                                     std::to_string(domain),
                                     "--until",
                                     std::to_string(end),
                                     "--epoch",
                                     std::to_string(epoch),
                                     "--hz",
                                     std::to_string(hz),
                                     "--policy-deadline",
                                     std::to_string(deadline_s)};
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
      for (pid_t p : robots) waitpid(p, nullptr, 0);
      return Status::Unavailable("cannot start robot process " + std::to_string(k));
    }
    robots.push_back(pid);
  }
  return robots;
}

std::vector<RobotReport> CollectRobots(const std::string& dir, const std::vector<pid_t>& robots) {
  for (pid_t p : robots) waitpid(p, nullptr, 0);
  std::vector<RobotReport> reports;
  for (size_t k = 0; k < robots.size(); ++k) {
    std::ifstream in(dir + "/robot-" + std::to_string(k) + ".json");
    std::string line;
    std::getline(in, line);
    auto report = ParseRobotReport(line);
    if (report.ok()) reports.push_back(std::move(report).value());
  }
  return reports;
}

}  // namespace trajlib::faults
