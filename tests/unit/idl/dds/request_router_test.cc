// Tests of idl/dds/request_router.h: rendezvous hashing of clients over the servers of a domain.
#include "idl/dds/request_router.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <random>
#include <vector>

namespace trajlib::dds {
namespace {

std::vector<uint64_t> Clients(int n) {
  std::mt19937_64 rng(5);
  std::vector<uint64_t> ids(static_cast<size_t>(n));
  for (uint64_t& id : ids) id = rng() | 1;
  return ids;
}

TEST(RequestRouterTest, AloneItOwnsEveryClient) {
  RequestRouter router(42);
  for (uint64_t c : Clients(100)) EXPECT_TRUE(router.Mine(c));
  router.SetServers({});
  EXPECT_EQ(router.Servers(), std::vector<uint64_t>{42});
  for (uint64_t c : Clients(100)) EXPECT_TRUE(router.Mine(c));
}

TEST(RequestRouterTest, ServersThatSeeTheSameServersGiveEachClientToExactlyOne) {
  const std::vector<uint64_t> ids = {0x1111, 0x2222222222, 0x9999999999999999};
  std::vector<std::unique_ptr<RequestRouter>> routers;
  for (uint64_t id : ids) {
    routers.push_back(std::make_unique<RequestRouter>(id));
    // Each sees the others in its own order, with itself left out or repeated.
    routers.back()->SetServers({ids[2], ids[0], ids[1], ids[0]});
  }
  std::map<uint64_t, int> owned;
  for (uint64_t c : Clients(3000)) {
    int owners = 0;
    for (size_t k = 0; k < routers.size(); ++k) {
      if (routers[k]->Mine(c)) {
        ++owners;
        ++owned[ids[k]];
        EXPECT_EQ(RequestRouter::Owner(c, routers[k]->Servers()), ids[k]);
      }
    }
    EXPECT_EQ(owners, 1) << c;
  }
  // Spread: each server gets about a third.
  for (uint64_t id : ids) {
    EXPECT_GT(owned[id], 800) << id;
    EXPECT_LT(owned[id], 1200) << id;
  }
}

TEST(RequestRouterTest, WhenAServerGoesOnlyItsClientsMove) {
  const std::vector<uint64_t> three = {7, 8, 9};
  const std::vector<uint64_t> two = {7, 9};
  int moved = 0;
  for (uint64_t c : Clients(2000)) {
    const uint64_t before = RequestRouter::Owner(c, three);
    const uint64_t after = RequestRouter::Owner(c, two);
    if (before != 8) {
      EXPECT_EQ(after, before) << c;
    } else {
      EXPECT_NE(after, 8u);
      ++moved;
    }
  }
  EXPECT_GT(moved, 400);  // about a third had 8
  EXPECT_EQ(RequestRouter::Owner(1, {}), 0u);
}

}  // namespace
}  // namespace trajlib::dds
