// Shared pieces of trajlib's benchmarks: seeded maze libraries, latency statistics, the machine,
// child processes (the server, ddsperf) and temporary folders that clean up after themselves.
#pragma once

#include <sys/resource.h>
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "records.pb.h"

namespace trajlib::bench {

using Clock = std::chrono::steady_clock;

/// Seconds since `start` as a double.
inline double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// ---- maze libraries -----------------------------------------------------------------------------

/// The library record of a maze library (thesis metric, 4-D states, 2-D actions).
records::Library MazeLibraryInfo(const std::string& name);

/// One maze trajectory of `pairs` state/action pairs: the marble's path as a random walk with
/// positions in 0..0.3 m (reflected at the board edges), velocities in +-0.1 m/s and actions
/// (fx, fy) in +-0.007 N, sampled at 60 Hz. Consecutive states are close, as in a planned
/// trajectory, so the kd-tree sees the clustered data it meets in practice.
records::Trajectory RandomMazeTrajectory(std::mt19937_64& rng, uint64_t id, int pairs);

/// A maze library of exactly `pairs` pairs in trajectories of min_len..max_len pairs (the last
/// one shorter when needed), ids 1, 2, ....
records::LibraryFile RandomMazeLibrary(const std::string& name, size_t pairs, uint64_t seed,
                                       int min_len = 100, int max_len = 200);

/// A maze query state: position uniform in 0..0.3 m, velocity uniform in +-0.1 m/s.
struct MazeState {
  double v[4];
};
std::vector<MazeState> RandomMazeStates(std::mt19937_64& rng, size_t n);

// ---- statistics ---------------------------------------------------------------------------------

/// Percentiles of a set of latencies in nanoseconds (nearest rank).
struct LatencySummary {
  uint64_t count = 0;
  double mean_ns = 0;
  double p50_ns = 0;
  double p90_ns = 0;
  double p99_ns = 0;
  double p999_ns = 0;
  double max_ns = 0;
};
/// Sorts `ns` in place and summarises it.
LatencySummary Summarise(std::vector<uint32_t>* ns);

// ---- the machine --------------------------------------------------------------------------------

struct MachineInfo {
  unsigned nproc = 0;
  std::string cpu;     ///< "model name" of /proc/cpuinfo
  std::string kernel;  ///< uname -sr
  std::string host;
};
MachineInfo Machine();

// ---- processes and files ------------------------------------------------------------------------

/// The folder of the running executable (from /proc/self/exe).
std::filesystem::path SelfDir();

/// Points Cyclone DDS at deploy/cyclonedds-loopback.xml unless CYCLONEDDS_URI is already set.
/// Returns the URI in effect.
std::string UseLoopbackProfile();

/// CPU time (user + system) of this process so far, in seconds.
double SelfCpuSeconds();
/// CPU time of another running process from /proc/<pid>/stat (clock-tick resolution), or -1.
double ProcessCpuSeconds(pid_t pid);

/// What the scheduler counted for a thread, or for threads summed
/// (/proc/<pid>/task/<tid>/schedstat): time on a CPU and time runnable but waiting for one, in
/// ns, and how many times it was put on a CPU (about its wake-ups).
struct ThreadSched {
  double cpu_ns = 0;
  double wait_ns = 0;
  uint64_t runs = 0;
  int threads = 0;
  /// Adds `t`'s figures to these (threads of one name in several processes, say).
  ThreadSched& operator+=(const ThreadSched& t) {
    cpu_ns += t.cpu_ns;
    wait_ns += t.wait_ns;
    runs += t.runs;
    threads += t.threads;
    return *this;
  }
};
/// The threads of process `pid` summed by name (their comm, e.g. Cyclone DDS's "recv" and
/// "tev"); empty when the process is gone. Threads that end meanwhile are simply missing.
std::map<std::string, ThreadSched> ThreadsByName(pid_t pid);
/// `after` minus `before`, name by name (a name only in `after` counts from zero).
std::map<std::string, ThreadSched> ThreadsDelta(const std::map<std::string, ThreadSched>& before,
                                                const std::map<std::string, ThreadSched>& after);

/// A DDS domain id derived from the process id, in 1..200 (as the tests do).
uint32_t PrivateDomainId();

/// Makes SIGINT and SIGTERM set a flag instead of killing the process, so that a benchmark
/// interrupted by the user still stops its children and removes its files.
void InstallInterruptHandler();
bool Interrupted();

/// A child process started with fork/exec. Destruction stops it (SIGTERM, then SIGKILL after
/// a grace period) and reaps it. Move-only.
class ChildProcess {
 public:
  ChildProcess() = default;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  ~ChildProcess();

  /// Starts argv[0] (a path) with `argv`. The child's stdout goes to `stdout_fd` (-1: inherit,
  /// e.g. 2 to send it to our stderr) and its stdin is /dev/null. Throws std::runtime_error
  /// when fork fails; an exec failure shows as the child exiting with status 127.
  static ChildProcess Spawn(const std::vector<std::string>& argv, int stdout_fd = -1);

  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0; }
  /// True while the child has not exited; reaps it (and records its status) when it has.
  bool Alive();
  /// Sends SIGTERM, waits up to `grace` for it to exit, then SIGKILLs it. Returns the wait
  /// status (or -1 if there was no child).
  int Stop(std::chrono::milliseconds grace = std::chrono::milliseconds(5000));
  /// Waits for the child to exit by itself, at most `timeout`; then stops it.
  int Wait(std::chrono::milliseconds timeout);
  /// The wait status once reaped, else -1.
  int status() const { return status_; }
  /// CPU time (user + system) the child used, once reaped.
  double cpu_seconds() const { return cpu_s_; }

 private:
  void Reaped(int status, const struct rusage& usage);
  pid_t pid_ = -1;
  int status_ = -1;
  double cpu_s_ = 0;
};

/// A fresh folder under $TMPDIR (or /tmp), removed with its contents on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix);
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// A pipe whose read end is drained into a string by a background thread, so that a child
/// writing to it never blocks. Read it with Take() after the child has exited.
class CapturePipe {
 public:
  CapturePipe();
  CapturePipe(const CapturePipe&) = delete;
  CapturePipe& operator=(const CapturePipe&) = delete;
  ~CapturePipe();
  /// The write end, for ChildProcess::Spawn. Call CloseWriteEnd() after spawning.
  int write_fd() const { return write_fd_; }
  void CloseWriteEnd();
  /// Waits for the writer side to close (the child exited) and returns all that was written.
  std::string Take();

 private:
  int read_fd_ = -1;
  int write_fd_ = -1;
  std::string text_;
  std::thread reader_;
};

}  // namespace trajlib::bench
