// Tests of the typed client (clients/common/client.h) against a stand-in server in this process.
#include "clients/common/client.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "idl/dds/participant.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"
#include "idl/dds/services.h"
#include "tests/support/dds_env.h"
#include "tests/unit/clients/common/count_allocations.h"

namespace trajlib::client {
namespace {

using namespace std::chrono_literals;

// A robot's control loop queries the policy every period: the query into a caller's result
// makes no operator new allocation once warm. (The samples' sequences are dds_alloc'ed, which
// this count does not see; that they are reused is AssignSequence's rule, and Cyclone's write
// path allocates the serialised request with malloc whatever trajlib does.)
TEST(ClientTest, APolicyQueryIntoAResultAllocatesNothingOnceWarm) {
  trajlib::testing::UseLoopbackProfile();
  const uint32_t domain = trajlib::testing::PrivateDomainId();
  auto participant = dds::CreateParticipant(domain);
  ASSERT_TRUE(participant.ok()) << participant.status().ToString();
  auto server = dds::RpcServer<dds::PolicyService>::Create(
      participant->get(), dds::RpcServer<dds::PolicyService>::Mode::kInline,
      [](const trajlib_PolicyRequest& req, trajlib_PolicyReply* rep) {
        const double action[2] = {req.state._buffer[0], -req.state._buffer[1]};
        dds::AssignSequence(rep->action, action, 2);
        rep->segment = 7;
        rep->distance = 0.5;
        dds::SetReplyStatus(rep, Status::Ok());
      });
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  ClientOptions options;
  options.domain = domain;
  auto client = Client::Connect(options);
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  PolicyResult result;
  double state[4] = {0.1, 0.2, 0.0, 0.0};
  for (int i = 0; i < 3; ++i) {  // warm: endpoints, samples, the action's storage
    ASSERT_TRUE((*client)->Query("lib", state, &result).ok());
  }
  const uint64_t before = trajlib::testing::AllocationsOnThisThread();
  for (int i = 0; i < 100; ++i) {
    state[0] = 0.001 * i;
    const Status st = (*client)->Query("lib", state, &result);
    ASSERT_TRUE(st.ok()) << st.ToString();
    ASSERT_EQ(result.action.size(), 2u);
    ASSERT_EQ(result.action[0], state[0]);
  }
  EXPECT_EQ(trajlib::testing::AllocationsOnThisThread() - before, 0u);
  EXPECT_EQ(result.action[1], -0.2);
  EXPECT_EQ(result.segment, 7u);
  // The overload that returns its result allocates it (the reference for this count).
  const uint64_t before_returning = trajlib::testing::AllocationsOnThisThread();
  ASSERT_TRUE((*client)->Query("lib", state).ok());
  EXPECT_GT(trajlib::testing::AllocationsOnThisThread() - before_returning, 0u);
}

// A library call the server takes a while over (an import or export of tens of MB takes
// seconds) is not sent again meanwhile: the copy would be dropped by the server, but only after
// crossing over and being held. The first attempt of a bulk call waits half its deadline.
TEST(ClientTest, ASlowLibraryCallIsNotSentAgainWhileTheServerWorks) {
  trajlib::testing::UseLoopbackProfile();
  const uint32_t domain = trajlib::testing::PrivateDomainId();
  auto participant = dds::CreateParticipant(domain);
  ASSERT_TRUE(participant.ok()) << participant.status().ToString();
  std::atomic<int> handled{0};
  auto server = dds::RpcServer<dds::LibraryService>::Create(
      participant->get(), dds::RpcServer<dds::LibraryService>::Mode::kWorker,
      [&](const trajlib_LibraryRequest&, trajlib_LibraryReply* rep) {
        ++handled;
        std::this_thread::sleep_for(1200ms);  // past the 500 ms first attempt of other calls
        records::LibrarySummary summary;
        summary.mutable_library()->set_name("slow");
        rep->version = 1;
        if (!dds::SetPayload(summary, &rep->payload).ok()) std::abort();
        dds::SetReplyStatus(rep, Status::Ok());
      },
      2);
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  ClientOptions options;
  options.domain = domain;
  auto client = Client::Connect(options);
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  auto summary = (*client)->GetLibrary("slow");
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->library().name(), "slow");
  EXPECT_EQ(handled.load(), 1);
  EXPECT_EQ((*server)->duplicates(), 0u);  // no copy of the request arrived while in hand
}

}  // namespace
}  // namespace trajlib::client
