// Tests of the request/reply layer over real Cyclone DDS, in one process on a private domain.
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "idl/dds/participant.h"
#include "idl/dds/qos.h"
#include "idl/dds/reply_routes.h"
#include "idl/dds/request_budget.h"
#include "idl/dds/request_router.h"
#include "idl/dds/rpc_client.h"
#include "idl/dds/rpc_faults.h"
#include "idl/dds/rpc_server.h"
#include "idl/dds/services.h"
#include "idl/dds/thread_priority.h"
#include "tests/support/dds_env.h"

namespace trajlib::dds {
namespace {

using namespace std::chrono_literals;

/// A policy server on `participant` that answers every request OK, from its listener.
StatusOr<std::unique_ptr<RpcServer<PolicyService>>> OkPolicyServer(dds_entity_t participant) {
  return RpcServer<PolicyService>::Create(
      participant, RpcServer<PolicyService>::Mode::kInline,
      [](const trajlib_PolicyRequest&, trajlib_PolicyReply* rep) {
        SetReplyStatus(rep, Status::Ok());
      });
}

class RpcTest : public ::testing::Test {
 protected:
  void SetUp() override {
    trajlib::testing::UseLoopbackProfile();
    auto p = CreateParticipant(trajlib::testing::PrivateDomainId());
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    server_participant_ = std::move(p).value();
    auto q = CreateParticipant(trajlib::testing::PrivateDomainId());
    ASSERT_TRUE(q.ok()) << q.status().ToString();
    client_participant_ = std::move(q).value();
  }
  /// `n` status clients on the client participant, each matched with the server.
  void ConnectStatusClients(int n, std::vector<std::unique_ptr<RpcClient<StatusService>>>* out) {
    for (int k = 0; k < n; ++k) {
      auto c = RpcClient<StatusService>::Create(client_participant_.get());
      ASSERT_TRUE(c.ok());
      ASSERT_TRUE((*c)->WaitForServer(5s).ok());
      out->push_back(std::move(c).value());
    }
  }

  /// One status call from a fresh client on the client participant, once it matched a server.
  void CallStatus(trajlib_StatusReply* rep) {
    auto client = RpcClient<StatusService>::Create(client_participant_.get());
    ASSERT_TRUE(client.ok()) << client.status().ToString();
    ASSERT_TRUE((*client)->WaitForServer(5s).ok());
    Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
    const Status s = (*client)->Call(req.get(), rep);
    ASSERT_TRUE(s.ok()) << s.ToString();
  }

  Entity server_participant_;
  Entity client_participant_;
};

int NiceOfThisThread() { return getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid))); }

TEST_F(RpcTest, CallGetsItsReply) {
  auto server = RpcServer<StatusService>::Create(
      server_participant_.get(), RpcServer<StatusService>::Mode::kWorker,
      [](const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
        SetReplyStatus(rep, Status::Ok());
        rep->libraries = 7;
        rep->uptime_s = 1.5;
      });
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  auto client = RpcClient<StatusService>::Create(client_participant_.get());
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  ASSERT_TRUE((*client)->WaitForServer(5s).ok());
  Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
  Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
  Status s = (*client)->Call(req.get(), rep.get());
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(rep->status, 0);
  EXPECT_EQ(rep->libraries, 7u);
  EXPECT_EQ(rep->client_id, (*client)->client_id());
  EXPECT_EQ(rep->request_id, req->request_id);
}

TEST_F(RpcTest, NoServerIsDeadlineExceeded) {
  auto client = RpcClient<StatusService>::Create(client_participant_.get());
  ASSERT_TRUE(client.ok());
  EXPECT_EQ((*client)->WaitForServer(200ms).code(), StatusCode::kDeadlineExceeded);
  Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
  Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
  CallOptions opts;
  opts.deadline = 300ms;
  opts.first_attempt = 50ms;
  EXPECT_EQ((*client)->Call(req.get(), rep.get(), opts).code(), StatusCode::kDeadlineExceeded);
  EXPECT_GE((*client)->retries(), 1u);
}

// Attempts double until max_attempt bounds them: 50 ms then every 100 ms sends about 7 copies
// in 700 ms; unbounded (50, 100, 200, 400 ms) only 3 resends fit.
TEST_F(RpcTest, MaxAttemptBoundsTheTimeBetweenResends) {
  Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
  Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
  CallOptions opts;
  opts.deadline = 700ms;
  opts.first_attempt = 50ms;
  auto doubling = RpcClient<StatusService>::Create(client_participant_.get());
  ASSERT_TRUE(doubling.ok());
  EXPECT_EQ((*doubling)->Call(req.get(), rep.get(), opts).code(), StatusCode::kDeadlineExceeded);
  EXPECT_LE((*doubling)->retries(), 3u);
  opts.max_attempt = 100ms;
  auto bounded = RpcClient<StatusService>::Create(client_participant_.get());
  ASSERT_TRUE(bounded.ok());
  EXPECT_EQ((*bounded)->Call(req.get(), rep.get(), opts).code(), StatusCode::kDeadlineExceeded);
  EXPECT_GE((*bounded)->retries(), 5u);  // 7 on time; a loaded machine may send one or two late
  EXPECT_LE((*bounded)->retries(), 7u);
}

