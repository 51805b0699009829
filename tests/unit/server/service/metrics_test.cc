// Tests of the server's metrics: the latency histogram and its percentiles, the counters, and
// the Prometheus text, on known inputs.
#include "server/service/metrics.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "idl/status.h"
#include "server/service/metrics_text.h"

namespace trajlib::service {
namespace {

constexpr int64_t kSecond = 1'000'000'000;

TEST(LatencyWindowTest, EveryBucketHoldsItsDurationsWithinAnEighth) {
  for (uint64_t ns = 0; ns < 200'000; ns += (ns < 1000 ? 1 : 97)) {
    const size_t b = LatencyWindow::Bucket(ns);
    ASSERT_LT(b, LatencyWindow::kBuckets);
    const uint64_t upper = LatencyWindow::UpperBound(b);
    EXPECT_GT(upper, ns) << ns;
    EXPECT_LE(static_cast<double>(upper), static_cast<double>(ns) * 1.125 + 1) << ns;
    if (b > 0) {
      EXPECT_LE(LatencyWindow::UpperBound(b - 1), ns) << ns;  // the first that fits
    }
  }
  // Up to 2^40 ns; longer ones in the last bucket.
  EXPECT_EQ(LatencyWindow::Bucket(uint64_t{1} << 40), LatencyWindow::kBuckets - 1);
  EXPECT_EQ(LatencyWindow::Bucket(UINT64_MAX), LatencyWindow::kBuckets - 1);
  EXPECT_EQ(LatencyWindow::UpperBound(LatencyWindow::kBuckets - 1), uint64_t{1} << 40);
}

TEST(LatencyWindowTest, PercentilesOfKnownDurations) {
  LatencyWindow w;
  const int64_t now = 1000 * kSecond + 5;
  // 1, 2, ..., 1000 us, spread over the last ten seconds.
  for (uint64_t us = 1; us <= 1000; ++us) {
    w.Record(us * 1000, now - static_cast<int64_t>(us % 10) * kSecond);
  }
  const LatencyWindow::Summary s = w.Summarise(now);
  EXPECT_EQ(s.count, 1000u);
  EXPECT_EQ(s.max_ns, 1'000'000u);
  // Each figure is its bucket's upper bound: at or above the exact one, within 12.5 %.
  EXPECT_GE(s.p50_ns, 500'000u);
  EXPECT_LE(s.p50_ns, 562'500u);
  EXPECT_GE(s.p90_ns, 900'000u);
  EXPECT_LE(s.p90_ns, 1'012'500u);
  EXPECT_GE(s.p99_ns, 990'000u);
  EXPECT_LE(s.p99_ns, 1'000'000u);  // never above the max
}

TEST(LatencyWindowTest, CoversTheLastMinuteOnly) {
  LatencyWindow w;
  const int64_t t0 = 5000 * kSecond;
  w.Record(1000, t0);
  w.Record(3000, t0 + 30 * kSecond);
  EXPECT_EQ(w.Summarise(t0 + 59 * kSecond).count, 2u);
  const LatencyWindow::Summary later = w.Summarise(t0 + 60 * kSecond);  // t0's second is out
  EXPECT_EQ(later.count, 1u);
  EXPECT_EQ(later.max_ns, 3000u);
  EXPECT_EQ(w.Summarise(t0 + 90 * kSecond).count, 0u);
  EXPECT_EQ(w.Summarise(t0 + 90 * kSecond).p99_ns, 0u);
  // A slot used again a minute later starts empty.
  w.Record(2000, t0 + 60 * kSecond);
  const LatencyWindow::Summary reused = w.Summarise(t0 + 60 * kSecond);
  EXPECT_EQ(reused.count, 2u);  // t0 + 30 s and t0 + 60 s
  EXPECT_EQ(reused.max_ns, 3000u);
}

TEST(MetricsTest, CountsRequestsPerServiceAndErrorsPerCode) {
  Metrics m;
  const size_t policy = m.AddService("policy");
  const size_t library = m.AddService("library");
  for (int i = 0; i < 5; ++i) m.Count(policy, 0);
  m.Count(policy, static_cast<int32_t>(StatusCode::kNotFound));
  m.Count(library, static_cast<int32_t>(StatusCode::kInvalidArgument));
  m.Count(library, static_cast<int32_t>(StatusCode::kInvalidArgument));
  m.Count(library, 99);  // not a code: UNKNOWN
  m.RecordPolicy(40'000, 7 * kSecond);
  const records::ServerMetrics s = m.Snapshot(7 * kSecond);
  EXPECT_TRUE(s.enabled());
  EXPECT_EQ(s.requests().size(), 2u);
  EXPECT_EQ(s.requests().at("policy"), 6u);
  EXPECT_EQ(s.requests().at("library"), 3u);
  EXPECT_EQ(s.errors().size(), 3u);
  EXPECT_EQ(s.errors().at("NOT_FOUND"), 1u);
  EXPECT_EQ(s.errors().at("INVALID_ARGUMENT"), 2u);
  EXPECT_EQ(s.errors().at("UNKNOWN"), 1u);
  EXPECT_EQ(s.policy_latency().count(), 1u);
  EXPECT_DOUBLE_EQ(s.policy_latency().max_s(), 40e-6);
  EXPECT_EQ(s.policy_latency().window_s(), 60);
}

TEST(MetricsTest, DisabledCountsNothing) {
  Metrics m(false);
  const size_t policy = m.AddService("policy");
  m.Count(policy, 0);
  m.Count(policy, 2);
  m.RecordPolicy(1000, kSecond);
  const records::ServerMetrics s = m.Snapshot(kSecond);
  EXPECT_FALSE(s.enabled());
  EXPECT_EQ(s.requests().at("policy"), 0u);
  EXPECT_TRUE(s.errors().empty());
  EXPECT_EQ(s.policy_latency().count(), 0u);
}

TEST(MetricsTest, ReportsQueuesUntilCleared) {
  Metrics m;
  m.AddService("policy");
  const size_t grow = m.AddService("grow");
  m.SetQueue(grow, [] { return QueueDepth{2, 5}; });
  records::ServerMetrics s = m.Snapshot(kSecond);
  ASSERT_EQ(s.planner_queues_size(), 1);
  EXPECT_EQ(s.planner_queues(0).service(), "grow");
  EXPECT_EQ(s.planner_queues(0).length(), 2u);
  EXPECT_EQ(s.planner_queues(0).max_last_minute(), 5u);
  m.ClearQueue(grow);
  EXPECT_EQ(m.Snapshot(kSecond).planner_queues_size(), 0);
}

TEST(MetricsTest, ReportsTheRequestBound) {
  Metrics m;
  EXPECT_EQ(m.Snapshot(kSecond).request_bytes_max(), 0u);  // no bound object: unset
  dds::RequestBudget budget(1000);
  m.SetRequestBudget(&budget);
  ASSERT_TRUE(budget.TryAcquire(600));
  EXPECT_FALSE(budget.TryAcquire(600));
  const records::ServerMetrics s = m.Snapshot(kSecond);
  EXPECT_EQ(s.request_bytes_held(), 600u);
  EXPECT_EQ(s.request_bytes_max(), 1000u);
  EXPECT_EQ(s.requests_over_bound(), 1u);
  budget.Release(600);
}

TEST(PrometheusTextTest, NamesEachFigureWithHelpAndType) {
  records::ServerMetrics m;
  m.set_enabled(true);
  (*m.mutable_requests())["policy"] = 1001;
  (*m.mutable_requests())["library"] = 4;
  (*m.mutable_errors())["INVALID_ARGUMENT"] = 3;
  m.mutable_policy_latency()->set_count(1001);
  m.mutable_policy_latency()->set_p99_s(2.5e-5);
  records::PlannerQueue* q = m.add_planner_queues();
  q->set_service("grow");
  q->set_length(1);
  q->set_max_last_minute(3);
  m.set_store_bytes(61808);
  m.set_libraries_stored(3);
  m.set_libraries_loaded(2);
  m.set_libraries_not_served(1);
  m.set_request_bytes_held(4096);
  m.set_request_bytes_max(268435456);
  m.set_requests_over_bound(7);
  const std::string text = PrometheusText(m);
  for (const char* line : {
           "# TYPE trajlib_requests_total counter\n",
           "trajlib_requests_total{service=\"policy\"} 1001\n",
           "trajlib_requests_total{service=\"library\"} 4\n",
           "# TYPE trajlib_errors_total counter\n",
           "trajlib_errors_total{code=\"INVALID_ARGUMENT\"} 3\n",
           "# TYPE trajlib_policy_latency_seconds gauge\n",
           "trajlib_policy_latency_seconds{quantile=\"0.99\"} 2.5e-05\n",
           "trajlib_policy_queries_last_minute 1001\n",
           "trajlib_planner_queue_length{service=\"grow\"} 1\n",
           "trajlib_planner_queue_max_last_minute{service=\"grow\"} 3\n",
           "# TYPE trajlib_store_bytes gauge\n",
           "trajlib_store_bytes 61808\n",
           "trajlib_libraries{state=\"stored\"} 3\n",
           "trajlib_libraries{state=\"loaded\"} 2\n",
           "trajlib_libraries{state=\"not_served\"} 1\n",
           "trajlib_metrics_enabled 1\n",
           "trajlib_request_bytes_held 4096\n",
           "trajlib_request_bytes_max 268435456\n",
           "# TYPE trajlib_requests_over_bound_total counter\n",
           "trajlib_requests_over_bound_total 7\n",
       }) {
    EXPECT_NE(text.find(line), std::string::npos) << line << " not in:\n" << text;
  }
  // Every metric has its HELP line right before its TYPE line.
  size_t types = 0;
  for (size_t at = text.find("# TYPE "); at != std::string::npos;
       at = text.find("# TYPE ", at + 1)) {
    ++types;
    const size_t help = text.rfind("# HELP ", at);
    ASSERT_NE(help, std::string::npos);
    EXPECT_EQ(text.find('\n', help) + 1, at);
  }
  EXPECT_EQ(types, 12u);
  // Label values are escaped.
  records::ServerMetrics odd;
  (*odd.mutable_requests())["a\"b\\c"] = 1;
  EXPECT_NE(PrometheusText(odd).find("{service=\"a\\\"b\\\\c\"} 1\n"), std::string::npos);
}

}  // namespace
}  // namespace trajlib::service
