// The server's metrics as Prometheus text (the exposition format, version 0.0.4).
#pragma once

#include <string>

#include "records.pb.h"  // generated from idl/records.proto

namespace trajlib::service {

/// `m` as Prometheus text, each metric with its HELP and TYPE lines:
/// trajlib_requests_total{service} and trajlib_errors_total{code} (counters since the server
/// started; every service, only the codes seen), trajlib_policy_latency_seconds{quantile}
/// (gauges of the last minute: quantiles 0.5, 0.9, 0.99 and 1, the max) and
/// trajlib_policy_queries_last_minute,
/// trajlib_planner_queue_length{service} and trajlib_planner_queue_max_last_minute{service},
/// trajlib_store_bytes, trajlib_libraries{state="stored"|"loaded"|"not_served"}, and
/// trajlib_metrics_enabled. Label values are escaped (backslash, quote, line break).
std::string PrometheusText(const records::ServerMetrics& m);

}  // namespace trajlib::service
