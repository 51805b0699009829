// bench-udp-floor: what this machine allows a request/reply at all, without DDS: N client
// processes, each sending a small UDP datagram at a fixed rate to one echo process over
// loopback and blocking for the answer. The round trips are the floor under any middleware's
// (bench-policy-query's "16 procs @ 100 Hz" case does the same through Cyclone DDS and
// trajlib-server): thread wake-ups on an idle CPU, the scheduler, the loopback path.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tests/bench/bench_support.h"

namespace trajlib::bench {
namespace {

struct Options {
  int clients = 16;
  double rate_hz = 100;
  double seconds = 10;
  double warmup = 0.5;
  bool json = false;
};

int Socket() {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  return fd;
}

sockaddr_in Loopback(uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return a;
}

/// The echo process: answers every datagram to its sender until it gets an empty one.
[[noreturn]] void Echo(int fd) {
  char buf[256];
  for (;;) {
    sockaddr_in from{};
    socklen_t len = sizeof(from);
    const ssize_t n = recvfrom(fd, buf, sizeof(buf), 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n == 0) _exit(0);
    if (n > 0) {
      (void)sendto(fd, buf, static_cast<size_t>(n), 0, reinterpret_cast<sockaddr*>(&from), len);
    }
  }
}

/// One client process: paced round trips from `start` (steady clock, shared by the processes),
/// the latencies of those after `measure_from` written to `out_fd` as uint32 nanoseconds.
[[noreturn]] void Client(uint16_t port, const Options& o, Clock::time_point start,
                         Clock::time_point measure_from, Clock::time_point end, uint64_t seed,
                         int out_fd) {
  const int fd = Socket();
  const sockaddr_in server = Loopback(port);
  if (connect(fd, reinterpret_cast<const sockaddr*>(&server), sizeof(server)) != 0) _exit(2);
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / o.rate_hz));
  std::mt19937_64 rng(seed);
  Clock::time_point next =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                  std::uniform_real_distribution<double>(0, 1.0 / o.rate_hz)(rng)));
  std::vector<uint32_t> ns;
  ns.reserve(static_cast<size_t>(o.rate_hz * (o.seconds + o.warmup) * 1.2) + 16);
  char msg[64] = "trajlib-udp-floor";
  char reply[64];
  while (true) {
    std::this_thread::sleep_until(next);
    next += period;
    while (next <= Clock::now()) next += period;  // skip missed periods, as robots do
    const auto t0 = Clock::now();
    if (t0 >= end) break;
    if (send(fd, msg, sizeof(msg), 0) != static_cast<ssize_t>(sizeof(msg))) _exit(3);
    if (recv(fd, reply, sizeof(reply), 0) <= 0) _exit(4);
    const auto t1 = Clock::now();
    if (t0 < measure_from) continue;
    ns.push_back(static_cast<uint32_t>(std::min<int64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count(), UINT32_MAX)));
  }
  const size_t bytes = ns.size() * sizeof(uint32_t);
  const auto* p = reinterpret_cast<const char*>(ns.data());
  for (size_t done = 0; done < bytes;) {
    const ssize_t w = write(out_fd, p + done, bytes - done);
    if (w <= 0) _exit(5);
    done += static_cast<size_t>(w);
  }
  _exit(0);
}

