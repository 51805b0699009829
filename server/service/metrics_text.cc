// The server's metrics as Prometheus text.
#include "server/service/metrics_text.h"

#include <cstdint>
#include <cstdio>
#include <map>
#include <string_view>

namespace trajlib::service {
namespace {

std::string Escaped(std::string_view v) {
  std::string out;
  for (char c : v) {
    if (c == '\\' || c == '"') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

void Head(std::string* out, const char* name, const char* type, const char* help) {
  *out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " " + type + "\n";
}

void Sample(std::string* out, const char* name, std::string_view labels, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", value);
  *out += name;
  if (!labels.empty()) {
    *out += '{';
    *out += labels;
    *out += '}';
  }
  *out += ' ';
  *out += buf;
  *out += '\n';
}

void Sample(std::string* out, const char* name, std::string_view labels, uint64_t value) {
  *out += name;
  if (!labels.empty()) {
    *out += '{';
    *out += labels;
    *out += '}';
  }
  *out += ' ';
  *out += std::to_string(value);
  *out += '\n';
}

std::string Label(const char* key, std::string_view value) {
  return std::string(key) + "=\"" + Escaped(value) + "\"";
}

}  // namespace

std::string PrometheusText(const records::ServerMetrics& m) {
  std::string out;
  Head(&out, "trajlib_requests_total", "counter",
       "Requests handled per service since the server started.");
  // By name, so that the text is the same for the same figures.
  const std::map<std::string, uint64_t> requests(m.requests().begin(), m.requests().end());
  for (const auto& [service, n] : requests) {
    Sample(&out, "trajlib_requests_total", Label("service", service), n);
  }
  Head(&out, "trajlib_errors_total", "counter",
       "Replies with an error per status code since the server started.");
  const std::map<std::string, uint64_t> errors(m.errors().begin(), m.errors().end());
  for (const auto& [code, n] : errors) {
    Sample(&out, "trajlib_errors_total", Label("code", code), n);
  }
  const records::PolicyLatency& l = m.policy_latency();
  // Gauges, not a summary: the figures are of a sliding minute, and a summary's _count would
  // have to be a counter since the start.
  Head(&out, "trajlib_policy_latency_seconds", "gauge",
       "Policy query service time in the server over the last minute (quantile 1: the max).");
  Sample(&out, "trajlib_policy_latency_seconds", Label("quantile", "0.5"), l.p50_s());
  Sample(&out, "trajlib_policy_latency_seconds", Label("quantile", "0.9"), l.p90_s());
  Sample(&out, "trajlib_policy_latency_seconds", Label("quantile", "0.99"), l.p99_s());
  Sample(&out, "trajlib_policy_latency_seconds", Label("quantile", "1"), l.max_s());
  Head(&out, "trajlib_policy_queries_last_minute", "gauge",
       "Policy queries the latency figures cover (the last minute).");
  Sample(&out, "trajlib_policy_queries_last_minute", "", l.count());
  Head(&out, "trajlib_planner_queue_length", "gauge",
       "Requests waiting for a planner thread, per planning service.");
  for (const records::PlannerQueue& q : m.planner_queues()) {
    Sample(&out, "trajlib_planner_queue_length", Label("service", q.service()), q.length());
  }
  Head(&out, "trajlib_planner_queue_max_last_minute", "gauge",
       "The most requests waiting for a planner thread at once over the last minute.");
  for (const records::PlannerQueue& q : m.planner_queues()) {
    Sample(&out, "trajlib_planner_queue_max_last_minute", Label("service", q.service()),
           q.max_last_minute());
  }
  Head(&out, "trajlib_request_bytes_held", "gauge",
       "Bytes of requests taken and not yet answered (all services but the policy query).");
  Sample(&out, "trajlib_request_bytes_held", "", m.request_bytes_held());
  Head(&out, "trajlib_request_bytes_max", "gauge",
       "The bound on those bytes (trajlib-server --max-request-mib; 0: none).");
  Sample(&out, "trajlib_request_bytes_max", "", m.request_bytes_max());
  Head(&out, "trajlib_requests_over_bound_total", "counter",
       "Requests refused at once with RESOURCE_EXHAUSTED because the bound was spent.");
  Sample(&out, "trajlib_requests_over_bound_total", "", m.requests_over_bound());
  Head(&out, "trajlib_store_bytes", "gauge", "The store's files on disk, bytes.");
  Sample(&out, "trajlib_store_bytes", "", m.store_bytes());
  Head(&out, "trajlib_libraries", "gauge",
       "Libraries the store holds (stored), in memory (loaded), and stored but not served.");
  Sample(&out, "trajlib_libraries", Label("state", "stored"), m.libraries_stored());
  Sample(&out, "trajlib_libraries", Label("state", "loaded"), m.libraries_loaded());
  Sample(&out, "trajlib_libraries", Label("state", "not_served"), m.libraries_not_served());
  Head(&out, "trajlib_metrics_enabled", "gauge",
       "1 when the server counts requests, errors and latency (0: started without).");
  Sample(&out, "trajlib_metrics_enabled", "", uint64_t{m.enabled() ? 1u : 0u});
  return out;
}

}  // namespace trajlib::service
