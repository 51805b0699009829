// Servers announcing themselves on trajlib/servers (trajlib.idl ServerAnnounce): the writer a
// trajlib-server keeps, and the reader its clients and other servers list them with.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/status.h"

namespace trajlib::dds {

/// The topic every trajlib-server announces itself on.
inline constexpr const char* kServersTopic = "trajlib/servers";

/// One server's announcement (the fields of trajlib.idl ServerAnnounce).
struct ServerInfo {
  uint64_t id = 0;            ///< random per server process, non-zero
  dds_guid_t participant{};   ///< its DDS participant
  std::string store;          ///< absolute path of its store on its host
  std::string host;           ///< host name
  int32_t pid = 0;            ///< process id on that host
  std::string process;        ///< boot id, pid namespace and start time (see ThisProcess)
  std::string version;        ///< e.g. "trajlib 0.1.0"
  int64_t started_at_ns = 0;  ///< wall clock, ns since the Unix epoch
  bool shared_store = false;  ///< started for a store shared with other servers
  bool listening = false;     ///< still listening for other servers before it goes on
};

/// "store '/var/lib/trajlib/trajlib.db' on host 'robot1' (pid 4242)".
std::string DescribeServer(const ServerInfo& server);

/// A ServerInfo with this process's host, pid and `process` ("<boot id> <pid namespace> <start
/// time in clock ticks>", empty parts when /proc does not tell) and started_at_ns now; the other
/// fields are left to the caller.
ServerInfo ThisProcess();

/// False only when `server` ran on this kernel (same boot id) in this process's pid namespace and
/// its process is gone (no such pid, or a pid reused by a process started at another time).
/// True when this cannot be told: another host, another pid namespace, an empty `process`. So a
/// server that was killed on this host is not waited for until its DDS lease runs out (60 s on
/// the loopback profile); elsewhere the lease decides.
bool MayBeAlive(const ServerInfo& server);

/// Whether two participant GUIDs are the same.
bool SameParticipant(const dds_guid_t& a, const dds_guid_t& b);

/// A server's announcement: written at Create, rewritten by Update, disposed when this object is
/// deleted (or, when the process dies, by the lease of its participant).
///
/// Thread-compatible.
class ServerAnnouncer {
 public:
  ServerAnnouncer(const ServerAnnouncer&) = delete;
  ServerAnnouncer& operator=(const ServerAnnouncer&) = delete;
  ~ServerAnnouncer() = default;

  /// Announces `info` on `participant`; its `participant` field is set to that participant's
  /// GUID here. A DDS error naming the call when the topic or writer cannot be created.
  static StatusOr<std::unique_ptr<ServerAnnouncer>> Create(dds_entity_t participant,
                                                           const ServerInfo& info);
  /// Writes `info` again (its id and participant as announced).
  Status Update(const ServerInfo& info);
  const ServerInfo& info() const { return info_; }

 private:
  ServerAnnouncer() = default;
  ServerInfo info_;
  Entity topic_;
  Entity writer_;
};

/// The servers announced on one participant's domain, as this participant has heard them.
///
/// Thread-safety: every method may be called from any thread (each is one or a few DDS reads).
class ServerDirectory {
 public:
  ServerDirectory(const ServerDirectory&) = delete;
  ServerDirectory& operator=(const ServerDirectory&) = delete;
  ~ServerDirectory() = default;

  /// Creates the trajlib/servers reader on `participant`. Announcements arrive as DDS discovers
  /// their servers (within tens of milliseconds on one host).
  static StatusOr<std::unique_ptr<ServerDirectory>> Create(dds_entity_t participant);

  /// Every server whose announcement is ALIVE and which MayBeAlive, by id ascending.
  StatusOr<std::vector<ServerInfo>> Servers() const;

  /// What has been heard of the server on the DDS participant `guid`.
  enum class Heard {
    kNothing,  ///< no ALIVE announcement from that participant (yet)
    kGone,     ///< an ALIVE announcement of a process that is gone (MayBeAlive false)
    kAlive,    ///< an ALIVE announcement of a server that may be running
  };
  /// As above; `*info` is set to the announcement unless kNothing. Besides this directory's
  /// own announcements, those the process's other directories have heard count: a participant
  /// created after a server died still matches that server's endpoints (Cyclone shares
  /// discovery within a process) but cannot receive its announcement any more.
  Heard ByParticipant(const dds_guid_t& guid, ServerInfo* info) const;
  /// The first time (per directory) blocks until no announcement has been new for `quiet_ms`,
  /// at most `max_ms`; later calls return at once. The servers of a domain answer a new
  /// participant's discovery at about the same time: a client that waits for this before it
  /// decides whom it talks to has heard the others too, also on a loaded host.
  void AwaitSettled(int quiet_ms, int max_ms) const;

  /// Blocks until an announcement arrives or one goes NOT_ALIVE, or until `deadline`
  /// (dds_time()'s clock). Ok either way; a DDS error naming the call.
  Status WaitForNews(dds_time_t deadline) const;

 private:
  ServerDirectory() = default;
  /// The ALIVE announcements, gone processes included.
  StatusOr<std::vector<ServerInfo>> Announced() const;
  Entity topic_;
  Entity reader_;
  Entity news_;  // a read condition: samples not yet read
  mutable std::mutex settle_mu_;
  mutable bool settled_ = false;  // AwaitSettled has waited
};

}  // namespace trajlib::dds
