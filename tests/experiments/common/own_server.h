// A trajlib-server child process on a temporary store, for experiment programs that bring
// their own server (exp-maze-learning, exp-dog-table31).
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "idl/status.h"

namespace trajlib::client {

/// Starts build/bin/trajlib-server (beside the running executable) on a fresh store in a
/// temporary directory; on destruction stops it (SIGTERM, then waits) and removes the directory.
/// The server runs with --exit-with-parent, so that it stops too when this process is killed.
/// Its log goes to log_path(). Not copyable.
class OwnServer {
 public:
  OwnServer() = default;
  OwnServer(const OwnServer&) = delete;
  OwnServer& operator=(const OwnServer&) = delete;
  ~OwnServer();

  /// `tag` names the temporary directory (/tmp/<tag>-XXXXXX); `extra` are more server flags.
  /// kUnavailable when the directory or the process cannot be made.
  Status Start(const std::string& tag, uint32_t domain, const std::vector<std::string>& extra = {});
  const std::string& log_path() const { return log_; }
  /// The server's process id; -1 before Start.
  pid_t pid() const { return pid_; }
  /// Ok while the server runs; once it has exited, kUnavailable with its exit status and the
  /// last line of its log (what a server refusing its flags printed), on this and every later
  /// call.
  Status Exited();

  /// A DDS domain for the server that no other experiment on this machine holds: one of
  /// 201..218 (tests use 1..200, the demo 220), the first free from 201 + pid % 18 on, held by
  /// an exclusive lock on /tmp/trajlib-experiment-domain-<N>.lock until this object goes.
  /// (Two experiments' servers on one domain would answer each other's clients.)
  /// kUnavailable when all 18 are held.
  StatusOr<uint32_t> ReserveDomain();

 private:
  pid_t pid_ = -1;
  Status exit_;  // what Exited() found once the server had gone
  int lock_fd_ = -1;
  std::string dir_;
  std::string log_;
};

/// Unless CYCLONEDDS_URI is set, points Cyclone at deploy/cyclonedds-loopback.xml of the source
/// tree the running executable was built in (build/bin/<exe>), when that file exists.
void UseLoopbackProfileIfUnset();

class Client;

/// What an experiment program does to find its server: with `domain` >= 0 it connects to the
/// server running there; otherwise it starts `own` (tagged `tag`) on own->ReserveDomain() and
/// connects to that, with `server_flags` (kInvalidArgument with a `domain`), once it answers;
/// a server that exits first (a flag it refuses) gives its reason (OwnServer::Exited). Uses
/// the loopback profile unless CYCLONEDDS_URI is set.
StatusOr<std::unique_ptr<Client>> ConnectOrStart(int64_t domain, const std::string& tag,
                                                 OwnServer* own,
                                                 const std::vector<std::string>& server_flags = {});

}  // namespace trajlib::client