int Run(const Options& o) {
  const MachineInfo machine = Machine();
  const int echo_fd = Socket();
  sockaddr_in any = Loopback(0);
  if (bind(echo_fd, reinterpret_cast<const sockaddr*>(&any), sizeof(any)) != 0) {
    throw std::runtime_error(std::string("bind: ") + std::strerror(errno));
  }
  socklen_t len = sizeof(any);
  getsockname(echo_fd, reinterpret_cast<sockaddr*>(&any), &len);
  const uint16_t port = ntohs(any.sin_port);
  const pid_t echo = fork();
  if (echo < 0) throw std::runtime_error("fork failed");
  if (echo == 0) Echo(echo_fd);

  const auto start = Clock::now() + std::chrono::milliseconds(200);
  const auto measure_from =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.warmup));
  const auto end = measure_from + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(o.seconds));
  std::vector<pid_t> pids;
  std::vector<int> pipes;
  for (int k = 0; k < o.clients; ++k) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      close(fds[0]);
      Client(port, o, start, measure_from, end, 0x5eedULL + static_cast<uint64_t>(k), fds[1]);
    }
    close(fds[1]);
    pids.push_back(pid);
    pipes.push_back(fds[0]);
  }
  // What the scheduler counted over the measured window for the echo process and the clients:
  // CPU, run-queue waits and runs per round trip, for comparison with bench-policy-query's.
  ThreadSched echo_use, client_use;
  std::thread sampler([&] {
    const auto sum = [](const std::vector<pid_t>& ps) {
      ThreadSched s;
      for (const pid_t p : ps) {
        for (const auto& [name, t] : ThreadsByName(p)) s += t;
      }
      return s;
    };
    std::this_thread::sleep_until(measure_from);
    const ThreadSched e0 = sum({echo}), c0 = sum(pids);
    std::this_thread::sleep_until(end);
    const ThreadSched e1 = sum({echo}), c1 = sum(pids);
    echo_use = {e1.cpu_ns - e0.cpu_ns, e1.wait_ns - e0.wait_ns, e1.runs - e0.runs, e1.threads};
    client_use = {c1.cpu_ns - c0.cpu_ns, c1.wait_ns - c0.wait_ns, c1.runs - c0.runs, c1.threads};
  });
  std::vector<uint32_t> all;
  for (size_t k = 0; k < pids.size(); ++k) {
    uint32_t buf[1024];
    for (;;) {
      const ssize_t n = read(pipes[k], buf, sizeof(buf));
      if (n <= 0) break;
      all.insert(all.end(), buf, buf + n / static_cast<ssize_t>(sizeof(uint32_t)));
    }
    close(pipes[k]);
    int status = 0;
    waitpid(pids[k], &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      throw std::runtime_error("client process " + std::to_string(k) + " failed (status " +
                               std::to_string(status) + ")");
    }
  }
  sampler.join();
  // An empty datagram stops the echo process.
  const int stop = Socket();
  const sockaddr_in server = Loopback(port);
  (void)sendto(stop, "", 0, 0, reinterpret_cast<const sockaddr*>(&server), sizeof(server));
  waitpid(echo, nullptr, 0);
  const LatencySummary s = Summarise(&all);
  const double calls = std::max<double>(1, static_cast<double>(s.count));
  if (o.json) {
    std::printf(
        "%s\n",
        nlohmann::json{{"clients", o.clients},
                       {"rate_hz", o.rate_hz},
                       {"seconds", o.seconds},
                       {"round_trips", s.count},
                       {"p50_us", s.p50_ns / 1e3},
                       {"p90_us", s.p90_ns / 1e3},
                       {"p99_us", s.p99_ns / 1e3},
                       {"p999_us", s.p999_ns / 1e3},
                       {"max_us", s.max_ns / 1e3},
                       {"echo_cpu_us_per_call", echo_use.cpu_ns / 1e3 / calls},
                       {"echo_runqueue_wait_us_per_call", echo_use.wait_ns / 1e3 / calls},
                       {"client_cpu_us_per_call", client_use.cpu_ns / 1e3 / calls},
                       {"client_runqueue_wait_us_per_call", client_use.wait_ns / 1e3 / calls},
                       {"cpus", machine.nproc},
                       {"cpu", machine.cpu}}
            .dump()
            .c_str());
  } else {
    std::printf("machine: %u cpus, %s, %s\n", machine.nproc, machine.cpu.c_str(),
                machine.kernel.c_str());
    std::printf(
        "%d client processes x %.0f Hz, UDP over loopback to one echo process, %.0f s: %" PRIu64
        " round trips\n  p50 %.1f us  p90 %.1f us  p99 %.1f us  p99.9 %.1f us  max %.1f us\n",
        o.clients, o.rate_hz, o.seconds, s.count, s.p50_ns / 1e3, s.p90_ns / 1e3, s.p99_ns / 1e3,
        s.p999_ns / 1e3, s.max_ns / 1e3);
    std::printf(
        "  per round trip over the window: echo %.1f us CPU, %.1f us waiting to run; clients "
        "%.1f us CPU, %.1f us waiting to run\n",
        echo_use.cpu_ns / 1e3 / calls, echo_use.wait_ns / 1e3 / calls,
        client_use.cpu_ns / 1e3 / calls, client_use.wait_ns / 1e3 / calls);
  }
  return 0;
}

}  // namespace
}  // namespace trajlib::bench

int main(int argc, char** argv) {
  trajlib::bench::Options o;
  CLI::App app{
      "bench-udp-floor: paced request/reply round trips of N client processes to one echo "
      "process over loopback UDP, without DDS: the machine's floor under bench-policy-query's "
      "\"16 procs @ 100 Hz\" case."};
  app.add_option("--clients", o.clients, "client processes")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  app.add_option("--rate", o.rate_hz, "round trips per second per client")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--seconds", o.seconds, "measured seconds")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--json", o.json, "print one JSON document");
  CLI11_PARSE(app, argc, argv);
  try {
    return trajlib::bench::Run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench-udp-floor: %s\n", e.what());
    return 1;
  }
}
