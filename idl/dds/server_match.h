// Which trajlib server an RpcClient talks to, and the check that it talks to one only.
#pragma once

#include <dds/dds.h>

#include <string>
#include <vector>

#include "idl/dds/server_announce.h"
#include "idl/status.h"

namespace trajlib::dds {

/// The one server (DDS participant) an RpcClient's endpoints are matched with.
///
/// A client that heard two servers on its domain would take each reply from whichever answered
/// first, and mix libraries of two stores. So: when the client has matched (Connected), its
/// request writer's readers, its reply reader's writers and the servers announced as going on
/// (ServerDirectory) must all be one participant; and every reply must come from a writer of that
/// participant (FromServer, one comparison of the writer's handle with the last one's on the way).
/// Otherwise the check fails with kFailedPrecondition naming both servers (their store and host,
/// from their announcements), and keeps failing (conflict()).
///
/// Not a conflict:
/// - a server that was restarted: the old participant has left (or, killed on this host, its
///   announcement names a process that is gone, MayBeAlive) when the new one answers;
/// - servers that both announce shared_store (started for one shared store);
/// - a participant whose announcement names a process that is gone (a server killed on this
///   host whose DDS lease has not run out yet).
/// A participant without an announcement (a stand-in server of another DDS stack or a test)
/// counts as one server; Connected waits a little for the announcements of the participants it
/// has matched before it decides (WaitToHear).
///
/// Thread-compatible: used by its RpcClient's calling thread only.
class ServerMatch {
 public:
  /// `directory` (may be null: no names, no shared stores, no gone processes) must outlive this
  /// object. `service` names the topic in errors, e.g. "trajlib/status/request".
  ServerMatch(const ServerDirectory* directory, const char* service)
      : directory_(directory), service_(service) {}

  /// How long Connected waits for announcements it has not heard (ms): discovery of a
  /// participant's endpoints and of its announcement arrive within milliseconds of each other
  /// on one host; a second suffices on a LAN.
  static constexpr int kAnnouncementWaitMs = 1000;
  /// The same when one participant has matched (ms): its announcement usually arrives with its
  /// endpoints, and the announcements of servers discovered with it come with it; a stand-in
  /// server that makes none costs this once per endpoint.
  static constexpr int kOwnAnnouncementWaitMs = 200;
  /// The first Connected of a directory waits until no announcement has been new for this long
  /// (ms; ServerDirectory::AwaitSettled): once per client process, so that a one-shot command
  /// has heard every server of the domain before its first call. Another server's answer to a
  /// new participant came 6-51 ms after the first's (the servers' own discovery, measured for
  /// ServerOptions::kListenFor); 150 ms covers it on a loaded host.
  static constexpr int kSettleMs = 150;

  /// After `request_writer` and `reply_reader` have matched a server: Ok when their matched
  /// endpoints belong to one participant (or only to servers with shared stores), which becomes
  /// the server; else kFailedPrecondition (also kept as conflict()).
  Status Connected(dds_entity_t request_writer, dds_entity_t reply_reader);

  /// For each reply taken by `reply_reader` from the writer `writer` (its sample info's
  /// publication_handle): true when it comes from the server. A reply from another participant
  /// while the server is still there is a conflict: false, conflict() says which servers.
  /// No allocation and one comparison when the writer is the last reply's.
  bool FromServer(dds_entity_t reply_reader, dds_instance_handle_t writer) {
    if (writer == last_writer_) [[likely]]
      return true;
    return FromNewWriter(reply_reader, writer);
  }

  /// Ok until a conflict was found; then the kFailedPrecondition naming both servers.
  const Status& conflict() const { return conflict_; }

 private:
  bool FromNewWriter(dds_entity_t reply_reader, dds_instance_handle_t writer);
  /// The participants owning the endpoints `request_writer` and `reply_reader` have matched,
  /// those announced as gone left out, each once.
  std::vector<dds_guid_t> MatchedParticipants(dds_entity_t request_writer,
                                              dds_entity_t reply_reader) const;
  /// MatchedParticipants, and the participants of the servers announced as going on whose
  /// endpoints have not matched (yet): a server discovered a little later than the first.
  std::vector<dds_guid_t> ServingParticipants(dds_entity_t request_writer,
                                              dds_entity_t reply_reader) const;
  bool Gone(const dds_guid_t& participant) const;
  bool Shared(const dds_guid_t& participant) const;
  std::string Name(const dds_guid_t& participant) const;
  Status Conflict(const std::vector<dds_guid_t>& participants);
  /// Waits until the announcements of all of `participants` have been heard (at once when they
  /// have: the usual case), up to kAnnouncementWaitMs, or kOwnAnnouncementWaitMs for one.
  void WaitToHear(const std::vector<dds_guid_t>& participants) const;

  /// Reply writers seen to belong to the server (or to servers of its shared store) at most.
  static constexpr size_t kMaxAccepted = 16;

  const ServerDirectory* directory_;
  const char* service_;
  bool has_server_ = false;
  dds_guid_t server_{};
  dds_instance_handle_t last_writer_ = 0;
  dds_entity_t request_writer_ = 0;
  std::vector<dds_instance_handle_t> accepted_;  // the server's reply writers seen so far
  Status conflict_;
};

}  // namespace trajlib::dds
