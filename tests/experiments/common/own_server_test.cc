// Tests of the experiments' domain reservation (tests/experiments/common/own_server.h): concurrent
// experiments never share a DDS domain.
#include "tests/experiments/common/own_server.h"

#include <gtest/gtest.h>

#include <memory>
#include <set>
#include <vector>

namespace trajlib::client {
namespace {

TEST(OwnServerDomain, ConcurrentReservationsDifferAndAFreedDomainIsFreeAgain) {
  auto a = std::make_unique<OwnServer>();
  OwnServer b;
  const StatusOr<uint32_t> da = a->ReserveDomain();
  const StatusOr<uint32_t> db = b.ReserveDomain();
  ASSERT_TRUE(da.ok()) << da.status().ToString();
  ASSERT_TRUE(db.ok()) << db.status().ToString();
  EXPECT_NE(*da, *db);
  for (uint32_t d : {*da, *db}) {
    EXPECT_GE(d, 201u);
    EXPECT_LE(d, 218u);
  }
  const uint32_t freed = *da;
  a.reset();  // its lock goes with it
  OwnServer c;
  const StatusOr<uint32_t> dc = c.ReserveDomain();
  ASSERT_TRUE(dc.ok()) << dc.status().ToString();
  EXPECT_NE(*dc, *db);
  EXPECT_EQ(*dc, freed);  // the first free one from the same start
}

TEST(OwnServerDomain, WhenAllAreHeldTheNextIsRefusedWithAReason) {
  std::vector<std::unique_ptr<OwnServer>> held;
  std::set<uint32_t> domains;
  for (int i = 0; i < 19; ++i) {
    auto s = std::make_unique<OwnServer>();
    const StatusOr<uint32_t> d = s->ReserveDomain();
    if (!d.ok()) {
      EXPECT_EQ(d.status().code(), StatusCode::kUnavailable);
      EXPECT_NE(d.status().message().find("201-218"), std::string::npos) << d.status().message();
      break;
    }
    EXPECT_TRUE(domains.insert(*d).second) << "domain " << *d << " handed out twice";
    held.push_back(std::move(s));
  }
  EXPECT_LE(held.size(), 18u);  // other experiments on this machine may hold some
}

}  // namespace
}  // namespace trajlib::client
