// Shared pieces of trajlib's benchmarks.
#include "tests/bench/bench_support.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "server/core/metric.h"

namespace trajlib::bench {

// ---- maze libraries -----------------------------------------------------------------------------

records::Library MazeLibraryInfo(const std::string& name) {
  records::Library info;
  info.set_name(name);
  info.set_robot(records::ROBOT_MAZE);
  info.set_kind("trajectory");
  info.set_environment_id("bench-random-walk");
  info.set_description("trajlib benchmark: seeded random-walk maze trajectories");
  info.set_state_dim(core::StateDim(records::ROBOT_MAZE));
  info.set_action_dim(core::ActionDim(records::ROBOT_MAZE));
  *info.mutable_metric() = core::DefaultMetric(records::ROBOT_MAZE);
  info.set_version(1);
  return info;
}

records::Trajectory RandomMazeTrajectory(std::mt19937_64& rng, uint64_t id, int pairs) {
  constexpr double kBoard = 0.3;    // m
  constexpr double kMaxV = 0.1;     // m/s
  constexpr double kMaxF = 0.007;   // N
  constexpr double kDt = 1.0 / 60;  // s
  std::uniform_real_distribution<double> pos(0, kBoard), vel(-kMaxV, kMaxV), act(-kMaxF, kMaxF);
  std::normal_distribution<double> dv(0, 0.01), df(0, 0.001);
  records::Trajectory t;
  t.set_id(id);
  t.set_origin(records::ORIGIN_PLANNER);
  t.set_state_dim(4);
  t.set_action_dim(2);
  t.mutable_states()->Reserve(pairs * 4);
  t.mutable_actions()->Reserve(pairs * 2);
  double p[2] = {pos(rng), pos(rng)};
  double v[2] = {vel(rng), vel(rng)};
  double f[2] = {act(rng), act(rng)};
  for (int i = 0; i < pairs; ++i) {
    t.add_states(p[0]);
    t.add_states(p[1]);
    t.add_states(v[0]);
    t.add_states(v[1]);
    t.add_actions(f[0]);
    t.add_actions(f[1]);
    for (int d = 0; d < 2; ++d) {
      v[d] = std::clamp(v[d] + dv(rng), -kMaxV, kMaxV);
      p[d] += v[d] * kDt;
      if (p[d] < 0) p[d] = -p[d], v[d] = -v[d];
      if (p[d] > kBoard) p[d] = 2 * kBoard - p[d], v[d] = -v[d];
      f[d] = std::clamp(f[d] + df(rng), -kMaxF, kMaxF);
    }
  }
  return t;
}

records::LibraryFile RandomMazeLibrary(const std::string& name, size_t pairs, uint64_t seed,
                                       int min_len, int max_len) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> len(min_len, max_len);
  records::LibraryFile file;
  *file.mutable_library() = MazeLibraryInfo(name);
  size_t have = 0;
  for (uint64_t id = 1; have < pairs; ++id) {
    const int n = static_cast<int>(std::min<size_t>(static_cast<size_t>(len(rng)), pairs - have));
    *file.add_trajectories() = RandomMazeTrajectory(rng, id, n);
    have += static_cast<size_t>(n);
  }
  return file;
}

std::vector<MazeState> RandomMazeStates(std::mt19937_64& rng, size_t n) {
  std::uniform_real_distribution<double> pos(0, 0.3), vel(-0.1, 0.1);
  std::vector<MazeState> out(n);
  for (MazeState& s : out) s = {{pos(rng), pos(rng), vel(rng), vel(rng)}};
  return out;
}

// ---- statistics ---------------------------------------------------------------------------------

LatencySummary Summarise(std::vector<uint32_t>* ns) {
  LatencySummary s;
  if (ns->empty()) return s;
  std::sort(ns->begin(), ns->end());
  const size_t n = ns->size();
  auto rank = [&](double q) {
    const size_t i = static_cast<size_t>(std::ceil(q * static_cast<double>(n)));
    return static_cast<double>((*ns)[std::clamp<size_t>(i, 1, n) - 1]);
  };
  double sum = 0;
  for (uint32_t v : *ns) sum += v;
  s.count = n;
  s.mean_ns = sum / static_cast<double>(n);
  s.p50_ns = rank(0.50);
  s.p90_ns = rank(0.90);
  s.p99_ns = rank(0.99);
  s.p999_ns = rank(0.999);
  s.max_ns = static_cast<double>(ns->back());
  return s;
}

// ---- the machine --------------------------------------------------------------------------------

MachineInfo Machine() {
  MachineInfo m;
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  m.nproc = n > 0 ? static_cast<unsigned>(n) : 0;
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) {
        m.cpu = line.substr(line.find_first_not_of(" \t", colon + 1));
      }
      break;
    }
  }
  utsname u{};
  if (uname(&u) == 0) {
    m.kernel = std::string(u.sysname) + " " + u.release;
    m.host = u.nodename;
  }
  return m;
}

// ---- processes and files ------------------------------------------------------------------------

std::filesystem::path SelfDir() {
  return std::filesystem::read_symlink("/proc/self/exe").parent_path();
}

std::string UseLoopbackProfile() {
  const char* source = std::getenv("TRAJLIB_SOURCE");
  const std::string dir = source != nullptr ? source : TRAJLIB_SOURCE_DIR;
  const std::string uri = "file://" + dir + "/deploy/cyclonedds-loopback.xml";
  setenv("CYCLONEDDS_URI", uri.c_str(), 0);
  return std::getenv("CYCLONEDDS_URI");
}

namespace {
double Seconds(const timeval& tv) { return static_cast<double>(tv.tv_sec) + tv.tv_usec / 1e6; }
}  // namespace

double SelfCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return Seconds(u.ru_utime) + Seconds(u.ru_stime);
}