// 16 clients call concurrently; each must get exactly its own replies, never another's.
TEST_F(RpcTest, RepliesReachOnlyTheirRequester) {
  auto server = RpcServer<PolicyService>::Create(
      server_participant_.get(), RpcServer<PolicyService>::Mode::kInline,
      [](const trajlib_PolicyRequest& req, trajlib_PolicyReply* rep) {
        SetReplyStatus(rep, Status::Ok());
        AssignSequence(rep->action, req.state._buffer, req.state._length);
        rep->segment = req.request_id;
        rep->distance = 0;
      });
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  constexpr int kClients = 16;
  constexpr int kCalls = 100;
  std::vector<std::unique_ptr<RpcClient<PolicyService>>> clients;
  for (int i = 0; i < kClients; ++i) {
    auto c = RpcClient<PolicyService>::Create(client_participant_.get());
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ASSERT_TRUE((*c)->WaitForServer(5s).ok());
    clients.push_back(std::move(c).value());
  }
  std::atomic<int> wrong{0};
  std::atomic<int> failed{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kClients; ++i) {
    threads.emplace_back([&, i] {
      Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
      Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
      for (int k = 0; k < kCalls; ++k) {
        const double state[2] = {static_cast<double>(i), static_cast<double>(k)};
        AssignSequence(req->state, state, 2);
        if (!clients[i]->Call(req.get(), rep.get()).ok()) {
          ++failed;
          continue;
        }
        if (rep->action._length != 2 || rep->action._buffer[0] != i ||
            rep->action._buffer[1] != k) {
          ++wrong;
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failed.load(), 0);
  EXPECT_EQ(wrong.load(), 0);
  for (auto& c : clients) {
    EXPECT_EQ(c->foreign_replies(), 0u);
    // Deliveries per client: its own replies only (plus, rarely, a late answer to a retry).
    EXPECT_EQ(c->replies_taken(), kCalls + c->stale_replies());
  }
}

// A retried mutation is applied once: the first attempt's reply is held back longer than the
// client's first attempt, so the client sends the request again. With one worker the retries
// queued behind the first attempt are answered from the reply cache; with two they are dropped
// while the first is in hand.
TEST_F(RpcTest, RetriedMutationIsAppliedOnce) {
  for (const size_t workers : {size_t{1}, size_t{2}}) {
    SCOPED_TRACE("workers " + std::to_string(workers));
    std::atomic<int> applied{0};
    auto server = RpcServer<FeedbackService>::Create(
        server_participant_.get(), RpcServer<FeedbackService>::Mode::kWorker,
        [&](const trajlib_FeedbackRequest&, trajlib_FeedbackReply* rep) {
          const int n = ++applied;
          std::this_thread::sleep_for(150ms);
          SetReplyStatus(rep, Status::Ok());
          rep->updated = static_cast<uint32_t>(n);
        },
        workers);
    ASSERT_TRUE(server.ok());
    auto client = RpcClient<FeedbackService>::Create(client_participant_.get());
    ASSERT_TRUE(client.ok());
    ASSERT_TRUE((*client)->WaitForServer(5s).ok());
    Sample<trajlib_FeedbackRequest> req(&trajlib_FeedbackRequest_desc);
    Sample<trajlib_FeedbackReply> rep(&trajlib_FeedbackReply_desc);
    CallOptions opts;
    opts.first_attempt = 20ms;
    ASSERT_TRUE((*client)->Call(req.get(), rep.get(), opts).ok());
    EXPECT_EQ(rep->updated, 1u);
    EXPECT_GE((*client)->retries(), 1u);
    // Let the duplicates that were queued behind the first attempt be answered from the cache.
    std::this_thread::sleep_for(300ms);
    EXPECT_EQ(applied.load(), 1);
    EXPECT_GE((*server)->duplicates(), 1u);
    // A new request is applied again.
    ASSERT_TRUE((*client)->Call(req.get(), rep.get()).ok());
    EXPECT_EQ(applied.load(), 2);
  }
}

// Counts the handler calls inside at once; each waits (up to `patience`) until two have been
// inside together.
struct Overlap {
  std::mutex mutex;
  std::condition_variable changed;
  int inside = 0;
  int most = 0;
  std::chrono::milliseconds patience{0};

  void Enter() {
    std::unique_lock<std::mutex> lock(mutex);
    most = std::max(most, ++inside);
    changed.notify_all();
    changed.wait_for(lock, patience, [this] { return most >= 2; });
    --inside;
  }
};

// Two clients' long jobs at once: with two workers both handlers run together; with one, the
// second waits for the first.
TEST_F(RpcTest, WorkersHandleRequestsConcurrently) {
  for (const size_t workers : {size_t{2}, size_t{1}}) {
    SCOPED_TRACE("workers " + std::to_string(workers));
    Overlap overlap;
    overlap.patience = workers > 1 ? 5000ms : 300ms;
    auto server = RpcServer<StatusService>::Create(
        server_participant_.get(), RpcServer<StatusService>::Mode::kWorker,
        [&](const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
          overlap.Enter();
          SetReplyStatus(rep, Status::Ok());
        },
        workers);
    ASSERT_TRUE(server.ok()) << server.status().ToString();
    std::vector<std::unique_ptr<RpcClient<StatusService>>> clients;
    ASSERT_NO_FATAL_FAILURE(ConnectStatusClients(2, &clients));
    std::atomic<int> answered{0};
    std::vector<std::thread> threads;
    for (auto& c : clients) {
      threads.emplace_back([&answered, client = c.get()] {
        Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
        Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
        CallOptions opts;
        opts.first_attempt = 10s;  // no retries: each handler call is one client's request
        opts.deadline = 10s;
        if (client->Call(req.get(), rep.get(), opts).ok() && rep->status == 0) ++answered;
      });
    }
    for (std::thread& t : threads) t.join();
    EXPECT_EQ(answered.load(), 2);
    EXPECT_EQ(overlap.most, static_cast<int>(workers));
    EXPECT_EQ((*server)->handled(), 2u);
  }
}

// The pool's queue: requests waiting while every worker is busy, now and at most in the minute.
TEST_F(RpcTest, TheWorkerPoolReportsItsQueue) {
  std::atomic<int> entered{0};
  std::atomic<bool> release{false};
  auto server = RpcServer<StatusService>::Create(
      server_participant_.get(), RpcServer<StatusService>::Mode::kWorker,
      [&](const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
        ++entered;
        while (!release.load()) std::this_thread::sleep_for(1ms);
        SetReplyStatus(rep, Status::Ok());
      },
      2);
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  EXPECT_EQ((*server)->Queued().length, 0u);
  std::vector<std::unique_ptr<RpcClient<StatusService>>> clients;
  ASSERT_NO_FATAL_FAILURE(ConnectStatusClients(5, &clients));
  std::atomic<int> answered{0};
  std::vector<std::thread> threads;
  const auto until = std::chrono::steady_clock::now() + 10s;
  auto wait_until = [&](auto done) {
    while (!done() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(5ms);
  };
  // One call at a time, each in hand or queued before the next is sent, so that the queue's
  // length goes 0, 0, 1, 2, 3: two in hand, three waiting.
  for (size_t k = 0; k < clients.size(); ++k) {
    threads.emplace_back([&answered, client = clients[k].get()] {
      Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
      Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
      CallOptions opts;
      opts.first_attempt = 20s;  // no retries
      opts.deadline = 20s;
      if (client->Call(req.get(), rep.get(), opts).ok() && rep->status == 0) ++answered;
    });
    if (k < 2) {
      wait_until([&] { return entered.load() == static_cast<int>(k) + 1; });
    } else {
      wait_until([&] { return (*server)->Queued().length == k - 1; });
    }
  }
  EXPECT_EQ(entered.load(), 2);
  EXPECT_EQ((*server)->Queued().length, 3u);
  EXPECT_EQ((*server)->Queued().max_last_minute, 3u);
  release = true;
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(answered.load(), 5);
  EXPECT_EQ((*server)->Queued().length, 0u);
  EXPECT_EQ((*server)->Queued().max_last_minute, 3u);  // the minute remembers
}

// With several workers, a request retried while its first copy is being handled is not handled
// again, mutation or not; the first copy's reply answers the client.
TEST_F(RpcTest, RetryOfARequestInHandIsNotHandledTwice) {
  std::atomic<int> calls{0};
  auto server = RpcServer<StatusService>::Create(
      server_participant_.get(), RpcServer<StatusService>::Mode::kWorker,
      [&](const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
        rep->libraries = static_cast<uint32_t>(++calls);
        std::this_thread::sleep_for(200ms);
        SetReplyStatus(rep, Status::Ok());
      },
      3);
  ASSERT_TRUE(server.ok());
  auto client = RpcClient<StatusService>::Create(client_participant_.get());
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE((*client)->WaitForServer(5s).ok());
  Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
  Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
  CallOptions opts;
  opts.first_attempt = 20ms;  // 20, 40, 80 ms: three retries while the first copy is in hand
  ASSERT_TRUE((*client)->Call(req.get(), rep.get(), opts).ok());
  EXPECT_EQ(rep->libraries, 1u);
  EXPECT_GE((*client)->retries(), 2u);
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(calls.load(), 1);
  EXPECT_GE((*server)->duplicates(), 2u);
}

// A handler that leaves its request unanswered (LeaveUnanswered): no reply goes out, and the
// next copy of the request is handled (not dropped as in hand) and answered; the thread's next
// request is answered as usual.
TEST_F(RpcTest, ARequestLeftUnansweredIsHandledAgainWhenItComesAgain) {
  std::atomic<int> calls{0};
  auto server = RpcServer<StatusService>::Create(
      server_participant_.get(), RpcServer<StatusService>::Mode::kWorker,
      [&](const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
        const int call = ++calls;
        rep->libraries = static_cast<uint32_t>(call);
        if (call == 1) LeaveUnanswered();
        SetReplyStatus(rep, Status::Ok());
      },
      1);
  ASSERT_TRUE(server.ok());
  auto client = RpcClient<StatusService>::Create(client_participant_.get());
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE((*client)->WaitForServer(5s).ok());
  Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
  Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
  CallOptions opts;
  opts.first_attempt = 100ms;
  ASSERT_TRUE((*client)->Call(req.get(), rep.get(), opts).ok());
  EXPECT_EQ(rep->libraries, 2u);  // the second copy's answer
  EXPECT_GE((*client)->retries(), 1u);
  ASSERT_TRUE((*client)->Call(req.get(), rep.get(), opts).ok());
  EXPECT_EQ(rep->libraries, 3u);
  EXPECT_EQ(calls.load(), 3);
}

// Stop with a pool: the request in hand is finished, the queued ones are dropped unhandled.
TEST_F(RpcTest, StopFinishesRequestsInHandAndDropsQueuedOnes) {
  std::atomic<int> started{0}, finished{0};
  auto server = RpcServer<StatusService>::Create(
      server_participant_.get(), RpcServer<StatusService>::Mode::kWorker,
      [&](const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
        ++started;
        std::this_thread::sleep_for(300ms);
        ++finished;
        SetReplyStatus(rep, Status::Ok());
      },
      2);
  ASSERT_TRUE(server.ok());
  std::vector<std::unique_ptr<RpcClient<StatusService>>> clients;
  ASSERT_NO_FATAL_FAILURE(ConnectStatusClients(5, &clients));
  std::vector<std::thread> threads;
  for (auto& c : clients) {
    threads.emplace_back([client = c.get()] {
      Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
      Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
      CallOptions opts;
      opts.first_attempt = 5s;
      opts.deadline = 1s;
      (void)client->Call(req.get(), rep.get(), opts);
    });
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (started.load() < 2 && std::chrono::steady_clock::now() - t0 < 5s) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(started.load(), 2);  // two workers busy, three requests queued
  (*server)->Stop();
  EXPECT_EQ(started.load(), 2);
  EXPECT_EQ(finished.load(), 2);
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(started.load(), 2);
}

TEST_F(RpcTest, ZeroWorkersIsAnError) {
  auto server = RpcServer<StatusService>::Create(
      server_participant_.get(), RpcServer<StatusService>::Mode::kWorker,
      [](const trajlib_StatusRequest&, trajlib_StatusReply*) {}, 0);
  ASSERT_FALSE(server.ok());
  EXPECT_EQ(server.status().code(), StatusCode::kInvalidArgument);
}

// The handler threads run at worker_priority (nicer by its nice), the thread that made the
// server as it was. (Not `idle` here: on a machine busy with other tests a SCHED_IDLE handler
// might not run before the call's deadline; LowerThisThreadPriorityTest checks that part.)
TEST_F(RpcTest, WorkerThreadsRunAtTheirPriority) {
  const int base = NiceOfThisThread();
  if (base > 14) GTEST_SKIP() << "running at nice " << base << ": no room for 5 more";
  for (const size_t workers : {size_t{1}, size_t{2}}) {
    SCOPED_TRACE(workers);
    std::atomic<int> seen{-100};
    std::atomic<int> policy{-1};
    auto server = RpcServer<StatusService>::Create(
        server_participant_.get(), RpcServer<StatusService>::Mode::kWorker,
        [&](const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
          seen = NiceOfThisThread();
          policy = sched_getscheduler(0);
          SetReplyStatus(rep, Status::Ok());
        },
        workers, {}, nullptr, ThreadPriority{.nice = 5});
    ASSERT_TRUE(server.ok()) << server.status().ToString();
    Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
    ASSERT_NO_FATAL_FAILURE(CallStatus(rep.get()));
    EXPECT_EQ(seen.load(), base + 5);
    EXPECT_EQ(policy.load(), SCHED_OTHER);
  }
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);
  EXPECT_EQ(NiceOfThisThread(), base);  // the caller's own priority is untouched
  for (const int bad : {-1, 20}) {
    auto refused = RpcServer<StatusService>::Create(
        server_participant_.get(), RpcServer<StatusService>::Mode::kWorker,
        [](const trajlib_StatusRequest&, trajlib_StatusReply*) {}, 1, {}, nullptr,
        ThreadPriority{.nice = bad});
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  }
}

// A thread put in SCHED_IDLE is there, with its nice value, and the thread that started it
// is not.
// Two servers of one domain with routers that see both: each client's requests are answered by
// exactly one of them, its owner, in either mode; the other takes and drops them.
TEST_F(RpcTest, RoutedServersAnswerEachClientOnce) {
  constexpr uint64_t kIds[2] = {11, 22};
  RequestRouter first(kIds[0]), second(kIds[1]);
  first.SetServers({kIds[0], kIds[1]});
  second.SetServers({kIds[0], kIds[1]});
  const auto answer_as = [](uint64_t id) {
    return [id](const trajlib_PolicyRequest&, trajlib_PolicyReply* rep) {
      SetReplyStatus(rep, Status::Ok());
      rep->segment = id;
    };
  };
  using Policy = RpcServer<PolicyService>;
  auto a = Policy::Create(server_participant_.get(), Policy::Mode::kInline, answer_as(kIds[0]), 1,
                          {}, nullptr, {}, &first);
  auto b = Policy::Create(server_participant_.get(), Policy::Mode::kWorker, answer_as(kIds[1]), 1,
                          {}, nullptr, {}, &second);
  ASSERT_TRUE(a.ok() && b.ok());
  constexpr int kClients = 12;
  constexpr int kCalls = 40;
  uint64_t answered = 0;
  for (int i = 0; i < kClients; ++i) {
    auto c = RpcClient<PolicyService>::Create(client_participant_.get());
    ASSERT_TRUE(c.ok());
    ASSERT_TRUE((*c)->WaitForServer(5s).ok());
    const uint64_t owner = RequestRouter::Owner((*c)->client_id(), first.Servers());
    Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
    Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
    for (int k = 0; k < kCalls; ++k) {
      const Status s = (*c)->Call(req.get(), rep.get());
      ASSERT_TRUE(s.ok()) << s.ToString();
      EXPECT_EQ(rep->segment, owner);
      ++answered;
    }
    std::this_thread::sleep_for(20ms);  // a second answer would have come by now
    Sample<trajlib_PolicyRequest> last(&trajlib_PolicyRequest_desc);
    ASSERT_TRUE((*c)->Call(last.get(), rep.get()).ok());
    ++answered;
    EXPECT_EQ((*c)->stale_replies(), 0u) << "a request answered twice";
    EXPECT_EQ((*c)->retries(), 0u);
  }
  EXPECT_EQ((*a)->handled() + (*b)->handled(), answered)
      << (*a)->handled() << " " << (*b)->handled() << " " << (*a)->routed_away() << " "
      << (*b)->routed_away();
  // Each dropped what the other answered (as much of it as reached its reader before the
  // client's next request replaced it: the request reader keeps the last one per client).
  EXPECT_GT((*a)->routed_away(), 0u);
  EXPECT_GT((*b)->routed_away(), 0u);
  EXPECT_LE((*a)->routed_away(), (*b)->handled());
  EXPECT_LE((*b)->routed_away(), (*a)->handled());
  EXPECT_GT((*a)->handled(), 0u);
  EXPECT_GT((*b)->handled(), 0u);
}

TEST(LowerThisThreadPriorityTest, IdleAndNicePerThread) {
  const int base = NiceOfThisThread();
  if (base > 16) GTEST_SKIP() << "running at nice " << base << ": no room for 3 more";
  int policy = -1, nice = -100;
  bool ok = false;
  std::thread t([&] {
    ok = LowerThisThreadPriority(ThreadPriority{.nice = 3, .idle = true});
    policy = sched_getscheduler(0);
    nice = NiceOfThisThread();
  });
  t.join();
  EXPECT_TRUE(ok);
  EXPECT_EQ(policy, SCHED_IDLE);
  EXPECT_EQ(nice, base + 3);
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);
  EXPECT_TRUE(LowerThisThreadPriority(ThreadPriority{}));  // the default changes nothing
  EXPECT_EQ(NiceOfThisThread(), base);
}

TEST_F(RpcTest, HandlerExceptionBecomesInternalReply) {
  auto server = RpcServer<StatusService>::Create(
      server_participant_.get(), RpcServer<StatusService>::Mode::kInline,
      [](const trajlib_StatusRequest&, trajlib_StatusReply*) { throw std::runtime_error("boom"); });
  ASSERT_TRUE(server.ok());
  Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
  ASSERT_NO_FATAL_FAILURE(CallStatus(rep.get()));
  EXPECT_EQ(rep->status, static_cast<int32_t>(StatusCode::kInternal));
  EXPECT_NE(std::string(rep->error).find("boom"), std::string::npos);
}

TEST(ReplyPartitionTest, NamesAndParsesClientIds) {
  EXPECT_EQ(ReplyPartition(0x1234abcdULL), "trajlib.client.000000001234abcd");
  EXPECT_EQ(ClientIdOfReplyPartition(ReplyPartition(0xfedcba9876543210ULL)), 0xfedcba9876543210ULL);
  EXPECT_EQ(ClientIdOfReplyPartition(""), 0u);
  EXPECT_EQ(ClientIdOfReplyPartition("trajlib.client.1234"), 0u);               // too short
  EXPECT_EQ(ClientIdOfReplyPartition("trajlib.client.000000001234ABCD"), 0u);   // upper case
  EXPECT_EQ(ClientIdOfReplyPartition("trajlib.client.000000001234abcdx"), 0u);  // too long
  EXPECT_EQ(ClientIdOfReplyPartition("trajlib.cliene.000000001234abcd"), 0u);
}

// Samples on the policy reply topic as a reader of another DDS stack would see them: default
// partition, no filter. Also sends requests under its own client id, without a route.
class PlainPolicyPeer {
 public:
  explicit PlainPolicyPeer(dds_entity_t participant) {
    QosPtr qos = RequestReplyQos();
    request_topic_ = Entity(dds_create_topic(participant, &trajlib_PolicyRequest_desc,
                                             PolicyService::kRequestTopic, qos.get(), nullptr));
    reply_topic_ = Entity(dds_create_topic(participant, &trajlib_PolicyReply_desc,
                                           PolicyService::kReplyTopic, qos.get(), nullptr));
    writer_ = Entity(dds_create_writer(participant, request_topic_.get(), qos.get(), nullptr));
    reader_ = Entity(dds_create_reader(participant, reply_topic_.get(), qos.get(), nullptr));
  }
  bool ok() const { return writer_.valid() && reader_.valid(); }
  void Send(uint64_t client_id, uint64_t request_id) {
    Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
    req->client_id = client_id;
    req->request_id = request_id;
    (void)dds_write(writer_.get(), req.get());
  }
  /// Takes everything that arrived; returns the client ids of the replies.
  std::vector<uint64_t> Take() {
    std::vector<uint64_t> ids;
    for (;;) {
      Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
      void* buffers[1] = {rep.get()};
      dds_sample_info_t info;
      if (dds_take(reader_.get(), buffers, &info, 1, 1) != 1) break;
      if (info.valid_data) ids.push_back(rep->client_id);
    }
    return ids;
  }

 private:
  Entity request_topic_, reply_topic_, writer_, reader_;
};

// Each trajlib client gets a reply writer of its own, so its replies are not sent to the other
// readers of the reply topic; a client without a route (another stack) is still answered, and
// a client that goes away loses its route.
TEST_F(RpcTest, EachClientGetsAReplyRouteOfItsOwn) {
  auto server = OkPolicyServer(server_participant_.get());
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  auto peer_participant = CreateParticipant(trajlib::testing::PrivateDomainId());
  ASSERT_TRUE(peer_participant.ok());
  PlainPolicyPeer peer(peer_participant->get());
  ASSERT_TRUE(peer.ok());
  auto other_participant = CreateParticipant(trajlib::testing::PrivateDomainId());
  ASSERT_TRUE(other_participant.ok());
  auto a = RpcClient<PolicyService>::Create(client_participant_.get());
  auto b = RpcClient<PolicyService>::Create(other_participant->get());
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_TRUE((*a)->WaitForServer(5s).ok());
  ASSERT_TRUE((*b)->WaitForServer(5s).ok());
  Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  // WaitForServer waits at most 500 ms for a client's route (a server of another kind makes
  // none); on a loaded machine the route can come later, and the serving thread takes it in at
  // its next reply. So call until both are routed, for up to 5 s.
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  for (;;) {
    ASSERT_TRUE((*a)->Call(req.get(), rep.get()).ok());
    ASSERT_TRUE((*b)->Call(req.get(), rep.get()).ok());
    if ((*server)->routed_clients() >= 2u || std::chrono::steady_clock::now() >= give_up) break;
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ((*server)->routed_clients(), 2u);

  // Once routed, the clients' replies no longer reach a plain reader of the topic.
  std::this_thread::sleep_for(100ms);
  (void)peer.Take();
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE((*a)->Call(req.get(), rep.get()).ok());
    ASSERT_TRUE((*b)->Call(req.get(), rep.get()).ok());
  }
  // The peer's own request is answered through the shared writer.
  constexpr uint64_t kPeerId = 0x5eed;
  peer.Send(kPeerId, 1);
  std::vector<uint64_t> seen;
  for (int i = 0; i < 200 && seen.empty(); ++i) {
    std::this_thread::sleep_for(10ms);
    seen = peer.Take();
  }
  EXPECT_EQ(seen, std::vector<uint64_t>{kPeerId});
  EXPECT_EQ((*a)->foreign_replies(), 0u);

  // b goes away: its route is dropped (the server takes the change in on its next reply).
  b = Status::Cancelled("gone");
  other_participant->Reset();
  bool dropped = false;
  for (int i = 0; i < 500 && !dropped; ++i) {
    ASSERT_TRUE((*a)->Call(req.get(), rep.get()).ok());
    dropped = (*server)->routed_clients() == 1;
    if (!dropped) std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(dropped);
}

// Readers of a reply topic that have not joined a reply partition: a trajlib client is not one;
// past kFewUnroutedReaders of them the server's hook is told, and told again once they double.
TEST_F(RpcTest, ReadersWithoutAReplyPartitionAreCountedAndReported) {
  std::mutex mutex;
  std::vector<std::pair<std::string, size_t>> told;
  SetUnroutedReadersHook([&](const std::string& topic, size_t readers) {
    std::lock_guard<std::mutex> lock(mutex);
    told.emplace_back(topic, readers);
  });
  auto server = OkPolicyServer(server_participant_.get());
  SetUnroutedReadersHook(nullptr);  // servers made later are not told; this one keeps its hook
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  auto told_now = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return told;
  };
  // Two trajlib clients (in their reply partitions) and four plain readers: below the line.
  auto a = RpcClient<PolicyService>::Create(client_participant_.get());
  auto b = RpcClient<PolicyService>::Create(client_participant_.get());
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_TRUE((*a)->WaitForServer(5s).ok());
  std::vector<std::unique_ptr<PlainPolicyPeer>> peers;
  for (size_t k = 0; k < kFewUnroutedReaders; ++k) {
    peers.push_back(std::make_unique<PlainPolicyPeer>(client_participant_.get()));
    ASSERT_TRUE(peers.back()->ok());
  }
  const auto wait_for = [&](size_t n, std::chrono::milliseconds within = 5000ms) {
    const auto give_up = std::chrono::steady_clock::now() + within;
    while (told_now().size() < n && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(10ms);
    }
  };
  wait_for(1, 1000ms);  // gives the route thread time to see them all
  EXPECT_TRUE(told_now().empty());
  // The fifth passes the line.
  peers.push_back(std::make_unique<PlainPolicyPeer>(client_participant_.get()));
  wait_for(1);
  ASSERT_EQ(told_now().size(), 1u);
  EXPECT_EQ(told_now()[0], std::make_pair(std::string(PolicyService::kReplyTopic), size_t{5}));
  // Five more are not news; the eleventh (more than double the five told) is.
  for (int k = 0; k < 5; ++k) {
    peers.push_back(std::make_unique<PlainPolicyPeer>(client_participant_.get()));
  }
  wait_for(2, 1000ms);
  EXPECT_EQ(told_now().size(), 1u);
  peers.push_back(std::make_unique<PlainPolicyPeer>(client_participant_.get()));
  wait_for(2);
  ASSERT_EQ(told_now().size(), 2u);
  EXPECT_EQ(told_now()[1].second, 11u);
}

// Two readers of one client id (a robot restarted with its id while the server still knows the
// old process): one route serves both, and it stays while either is there. Before, each reader
// had a writer of its own and the first one to go took the client's route with it, so the other
// was answered through the shared writer, to every plain reader of the topic.
TEST_F(RpcTest, AClientsRouteStaysWhileAnyOfItsReadersIsThere) {
  auto server = OkPolicyServer(server_participant_.get());
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  auto peer_participant = CreateParticipant(trajlib::testing::PrivateDomainId());
  ASSERT_TRUE(peer_participant.ok());
  PlainPolicyPeer peer(peer_participant->get());
  ASSERT_TRUE(peer.ok());
  auto other_participant = CreateParticipant(trajlib::testing::PrivateDomainId());
  ASSERT_TRUE(other_participant.ok());
  constexpr uint64_t kId = 0x0123456789abcdefULL;
  auto old_process = RpcClient<PolicyService>::Create(client_participant_.get(), kId);
  auto new_process = RpcClient<PolicyService>::Create(other_participant->get(), kId);
  ASSERT_TRUE(old_process.ok() && new_process.ok());
  ASSERT_TRUE((*old_process)->WaitForServer(5s).ok());
  ASSERT_TRUE((*new_process)->WaitForServer(5s).ok());
  Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (((*server)->routed_clients() < 1u || (*server)->client_readers() < 2u) &&
         std::chrono::steady_clock::now() < give_up) {
    ASSERT_TRUE((*new_process)->Call(req.get(), rep.get()).ok());
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ((*server)->routed_clients(), 1u);
  ASSERT_EQ((*server)->client_readers(), 2u);

  // The old process goes (a deleted participant disposes its reader at once); once the server
  // has seen it go, the new one is still answered through the route.
  old_process = Status::Cancelled("gone");
  client_participant_.Reset();
  const auto seen_by = std::chrono::steady_clock::now() + 5s;
  while ((*server)->client_readers() > 1u && std::chrono::steady_clock::now() < seen_by) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ((*server)->client_readers(), 1u);
  (void)peer.Take();
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE((*new_process)->Call(req.get(), rep.get()).ok());
  }
  EXPECT_EQ((*server)->routed_clients(), 1u);
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(peer.Take(), std::vector<uint64_t>{}) << "the client's replies reached every reader";

  // The last reader goes: so does the route.
  new_process = Status::Cancelled("gone");
  other_participant->Reset();
  constexpr uint64_t kPeerId = 0x5eed;
  bool dropped = false;
  for (int i = 0; i < 500 && !dropped; ++i) {
    peer.Send(kPeerId, static_cast<uint64_t>(i) + 1);  // a reply makes the server look
    std::this_thread::sleep_for(10ms);
    dropped = (*server)->routed_clients() == 0;
  }
  EXPECT_TRUE(dropped);
}

// Beyond max_routes clients a client is answered through the shared writer, the fault hook is
// told once, and the client gets a route when another client's goes.
TEST_F(RpcTest, AClientBeyondTheRouteLimitIsToldAndRoutedWhenOneGoes) {
  std::mutex mutex;
  std::vector<uint64_t> told;  // clients of kRoute faults
  SetRpcFaultHook([&](RpcFaultKind kind, std::string_view, uint64_t client, const Status&) {
    if (kind != RpcFaultKind::kRoute) return;
    std::lock_guard<std::mutex> lock(mutex);
    told.push_back(client);
  });
  struct Unset {
    ~Unset() { SetRpcFaultHook(nullptr); }
  } unset;
  QosPtr qos = RequestReplyQos();
  Entity topic(dds_create_topic(server_participant_.get(), &trajlib_PolicyReply_desc,
                                PolicyService::kReplyTopic, qos.get(), nullptr));
  Entity shared(dds_create_writer(server_participant_.get(), topic.get(), qos.get(), nullptr));
  ASSERT_TRUE(topic.valid() && shared.valid());
  auto routes = ReplyRoutes::Create(server_participant_.get(), topic.get(),
                                    PolicyService::kReplyTopic, shared.get(), /*max_routes=*/1);
  ASSERT_TRUE(routes.ok()) << routes.status().ToString();
  // The test thread is the serving thread: Writer() takes in what the route thread made.
  auto routed = [&](uint64_t client) { return (*routes)->Writer(client) != shared.get(); };
  auto wait_for = [](const std::function<bool()>& done) {
    const auto give_up = std::chrono::steady_clock::now() + 5s;
    while (!done() && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(5ms);
    }
    return done();
  };
  auto a = RpcClient<PolicyService>::Create(client_participant_.get());
  ASSERT_TRUE(a.ok());
  const uint64_t a_id = (*a)->client_id();
  ASSERT_TRUE(wait_for([&] { return routed(a_id); }));
  auto other_participant = CreateParticipant(trajlib::testing::PrivateDomainId());
  ASSERT_TRUE(other_participant.ok());
  auto b = RpcClient<PolicyService>::Create(other_participant->get());
  ASSERT_TRUE(b.ok());
  const uint64_t b_id = (*b)->client_id();
  ASSERT_TRUE(wait_for([&] { return (*routes)->client_readers() == 2; }));
  ASSERT_TRUE(wait_for([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return !told.empty();
  }));
  EXPECT_FALSE(routed(b_id));
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(told, std::vector<uint64_t>{b_id});  // once, though tried on every pass
  }
  a = Status::Cancelled("gone");
  client_participant_.Reset();
  EXPECT_TRUE(wait_for([&] { return routed(b_id); }));
  EXPECT_FALSE(routed(a_id));
}

// A reply that Cyclone will not write (here: a sequence over its IDL bound) is counted and told
// to the fault hook, naming the topic and the client; the server goes on answering.
TEST_F(RpcTest, AReplyThatCannotBeWrittenIsCountedAndTold) {
  std::mutex mutex;
  std::vector<std::pair<std::string, uint64_t>> told;
  SetRpcFaultHook(
      [&](RpcFaultKind kind, std::string_view topic, uint64_t client, const Status& fault) {
        if (kind != RpcFaultKind::kReplyWrite) return;
        std::lock_guard<std::mutex> lock(mutex);
        told.emplace_back(std::string(topic) + ": " + fault.ToString(), client);
      });
  // Unset however the test ends: the hook refers to this test's locals.
  struct Unset {
    ~Unset() { SetRpcFaultHook(nullptr); }
  } unset;
  std::vector<double> too_long(65, 1.0);  // sequence<double, 64> action
  auto server = RpcServer<PolicyService>::Create(
      server_participant_.get(), RpcServer<PolicyService>::Mode::kInline,
      [&](const trajlib_PolicyRequest& req, trajlib_PolicyReply* rep) {
        if (req.state._length == 1) {  // the bad one
          rep->action._buffer = too_long.data();
          rep->action._length = static_cast<uint32_t>(too_long.size());
          rep->action._maximum = static_cast<uint32_t>(too_long.size());
          rep->action._release = false;
        } else {
          rep->action._length = 0;
        }
        SetReplyStatus(rep, Status::Ok());
      });
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  auto client = RpcClient<PolicyService>::Create(client_participant_.get());
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE((*client)->WaitForServer(5s).ok());
  Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  double one = 0.5;
  req->state._buffer = &one;
  req->state._length = 1;
  req->state._maximum = 1;
  req->state._release = false;
  CallOptions options;
  options.deadline = 300ms;
  options.first_attempt = 300ms;
  const Status lost = (*client)->Call(req.get(), rep.get(), options);
  req->state._buffer = nullptr;
  req->state._length = 0;
  req->state._maximum = 0;
  EXPECT_EQ(lost.code(), StatusCode::kDeadlineExceeded) << lost.ToString();
  const Status fine = (*client)->Call(req.get(), rep.get());
  EXPECT_TRUE(fine.ok()) << fine.ToString();
  // At least one: the client sent its request again within its deadline, maybe more than once.
  EXPECT_GE((*server)->write_failures(), 1u);
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_FALSE(told.empty());
  EXPECT_NE(told[0].first.find(PolicyService::kReplyTopic), std::string::npos) << told[0].first;
  EXPECT_EQ(told[0].second, (*client)->client_id());
}

TEST(RequestBudgetTest, AdmitsWhatFitsAndOneOfAnySizeWhenEmpty) {
  RequestBudget budget(100);
  EXPECT_TRUE(budget.TryAcquire(150));  // nothing held: admitted, larger than the bound or not
  EXPECT_FALSE(budget.TryAcquire(1));
  budget.Release(150);
  EXPECT_TRUE(budget.TryAcquire(60));
  EXPECT_TRUE(budget.TryAcquire(40));  // 100: fits exactly
  EXPECT_FALSE(budget.TryAcquire(1));
  EXPECT_EQ(budget.held(), 100u);
  EXPECT_EQ(budget.refused(), 2u);
  budget.Release(60);
  budget.Release(40);
  EXPECT_EQ(budget.held(), 0u);
  RequestBudget unbounded(0);
  EXPECT_TRUE(unbounded.TryAcquire(1u << 30));
  EXPECT_TRUE(unbounded.TryAcquire(1u << 30));
}

// With a budget the worker thread takes requests while the handler is busy: one that does not
// fit beside the one in hand is answered at once with kResourceExhausted and not applied; once
// the first is answered its bytes are given back and the same request is applied.
TEST_F(RpcTest, RequestsBeyondTheBudgetAreRefusedAtOnce) {
  RequestBudget budget(1 << 20);
  std::mutex mutex;
  std::condition_variable changed;
  bool open = false;
  int entered = 0, applied = 0;
  auto server = RpcServer<TrajectoriesService>::Create(
      server_participant_.get(), RpcServer<TrajectoriesService>::Mode::kWorker,
      [&](const trajlib_AddTrajectoriesRequest&, trajlib_AddTrajectoriesReply* rep) {
        std::unique_lock<std::mutex> lock(mutex);
        ++entered;
        changed.notify_all();
        changed.wait(lock, [&] { return open; });
        ++applied;
        SetReplyStatus(rep, Status::Ok());
      },
      1, {}, &budget);
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  auto first = RpcClient<TrajectoriesService>::Create(client_participant_.get());
  auto second = RpcClient<TrajectoriesService>::Create(client_participant_.get());
  ASSERT_TRUE(first.ok() && second.ok());
  ASSERT_TRUE((*first)->WaitForServer(5s).ok());
  ASSERT_TRUE((*second)->WaitForServer(5s).ok());
  const std::vector<uint8_t> bytes(700 << 10, 7);  // 700 KiB: two do not fit in 1 MiB
  Sample<trajlib_AddTrajectoriesRequest> a(&trajlib_AddTrajectoriesRequest_desc);
  Sample<trajlib_AddTrajectoriesRequest> b(&trajlib_AddTrajectoriesRequest_desc);
  AssignSequence(a->trajectories, bytes.data(), static_cast<uint32_t>(bytes.size()));
  AssignSequence(b->trajectories, bytes.data(), static_cast<uint32_t>(bytes.size()));
  Sample<trajlib_AddTrajectoriesReply> a_reply(&trajlib_AddTrajectoriesReply_desc);
  Sample<trajlib_AddTrajectoriesReply> b_reply(&trajlib_AddTrajectoriesReply_desc);
  Status a_call = Status::Internal("not called");
  std::thread a_thread([&] { a_call = (*first)->Call(a.get(), a_reply.get()); });
  {
    std::unique_lock<std::mutex> lock(mutex);
    ASSERT_TRUE(changed.wait_for(lock, 5s, [&] { return entered == 1; }));
  }
  EXPECT_GT(budget.held(), bytes.size());
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE((*second)->Call(b.get(), b_reply.get()).ok());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);  // at once, not after the first
  EXPECT_EQ(b_reply->status, static_cast<int32_t>(StatusCode::kResourceExhausted));
  EXPECT_NE(std::string(b_reply->error).find("MiB of requests in flight"), std::string::npos)
      << b_reply->error;
  EXPECT_EQ((*server)->over_budget(), 1u);
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(applied, 0);
    open = true;
  }
  changed.notify_all();
  a_thread.join();
  ASSERT_TRUE(a_call.ok()) << a_call.ToString();
  EXPECT_EQ(a_reply->status, 0);
  // Sent again, it fits now; the refusal was not cached as its answer.
  ASSERT_TRUE((*second)->Call(b.get(), b_reply.get()).ok());
  EXPECT_EQ(b_reply->status, 0) << b_reply->error;
  EXPECT_EQ(applied, 2);
  EXPECT_EQ(budget.held(), 0u);
}

TEST(ReplyCacheTest, BoundedPerClientAndClients) {
  ReplyCache<trajlib_FeedbackReply> cache(2, 2);
  auto make = [](uint32_t n) {
    auto s = std::make_unique<Sample<trajlib_FeedbackReply>>(&trajlib_FeedbackReply_desc);
    (*s)->updated = n;
    return s;
  };
  cache.Insert(1, 10, make(10));
  cache.Insert(1, 11, make(11));
  cache.Insert(1, 12, make(12));  // evicts (1, 10)
  EXPECT_EQ(cache.Find(1, 10), nullptr);
  ASSERT_NE(cache.Find(1, 12), nullptr);
  EXPECT_EQ(cache.Find(1, 12)->updated, 12u);
  cache.Insert(2, 5, make(5));
  cache.Insert(3, 6, make(6));  // evicts client 1, the least recently used
  EXPECT_EQ(cache.Find(1, 11), nullptr);
  EXPECT_NE(cache.Find(2, 5), nullptr);
  EXPECT_NE(cache.Find(3, 6), nullptr);
}

}  // namespace
}  // namespace trajlib::dds
