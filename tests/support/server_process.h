// Test support: a real trajlib-server process on a temporary store and a private DDS domain.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/dds_env.h"

extern char** environ;

namespace trajlib::testing {

/// A temporary folder removed on destruction.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "trajlib-test-XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// Runs `args` (args[0] a path) with stdout and stderr sent to `log`; returns the pid or -1.
inline pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

/// The whole text of a file ("" when it cannot be read).
inline std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

/// What a finished program left: its exit code (-1 if a signal ended it), stdout and stderr.
struct ProgramRun {
  int code;
  std::string out;
  std::string err;
};

/// How long a program RunProgram runs may take before it is killed (coreutils `timeout`): a hung
/// program fails its test naming itself instead of running into ctest's limit unnamed.
inline constexpr int kProgramLimitS = 240;

/// Runs `BinDir()/program args` through the shell, its output captured in files under `dir`. A
/// program still running after kProgramLimitS is killed: code 124 (or 137), and `err` says so.
inline ProgramRun RunProgram(const std::string& dir, const std::string& program,
                             const std::string& args) {
  const std::string out = dir + "/" + program + ".out", err = dir + "/" + program + ".err";
  const std::string cmd = "timeout -k 10 " + std::to_string(kProgramLimitS) + " " + BinDir() + "/" +
                          program + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  ProgramRun run{WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
  if (run.code == 124 || run.code == 137) {
    run.err += "\n[test support] " + program + " " + args + ": still running after " +
               std::to_string(kProgramLimitS) + " s; killed\n";
  }
  return run;
}

/// A trajlib-server child process. Stop() sends a signal and returns the exit code.
class ServerProcess {
 public:
  /// `extra`: more trajlib-server flags.
  ServerProcess(std::string store, uint32_t domain, std::string log,
                std::vector<std::string> extra = {})
      : store_(std::move(store)), domain_(domain), log_(std::move(log)), extra_(std::move(extra)) {}
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;
  ~ServerProcess() {
    if (pid_ > 0) Stop(SIGKILL);
  }

  bool Start() {
    UseLoopbackProfile();
    std::vector<std::string> args = {
        BinDir() + "/trajlib-server", "--store",     store_, "--domain",
        std::to_string(domain_),      "--log-level", "debug"};
    args.insert(args.end(), extra_.begin(), extra_.end());
    pid_ = Spawn(args, log_);
    return pid_ > 0;
  }

  /// Sends `sig` and waits; returns the exit status (128 + signal if killed by one).
  int Stop(int sig = SIGTERM) {
    Signal(sig);
    return Wait();
  }
  void Signal(int sig) {
    if (pid_ > 0) kill(pid_, sig);
  }
  /// Waits for the process to end; returns its exit status as Stop does. One that has not ended
  /// kStopLimitS after the call is killed (SIGKILL; 137), saying so on stderr: a server that
  /// hangs at its stop fails the test naming it instead of running into ctest's limit.
  int Wait() {
    if (pid_ <= 0) return -1;
    int status = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(kStopLimitS);
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() >= deadline) {
        std::fprintf(stderr,
                     "[test support] trajlib-server (pid %d, log %s) still running %d s "
                     "after it was told to stop; killed\n",
                     static_cast<int>(pid_), log_.c_str(), kStopLimitS);
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  /// How long Wait waits for the process (s).
  static constexpr int kStopLimitS = 120;

  bool running() const { return pid_ > 0 && waitpid(pid_, nullptr, WNOHANG) == 0; }
  /// The process id while it runs (-1 before Start and after Stop or Wait).
  pid_t pid() const { return pid_; }

 private:
  std::string store_;
  uint32_t domain_;
  std::string log_;
  std::vector<std::string> extra_;
  pid_t pid_ = -1;
};

}  // namespace trajlib::testing
