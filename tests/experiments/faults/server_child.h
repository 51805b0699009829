// A trajlib-server child process that a fault experiment kills, restarts and starves: on a
// store path the experiment chooses (kept across restarts), on one DDS domain.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "idl/status.h"

namespace trajlib::faults {

/// Not copyable. Each Start() spawns build/bin/trajlib-server (beside the running executable)
/// with --exit-with-parent, its output appended to `log`; the destructor kills a running one.
class ServerChild {
 public:
  ServerChild(std::string store, uint32_t domain, std::string log,
              std::vector<std::string> extra = {})
      : store_(std::move(store)), domain_(domain), log_(std::move(log)), extra_(std::move(extra)) {}
  ServerChild(const ServerChild&) = delete;
  ServerChild& operator=(const ServerChild&) = delete;
  ~ServerChild();

  /// Spawns the server and waits (up to `within`) until it answers a status request; returns
  /// the time from the spawn to that answer. kUnavailable when it exits first or never answers.
  /// `file_size_limit` > 0: the server may write files of at most that many bytes
  /// (RLIMIT_FSIZE; a larger write fails with EFBIG instead of killing it).
  StatusOr<std::chrono::duration<double>> Start(
      std::chrono::seconds within = std::chrono::seconds(20), uint64_t file_size_limit = 0);
  /// Spawns the server without waiting for it.
  Status Spawn(uint64_t file_size_limit = 0);
  /// SIGKILL, then waits for the process to be gone.
  void Kill();
  /// SIGTERM, then waits; returns the exit status (128 + signal when a signal ended it).
  int Terminate();
  bool running() const;
  pid_t pid() const { return pid_; }
  const std::string& store() const { return store_; }
  uint32_t domain() const { return domain_; }
  /// A client on the server's domain (options.domain is set here).
  StatusOr<std::unique_ptr<client::Client>> Connect(client::ClientOptions options) const;
  /// One whose calls (growth too) have `call_timeout` as their deadline.
  StatusOr<std::unique_ptr<client::Client>> Connect(std::chrono::nanoseconds call_timeout) const;

 private:
  int Wait();

  std::string store_;
  uint32_t domain_;
  std::string log_;
  std::vector<std::string> extra_;
  pid_t pid_ = -1;
};

/// What an offline look at a store file found (the server must not be running on it).
struct StoreCheck {
  bool integrity_ok = false;  ///< PRAGMA integrity_check answered "ok"
  std::string integrity;      ///< its first line otherwise
  uint64_t damaged = 0;       ///< records whose checksum fails (Store::Verify)
  uint64_t libraries = 0;
  uint64_t trajectories = 0;
};

/// Opens `path` read-write (so that SQLite recovers a WAL a killed server left, as the next
/// server would), runs PRAGMA integrity_check, then Verify on it. kIo / kDataLoss when it
/// cannot be opened at all.
StatusOr<StoreCheck> CheckStoreFile(const std::string& path);

}  // namespace trajlib::faults