double ProcessCpuSeconds(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  if (!std::getline(f, stat)) return -1;
  // The command name (field 2) may hold spaces; fields after its closing parenthesis are plain.
  const size_t paren = stat.rfind(')');
  if (paren == std::string::npos) return -1;
  std::istringstream rest(stat.substr(paren + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stod(field);
    if (i == 15) stime = std::stod(field);
  }
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

std::map<std::string, ThreadSched> ThreadsByName(pid_t pid) {
  std::map<std::string, ThreadSched> out;
  const std::filesystem::path tasks = "/proc/" + std::to_string(pid) + "/task";
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator(tasks, ec)) {
    std::string name;
    double cpu = 0, wait = 0;
    uint64_t runs = 0;
    std::ifstream comm(task.path() / "comm"), sched(task.path() / "schedstat");
    if (!std::getline(comm, name) || !(sched >> cpu >> wait >> runs)) continue;
    ThreadSched& t = out[name];
    t.cpu_ns += cpu;
    t.wait_ns += wait;
    t.runs += runs;
    ++t.threads;
  }
  return out;
}

std::map<std::string, ThreadSched> ThreadsDelta(const std::map<std::string, ThreadSched>& before,
                                                const std::map<std::string, ThreadSched>& after) {
  std::map<std::string, ThreadSched> out;
  for (const auto& [name, a] : after) {
    ThreadSched d = a;
    if (auto b = before.find(name); b != before.end()) {
      d.cpu_ns -= b->second.cpu_ns;
      d.wait_ns -= b->second.wait_ns;
      d.runs -= std::min(d.runs, b->second.runs);
    }
    out[name] = d;
  }
  return out;
}

uint32_t PrivateDomainId() { return 1 + static_cast<uint32_t>(getpid() % 200); }

namespace {
std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free);
extern "C" void OnInterrupt(int) { g_interrupted.store(true); }
}  // namespace

void InstallInterruptHandler() {
  struct sigaction sa {};
  sa.sa_handler = &OnInterrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool Interrupted() { return g_interrupted.load(std::memory_order_relaxed); }

ChildProcess::ChildProcess(ChildProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)), status_(other.status_), cpu_s_(other.cpu_s_) {}

ChildProcess& ChildProcess::operator=(ChildProcess&& other) noexcept {
  if (this != &other) {
    Stop();
    pid_ = std::exchange(other.pid_, -1);
    status_ = other.status_;
    cpu_s_ = other.cpu_s_;
  }
  return *this;
}

ChildProcess::~ChildProcess() { Stop(); }

ChildProcess ChildProcess::Spawn(const std::vector<std::string>& argv, int stdout_fd) {
  // Everything the child needs is prepared before fork: after it, only async-signal-safe calls.
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::system_error(errno, std::generic_category(), "fork");
  if (pid == 0) {
    const int null = open("/dev/null", O_RDONLY);
    if (null >= 0) dup2(null, 0);
    if (stdout_fd >= 0) dup2(stdout_fd, 1);
    // Our DDS sockets and the SQLite file are none of the child's business.
    close_range(3, ~0U, 0);
    // The benchmark catches these; the child starts with the default dispositions.
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    execv(args[0], args.data());
    _exit(127);
  }
  ChildProcess c;
  c.pid_ = pid;
  return c;
}

void ChildProcess::Reaped(int status, const struct rusage& usage) {
  status_ = status;
  cpu_s_ = Seconds(usage.ru_utime) + Seconds(usage.ru_stime);
  pid_ = -1;
}

bool ChildProcess::Alive() {
  if (pid_ <= 0) return false;
  int st = 0;
  rusage usage{};
  const pid_t r = wait4(pid_, &st, WNOHANG, &usage);
  if (r == 0) return true;
  if (r == pid_) {
    Reaped(st, usage);
  } else {
    status_ = -1;
    pid_ = -1;
  }
  return false;
}

int ChildProcess::Wait(std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Alive()) {
    if (Clock::now() >= end) return Stop();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return status_;
}

int ChildProcess::Stop(std::chrono::milliseconds grace) {
  if (pid_ <= 0) return status_;
  kill(pid_, SIGTERM);
  const auto end = Clock::now() + grace;
  while (Alive()) {
    if (Clock::now() >= end) {
      kill(pid_, SIGKILL);
      int st = 0;
      rusage usage{};
      if (wait4(pid_, &st, 0, &usage) == pid_) {
        Reaped(st, usage);
      } else {
        pid_ = -1;
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return status_;
}

TempDir::TempDir(const std::string& prefix) {
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern =
      std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/" + prefix + "XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) {
    throw std::system_error(errno, std::generic_category(), "mkdtemp " + pattern);
  }
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

CapturePipe::CapturePipe() {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::system_error(errno, std::generic_category(), "pipe");
  read_fd_ = fds[0];
  write_fd_ = fds[1];
  reader_ = std::thread([this] {
    char buf[4096];
    for (;;) {
      const ssize_t n = read(read_fd_, buf, sizeof(buf));
      if (n > 0) {
        text_.append(buf, static_cast<size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        return;
      }
    }
  });
}

void CapturePipe::CloseWriteEnd() {
  if (write_fd_ >= 0) close(write_fd_);
  write_fd_ = -1;
}

std::string CapturePipe::Take() {
  CloseWriteEnd();
  if (reader_.joinable()) reader_.join();
  return text_;
}

CapturePipe::~CapturePipe() {
  // The owner stops the child first (declare the pipe before the ChildProcess), so the read
  // end sees end-of-file and the reader returns.
  CloseWriteEnd();
  if (reader_.joinable()) reader_.join();
  if (read_fd_ >= 0) close(read_fd_);
}

}  // namespace trajlib::bench
