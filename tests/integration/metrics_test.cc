// Integration test of the server's metrics over DDS and HTTP: a real trajlib-server with
// --metrics-port, policy queries and bad requests through the client, then `trajlib --json
// status` and an HTTP GET of /metrics (cpp-httplib's client) must show the same counts.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using nlohmann::json;

/// A TCP port on 127.0.0.1 that was free a moment ago.
uint16_t FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  (void)::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  (void)::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(fd);
  return ntohs(addr.sin_port);
}

/// The value of the sample `series` (name and labels, as written) in Prometheus `text`; -1
/// when it is missing.
double SampleOf(const std::string& text, const std::string& series) {
  const std::string head = "\n" + series + " ";
  const size_t at = text.find(head);
  if (at == std::string::npos) return -1;
  return std::stod(text.substr(at + head.size()));
}

class MetricsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    port_ = FreePort();
    log_ = dir_.path() + "/server.log";
    server_ = std::make_unique<testing::ServerProcess>(
        dir_.path() + "/store.db", domain_, log_,
        std::vector<std::string>{"--metrics-port", std::to_string(port_)});
    ASSERT_TRUE(server_->Start());
    client::ClientOptions opts;
    opts.domain = domain_;
    auto c = client::Client::Connect(opts);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    client_ = std::move(c).value();
  }
  void TearDown() override {
    client_.reset();
    if (server_->running()) {
      EXPECT_EQ(server_->Stop(SIGTERM), 0);
    }
    if (HasFailure()) std::printf("---- server log ----\n%s\n", testing::Slurp(log_).c_str());
  }

  /// `trajlib --json status`'s row of the one server.
  json StatusRow() {
    const testing::ProgramRun r = testing::RunProgram(
        dir_.path(), "trajlib", "--domain " + std::to_string(domain_) + " --json status");
    EXPECT_EQ(r.code, 0) << r.err;
    const json doc = json::parse(r.out);
    EXPECT_EQ(doc.size(), 1u) << doc;
    return doc.at(0);
  }

  testing::TempDir dir_;
  uint32_t domain_ = 0;
  uint16_t port_ = 0;
  std::string log_;
  std::unique_ptr<testing::ServerProcess> server_;
  std::unique_ptr<client::Client> client_;
};

