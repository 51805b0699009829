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

namespace trajlib::client {
namespace {

using namespace std::chrono_literals;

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
