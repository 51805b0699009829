// Rendezvous hashing of clients over servers (see request_router.h).
#include "idl/dds/request_router.h"

#include <algorithm>
#include <utility>

namespace trajlib::dds {
namespace {

// splitmix64's finaliser: a bijection of 64-bit values that mixes every bit into every other.
uint64_t Mix(uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9u;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebu;
  x ^= x >> 31;
  return x;
}

}  // namespace

RequestRouter::RequestRouter(uint64_t self)
    : self_(self), servers_(std::make_shared<const std::vector<uint64_t>>(1, self)) {}

void RequestRouter::SetServers(std::vector<uint64_t> ids) {
  ids.push_back(self_);
  std::erase(ids, uint64_t{0});
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  servers_.store(std::make_shared<const std::vector<uint64_t>>(std::move(ids)));
}

std::vector<uint64_t> RequestRouter::Servers() const { return *servers_.load(); }

uint64_t RequestRouter::Owner(uint64_t client, const std::vector<uint64_t>& servers) {
  uint64_t owner = 0, best = 0;
  for (uint64_t s : servers) {
    const uint64_t weight = Mix(client ^ Mix(s));
    // Ties (practically never) go to the larger id, the same on every server.
    if (owner == 0 || weight > best || (weight == best && s > owner)) {
      owner = s;
      best = weight;
    }
  }
  return owner;
}

}  // namespace trajlib::dds
