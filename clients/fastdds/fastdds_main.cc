// trajlib-fastdds: policy queries to a trajlib server from an eProsima Fast DDS participant,
// written from the wire contract alone (idl/README.md). Prints each reply, and what its reply
// reader took: its own replies, and other clients' (which a client that joined its reply
// partition does not receive).
//
//   trajlib-fastdds --library maze-a --state 0.05,0.03,0.1,0 --count 10 --domain 0
//
// Exit 0 when every request was answered with status 0; otherwise 1 and one line on stderr
// (with --json: {"error": {"code", "message"}} on stdout, or the replies and the error).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "clients/fastdds/policy_client.h"
#include "clients/fastdds/transport.h"
#include "idl/parse_number.h"
#include "idl/status.h"

namespace trajlib::fastdds {
namespace {

struct Options {
  std::string library;
  std::string state;
  uint32_t count = 1;
  uint32_t domain = 0;
  double rate_hz = 10;
  double timeout_s = 2;
  double linger_s = 0;
  double wait_s = 10;
  std::string transport = "loopback";
  bool no_partition = false;
  bool json = false;
};

StatusOr<std::vector<double>> ParseState(const std::string& text) {
  std::vector<double> state;
  size_t begin = 0;
  for (;;) {
    const size_t comma = text.find(',', begin);
    const std::string_view item = std::string_view(text).substr(
        begin, comma == std::string::npos ? std::string::npos : comma - begin);
    StatusOr<double> v = ParseFiniteNumber(item);
    if (!v.ok()) return v.status().WithContext("--state");
    state.push_back(*v);
    if (comma == std::string::npos) return state;
    begin = comma + 1;
  }
}

nlohmann::json CountsJson(const ReplyCounts& c) {
  return {{"own", c.own},
          {"stale", c.stale},
          {"foreign", c.foreign},
          {"via_route", c.via_route},
          {"via_shared", c.via_shared}};
}

int Fail(bool json, nlohmann::json doc, const Status& status) {
  if (json) {
    doc["error"] = {{"code", std::string(StatusCodeName(status.code()))},
                    {"message", status.message()}};
    std::cout << doc.dump(2) << "\n";
  }
  std::cerr << "trajlib-fastdds: " << status.ToString() << "\n";
  return 1;
}

// Fast DDS's log on stderr, whatever its kind: stdout holds only this program's output.
void LogToStderr() {
  using eprosima::fastdds::dds::Log;
  auto consumer = std::make_unique<eprosima::fastdds::dds::StdoutErrConsumer>();
  consumer->stderr_threshold(Log::Kind::Info);
  Log::ClearConsumers();
  Log::RegisterConsumer(std::move(consumer));
}

int Run(const Options& o) {
  LogToStderr();
  nlohmann::json doc = nlohmann::json::object();
  StatusOr<Transport> transport = ParseTransport(o.transport);
  if (!transport.ok()) return Fail(o.json, doc, transport.status());
  StatusOr<std::vector<double>> state = ParseState(o.state);
  if (!state.ok()) return Fail(o.json, doc, state.status());

  PolicyClientOptions options;
  options.domain = o.domain;
  options.join_reply_partition = !o.no_partition;
  options.transport = *transport;
  StatusOr<std::unique_ptr<PolicyClient>> client = PolicyClient::Create(options);
  if (!client.ok()) return Fail(o.json, doc, client.status());
  PolicyClient& c = **client;
  doc["client_id"] = std::to_string(c.client_id());
  doc["partition"] = o.no_partition ? "" : ReplyPartitionName(c.client_id());
  Status waited = c.WaitForServer(std::chrono::milliseconds(static_cast<int64_t>(o.wait_s * 1e3)));
  if (!waited.ok()) return Fail(o.json, doc, waited);
  doc["routed"] = c.routed();

  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(o.timeout_s * 1e3));
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(o.rate_hz > 0 ? 1 / o.rate_hz : 0));
  auto next = std::chrono::steady_clock::now();
  nlohmann::json replies = nlohmann::json::array();
  Status first_error;
  for (uint32_t i = 0; i < o.count; ++i) {
    StatusOr<PolicyAnswer> a = c.Query(o.library, *state, timeout);
    if (!a.ok()) {
      first_error = a.status();
      break;
    }
    if (a->status != 0 && first_error.ok()) {
      first_error = Status(static_cast<StatusCode>(a->status), a->error);
    }
    if (o.json) {
      replies.push_back({{"request_id", std::to_string(a->request_id)},
                         {"status", a->status},
                         {"error", a->error},
                         {"action", a->action},
                         {"segment", std::to_string(a->segment)},
                         {"distance", a->distance},
                         {"round_trip_ms", a->round_trip_ms},
                         {"via_route", a->via_route}});
    } else if (a->status != 0) {
      std::printf("request %llu: %s: %s\n", static_cast<unsigned long long>(a->request_id),
                  std::string(StatusCodeName(static_cast<StatusCode>(a->status))).c_str(),
                  a->error.c_str());
    } else {
      std::string action;
      for (double v : a->action) action += (action.empty() ? "" : ",") + std::to_string(v);
      std::printf("request %llu: action %s segment %llu distance %g (%.3f ms%s)\n",
                  static_cast<unsigned long long>(a->request_id), action.c_str(),
                  static_cast<unsigned long long>(a->segment), a->distance, a->round_trip_ms,
                  a->via_route ? "" : ", shared writer");
    }
    next += period;
    std::this_thread::sleep_until(next);
  }
  if (o.linger_s > 0) c.Drain(std::chrono::milliseconds(static_cast<int64_t>(o.linger_s * 1e3)));

