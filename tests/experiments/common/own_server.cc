// A trajlib-server child process (see own_server.h).
#include "tests/experiments/common/own_server.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "clients/common/client.h"
#include "idl/dds/participant.h"

extern char** environ;

namespace trajlib::client {

Status OwnServer::Start(const std::string& tag, uint32_t domain,
                        const std::vector<std::string>& extra) {
  std::string pattern = "/tmp/" + tag + "-XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) {
    return Status::Unavailable("cannot make a temporary directory " + pattern);
  }
  dir_ = pattern;
  const std::string exe =
      std::filesystem::read_symlink("/proc/self/exe").parent_path() / "trajlib-server";
  const std::string store = dir_ + "/store.db";
  log_ = dir_ + "/server.log";
  std::vector<std::string> args = {
      exe, "--store", store, "--domain", std::to_string(domain), "--exit-with-parent"};
  args.insert(args.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  const int rc = posix_spawn(&pid_, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    pid_ = -1;
    return Status::Unavailable("cannot start " + exe);
  }
  return Status::Ok();
}

Status OwnServer::Exited() {
  if (!exit_.ok()) return exit_;
  if (pid_ <= 0) return Status::Unavailable("trajlib-server was not started");
  int wstatus = 0;
  const pid_t r = waitpid(pid_, &wstatus, WNOHANG);
  if (r == 0 || (r < 0 && errno != ECHILD)) return Status::Ok();
  pid_ = -1;
  std::string how = r < 0                  ? "(its status was not kept)"
                    : WIFEXITED(wstatus)   ? "with status " + std::to_string(WEXITSTATUS(wstatus))
                    : WIFSIGNALED(wstatus) ? "on signal " + std::to_string(WTERMSIG(wstatus))
                                           : "";
  std::ifstream in(log_);
  std::string line, last;
  while (std::getline(in, line)) {
    // CLI11 ends a refused flag's message with this hint, which names nothing.
    if (!line.empty() && line.rfind("Run with --help", 0) != 0) last = line;
  }
  exit_ = Status::Unavailable("the experiment's trajlib-server exited " + how +
                              (last.empty() ? "" : ": " + last));
  return exit_;
}

OwnServer::~OwnServer() {
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
  }
  if (!dir_.empty()) {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  if (lock_fd_ >= 0) close(lock_fd_);  // after the server has gone: then the domain is free
}

StatusOr<uint32_t> OwnServer::ReserveDomain() {
  constexpr uint32_t kFirst = 201, kCount = 18;
  if (lock_fd_ >= 0) close(lock_fd_);
  lock_fd_ = -1;
  const uint32_t offset = static_cast<uint32_t>(getpid()) % kCount;
  for (uint32_t k = 0; k < kCount; ++k) {
    const uint32_t domain = kFirst + (offset + k) % kCount;
    const std::string path = "/tmp/trajlib-experiment-domain-" + std::to_string(domain) + ".lock";
    const int fd = open(path.c_str(), O_RDONLY | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) {
      lock_fd_ = fd;
      return domain;
    }
    close(fd);
  }
  return Status::Unavailable(
      "all 18 experiment DDS domains (201-218) are held by other experiments on this machine; "
      "wait for one, or name a running server with --domain");
}

void UseLoopbackProfileIfUnset() {
  if (std::getenv("CYCLONEDDS_URI") != nullptr) return;
  const std::filesystem::path profile =
      std::filesystem::read_symlink("/proc/self/exe").parent_path().parent_path().parent_path() /
      "deploy/cyclonedds-loopback.xml";
  if (std::filesystem::exists(profile)) (void)dds::UseConfigFile(profile.string());
}

StatusOr<std::unique_ptr<Client>> ConnectOrStart(int64_t domain, const std::string& tag,
                                                 OwnServer* own,
                                                 const std::vector<std::string>& server_flags) {
  UseLoopbackProfileIfUnset();
  ClientOptions options;
  if (domain >= 0) {
    if (!server_flags.empty()) {
      return Status::InvalidArgument(
          "server flags are for the experiment's own server; the one on --domain runs with its "
          "own");
    }
    options.domain = static_cast<uint32_t>(domain);
  } else {
    TRAJLIB_ASSIGN_OR_RETURN(options.domain, own->ReserveDomain());
    TRAJLIB_RETURN_IF_ERROR(own->Start(tag, options.domain, server_flags));
    // Wait for it in short steps, so that a server that exits at once (a refused flag) is
    // reported with its reason rather than as a server that never answered.
    options.connect_timeout = std::chrono::milliseconds(250);
    options.call_timeout = std::chrono::seconds(1);
    TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<Client> probe, Client::Connect(options));
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    for (;;) {
      TRAJLIB_RETURN_IF_ERROR(own->Exited());
      const auto asked = std::chrono::steady_clock::now();
      auto status = probe->GetStatus();
      if (status.ok()) break;
      if (std::chrono::steady_clock::now() > until) return status.status();
      // A call that fails at once (not by waiting) must not make this loop spin.
      if (std::chrono::steady_clock::now() - asked < std::chrono::milliseconds(50)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
    options.connect_timeout = ClientOptions{}.connect_timeout;
    options.call_timeout = ClientOptions{}.call_timeout;
  }
  return Client::Connect(options);
}

}  // namespace trajlib::client