TEST_F(MetricsTest, StatusAndTheMetricsEndpointShowTheQueriesAndErrors) {
  {
    std::ofstream(dir_.path() + "/lib.csv") << "trajectory,x,y,dx,dy,fx,fy\n"
                                               "a,0.020,0.020,0.10,0.00,0.0035,0.0\n"
                                               "a,0.026,0.020,0.10,0.00,0.0035,0.0\n";
  }
  const testing::ProgramRun imported =
      testing::RunProgram(dir_.path(), "trajlib",
                          "--domain " + std::to_string(domain_) + " import " + dir_.path() +
                              "/lib.csv --name lib --robot maze");
  ASSERT_EQ(imported.code, 0) << imported.err;
  const json before = StatusRow().at("metrics");
  EXPECT_TRUE(before.at("enabled").get<bool>());

  constexpr int kQueries = 40;
  const std::vector<double> state = {0.021, 0.02, 0.1, 0};
  for (int i = 0; i < kQueries; ++i) {
    client::PolicyResult r;
    ASSERT_TRUE(client_->Query("lib", state, &r).ok());
  }
  client::PolicyResult r;
  EXPECT_EQ(client_->Query("nosuch", state, &r).code(), StatusCode::kNotFound);
  EXPECT_EQ(client_->Query("nosuch", state, &r).code(), StatusCode::kNotFound);
  const std::vector<double> short_state = {0.1, 0.1, 0.1};  // the library's states have 4
  EXPECT_EQ(client_->Query("lib", short_state, &r).code(), StatusCode::kInvalidArgument);

  const json row = StatusRow();
  const json after = row.at("metrics");
  auto count = [](const json& m, const char* group, const char* key) -> uint64_t {
    return m.at(group).contains(key) ? m.at(group).at(key).get<uint64_t>() : 0;
  };
  EXPECT_EQ(count(after, "requests", "policy") - count(before, "requests", "policy"),
            uint64_t{kQueries + 3});
  EXPECT_EQ(count(after, "errors", "NOT_FOUND") - count(before, "errors", "NOT_FOUND"), 2u);
  EXPECT_EQ(
      count(after, "errors", "INVALID_ARGUMENT") - count(before, "errors", "INVALID_ARGUMENT"), 1u);
  EXPECT_EQ(count(after, "requests", "status") - count(before, "requests", "status"), 1u);
  const json& latency = after.at("policy_latency");
  EXPECT_GE(latency.at("count").get<uint64_t>(), uint64_t{kQueries + 3});
  EXPECT_GT(latency.at("p50_s").get<double>(), 0);
  EXPECT_LE(latency.at("p50_s").get<double>(), latency.at("p99_s").get<double>());
  EXPECT_LE(latency.at("p99_s").get<double>(), latency.at("max_s").get<double>());
  EXPECT_EQ(after.at("libraries_stored"), 1);
  EXPECT_EQ(after.at("libraries_loaded"), 1);
  EXPECT_EQ(after.at("libraries_not_served"), 0);
  EXPECT_GT(after.at("store_bytes").get<uint64_t>(), 0u);
  // The server's default bound on requests in flight; held: only the status request being
  // answered (its fixed part, a few bytes), every earlier call has its answer.
  EXPECT_EQ(after.at("request_bytes_max"), uint64_t{256} << 20);
  EXPECT_LT(after.at("request_bytes_held").get<uint64_t>(), 1024u);
  EXPECT_EQ(after.at("requests_over_bound"), 0);
  std::vector<std::string> queues;
  for (const json& q : after.at("planner_queues")) {
    queues.push_back(q.at("service"));
    EXPECT_EQ(q.at("length"), 0) << q;
  }
  EXPECT_EQ(queues, (std::vector<std::string>{"grow", "footstep", "transfer"}));

  // The same counts as Prometheus text, on localhost.
  httplib::Client http("127.0.0.1", port_);
  const httplib::Result got = http.Get("/metrics");
  ASSERT_TRUE(got) << httplib::to_string(got.error());
  EXPECT_EQ(got->status, 200);
  EXPECT_EQ(got->get_header_value("Content-Type").rfind("text/plain; version=0.0.4", 0), 0u);
  const std::string& text = got->body;
  EXPECT_EQ(SampleOf(text, "trajlib_requests_total{service=\"policy\"}"),
            static_cast<double>(count(after, "requests", "policy")))
      << text;
  EXPECT_EQ(SampleOf(text, "trajlib_errors_total{code=\"NOT_FOUND\"}"),
            static_cast<double>(count(after, "errors", "NOT_FOUND")));
  EXPECT_EQ(SampleOf(text, "trajlib_errors_total{code=\"INVALID_ARGUMENT\"}"),
            static_cast<double>(count(after, "errors", "INVALID_ARGUMENT")));
  EXPECT_GE(SampleOf(text, "trajlib_policy_queries_last_minute"), kQueries + 3);
  EXPECT_GT(SampleOf(text, "trajlib_policy_latency_seconds{quantile=\"0.99\"}"), 0);
  EXPECT_EQ(SampleOf(text, "trajlib_planner_queue_length{service=\"grow\"}"), 0);
  EXPECT_GT(SampleOf(text, "trajlib_store_bytes"), 0);
  EXPECT_EQ(SampleOf(text, "trajlib_request_bytes_max"), 268435456.0);
  EXPECT_EQ(SampleOf(text, "trajlib_libraries{state=\"stored\"}"), 1);
  EXPECT_EQ(SampleOf(text, "trajlib_libraries{state=\"loaded\"}"), 1);
  EXPECT_EQ(SampleOf(text, "trajlib_libraries{state=\"not_served\"}"), 0);
  EXPECT_NE(text.find("# TYPE trajlib_requests_total counter\n"), std::string::npos);
  EXPECT_EQ(http.Get("/other")->status, 404);

  // The human summary names the same figures.
  const testing::ProgramRun human = testing::RunProgram(
      dir_.path(), "trajlib", "--domain " + std::to_string(domain_) + " status");
  EXPECT_EQ(human.code, 0) << human.err;
  EXPECT_NE(human.out.find("errors: INVALID_ARGUMENT 1, NOT_FOUND "), std::string::npos)
      << human.out;
  EXPECT_NE(human.out.find("libraries: 1 stored, 1 loaded, 0 not served"), std::string::npos)
      << human.out;
}

// The port is held here by a listening socket of this test's own, so that the refusal does not
// depend on another server having started.
TEST(MetricsPortTest, AMetricsPortInUseIsAStartupError) {
  testing::TempDir dir;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(fd, 1), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const uint16_t port = ntohs(addr.sin_port);
  const std::string log = dir.path() + "/server.log";
  testing::ServerProcess server(dir.path() + "/store.db", testing::PrivateDomainId(), log,
                                {"--metrics-port", std::to_string(port)});
  ASSERT_TRUE(server.Start());
  // It refuses before it opens the store or joins DDS: at once, not after its 1 s of listening.
  const std::string refusal =
      "trajlib-server: UNAVAILABLE: --metrics-port: cannot listen on "
      "127.0.0.1:" +
      std::to_string(port) + ": Address already in use";
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (testing::Slurp(log).find(refusal) == std::string::npos &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const bool refused = testing::Slurp(log).find(refusal) != std::string::npos;
  EXPECT_TRUE(refused) << testing::Slurp(log);
  if (refused) {
    EXPECT_EQ(server.Wait(), 1);
  } else {
    server.Stop(SIGKILL);
  }
  ::close(fd);
  EXPECT_FALSE(std::filesystem::exists(dir.path() + "/store.db"));  // refused before the store
}

}  // namespace
}  // namespace trajlib
