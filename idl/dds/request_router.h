// Which of several servers sharing a DDS domain answers a client: each request reaches every
// server, and each server answers only the clients it owns.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace trajlib::dds {

/// Rendezvous (highest-random-weight) hashing of a request's client_id over the live servers'
/// ids: every server that sees the same servers picks the same owner for a client, with no
/// coordination, and when a server goes only its clients move (each to the server that ranked
/// second for it); when one joins, only the clients it ranks first for move to it.
///
/// Thread-safety: Mine may be called from any thread at any time, concurrently with SetServers
/// (a lock-free read of an immutable list on the policy hot path, allocation-free); SetServers
/// from one thread at a time.
class RequestRouter {
 public:
  /// `self`: this server's id (ServerAnnounce.server_id), non-zero. Until SetServers, it is the
  /// only server: it owns every client.
  explicit RequestRouter(uint64_t self);
  RequestRouter(const RequestRouter&) = delete;
  RequestRouter& operator=(const RequestRouter&) = delete;

  /// The servers now serving the domain (this one is added when missing; duplicates and zeros
  /// are dropped).
  void SetServers(std::vector<uint64_t> ids);
  /// The servers as last set, sorted, this one among them.
  std::vector<uint64_t> Servers() const;

  /// Whether this server answers `client`.
  bool Mine(uint64_t client) const { return Owner(client, *servers_.load()) == self_; }

  /// The owner of `client` among `servers` (0 when there are none).
  static uint64_t Owner(uint64_t client, const std::vector<uint64_t>& servers);

 private:
  const uint64_t self_;
  std::atomic<std::shared_ptr<const std::vector<uint64_t>>> servers_;
};

}  // namespace trajlib::dds