  const ReplyCounts& n = c.counts();
  if (o.json) {
    doc["replies"] = replies;
    doc["counts"] = CountsJson(n);
  } else {
    std::fprintf(
        stderr,
        "trajlib-fastdds: client %016llx: %llu own replies (%llu through its route), "
        "%llu stale, %llu of other clients\n",
        static_cast<unsigned long long>(c.client_id()), static_cast<unsigned long long>(n.own),
        static_cast<unsigned long long>(n.via_route), static_cast<unsigned long long>(n.stale),
        static_cast<unsigned long long>(n.foreign));
  }
  if (!first_error.ok()) return Fail(o.json, doc, first_error);
  if (o.json) std::cout << doc.dump(2) << "\n";
  return 0;
}

}  // namespace
}  // namespace trajlib::fastdds

int main(int argc, char** argv) {
  trajlib::fastdds::Options o;
  CLI::App app{
      "trajlib-fastdds: policy queries to trajlib-server from a Fast DDS participant, on the "
      "wire contract alone (idl/README.md); its reply reader joins the client's reply partition"};
  app.add_option("--library", o.library, "library name")->required();
  app.add_option("--state", o.state, "the state, comma-separated (maze: x,y,dx,dy)")->required();
  app.add_option("--count", o.count, "queries to send, one after another")->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id (the server's --domain)")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--rate", o.rate_hz, "queries per second (Hz); 0: flat out")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--timeout", o.timeout_s, "s to wait for each reply (re-sent every 0.25 s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--wait", o.wait_s, "s to wait for the server at start")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--linger", o.linger_s,
                 "s to keep reading replies after the last one (counting other clients')")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--transport", o.transport,
                 "loopback: UDP on 127.0.0.1 to a server on deploy/cyclonedds-loopback.xml; "
                 "default: Fast DDS's defaults or its XML profile (FASTRTPS_DEFAULT_PROFILES_FILE)")
      ->capture_default_str();
  app.add_flag("--no-partition", o.no_partition,
               "leave the reply reader in the default partition only (no opt-in: the reader "
               "receives every unrouted client's replies)");
  app.add_flag("--json", o.json, "one JSON document on stdout");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "trajlib-fastdds: INVALID_ARGUMENT: " << e.what() << "\n";
    bool json = false;  // the flag may not have been parsed yet
    for (int i = 1; i < argc; ++i) json = json || std::string(argv[i]) == "--json";
    if (json) {
      std::cout << nlohmann::json{{"error", {{"code", "INVALID_ARGUMENT"}, {"message", e.what()}}}}
                       .dump(2)
                << "\n";
    }
    return 1;
  }
  return trajlib::fastdds::Run(o);
}
