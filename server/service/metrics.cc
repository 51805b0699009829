// The server's own figures.
#include "server/service/metrics.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <utility>

#include "idl/status.h"

namespace trajlib::service {

size_t LatencyWindow::Bucket(uint64_t ns) {
  if (ns < 16) return static_cast<size_t>(ns);
  const int e = std::bit_width(ns) - 1;  // 4 .. 63
  if (e >= 40) return kBuckets - 1;
  const size_t sub = static_cast<size_t>(ns >> (e - 3)) & 7;
  return 16 + static_cast<size_t>(e - 4) * 8 + sub;
}

uint64_t LatencyWindow::UpperBound(size_t bucket) {
  if (bucket < 16) return bucket + 1;
  const size_t e = 4 + (bucket - 16) / 8;
  const uint64_t sub = (bucket - 16) % 8;
  return (9 + sub) << (e - 3);
}

void LatencyWindow::Record(uint64_t ns, int64_t now_ns) {
  const int64_t second = now_ns / 1'000'000'000;
  Slot& slot = slots_[static_cast<size_t>(second % kSlots)];
  int64_t seen = slot.second.load(std::memory_order_acquire);
  if (seen < second) {
    // Empty, or last used kSlots seconds ago or more: mark it, clear it, name its new second.
    // (-1, the mark, is below every second: a writer meeting another's turn-over clears again.)
    if (slot.second.compare_exchange_strong(seen, -1, std::memory_order_acq_rel)) {
      for (std::atomic<uint32_t>& b : slot.buckets) b.store(0, std::memory_order_relaxed);
      slot.max_ns.store(0, std::memory_order_relaxed);
      slot.second.store(second, std::memory_order_release);
    }
  }
  slot.buckets[Bucket(ns)].fetch_add(1, std::memory_order_relaxed);
  uint64_t max = slot.max_ns.load(std::memory_order_relaxed);
  while (ns > max && !slot.max_ns.compare_exchange_weak(max, ns, std::memory_order_relaxed)) {
  }
}

LatencyWindow::Summary LatencyWindow::Summarise(int64_t now_ns) const {
  const int64_t second = now_ns / 1'000'000'000;
  std::array<uint64_t, kBuckets> counts{};
  Summary s;
  for (const Slot& slot : slots_) {
    const int64_t at = slot.second.load(std::memory_order_acquire);
    if (at < 0 || at > second || at <= second - kSlots) continue;
    for (size_t b = 0; b < kBuckets; ++b) {
      const uint32_t n = slot.buckets[b].load(std::memory_order_relaxed);
      counts[b] += n;
      s.count += n;
    }
    s.max_ns = std::max(s.max_ns, slot.max_ns.load(std::memory_order_relaxed));
  }
  if (s.count == 0) return s;
  auto percentile = [&](double q) {
    const uint64_t rank =
        std::max<uint64_t>(1, static_cast<uint64_t>(std::ceil(q * static_cast<double>(s.count))));
    uint64_t seen = 0;
    for (size_t b = 0; b < kBuckets; ++b) {
      seen += counts[b];
      if (seen >= rank) return std::min(UpperBound(b), s.max_ns);
    }
    return s.max_ns;
  };
  s.p50_ns = percentile(0.50);
  s.p90_ns = percentile(0.90);
  s.p99_ns = percentile(0.99);
  return s;
}

size_t Metrics::AddService(std::string_view name) {
  if (services_ >= kMaxServices) return kMaxServices;
  names_[services_] = std::string(name);
  return services_++;
}

void Metrics::SetQueue(size_t service, std::function<QueueDepth()> probe) {
  if (service >= kMaxServices) return;
  std::lock_guard<std::mutex> lock(queues_mutex_);
  queues_[service] = std::move(probe);
}

void Metrics::ClearQueue(size_t service) {
  if (service >= kMaxServices) return;
  std::lock_guard<std::mutex> lock(queues_mutex_);
  queues_[service] = nullptr;
}

records::ServerMetrics Metrics::Snapshot(int64_t now_ns) const {
  records::ServerMetrics m;
  m.set_enabled(enabled_);
  for (size_t k = 0; k < services_; ++k) {
    (*m.mutable_requests())[names_[k]] = requests_[k].load(std::memory_order_relaxed);
  }
  for (size_t c = 1; c < kCodes; ++c) {
    const uint64_t n = codes_[c].load(std::memory_order_relaxed);
    if (n == 0) continue;
    const std::string name(c == kCodes - 1 ? std::string_view("UNKNOWN")
                                           : StatusCodeName(static_cast<StatusCode>(c)));
    (*m.mutable_errors())[name] += n;
  }
  const LatencyWindow::Summary s = policy_latency_.Summarise(now_ns);
  records::PolicyLatency* l = m.mutable_policy_latency();
  l->set_count(s.count);
  l->set_p50_s(static_cast<double>(s.p50_ns) * 1e-9);
  l->set_p90_s(static_cast<double>(s.p90_ns) * 1e-9);
  l->set_p99_s(static_cast<double>(s.p99_ns) * 1e-9);
  l->set_max_s(static_cast<double>(s.max_ns) * 1e-9);
  l->set_window_s(static_cast<double>(LatencyWindow::kSlots));
  if (budget_ != nullptr) {
    m.set_request_bytes_held(budget_->held());
    m.set_request_bytes_max(budget_->max_bytes());
    m.set_requests_over_bound(budget_->refused());
  }
  std::lock_guard<std::mutex> lock(queues_mutex_);
  for (size_t k = 0; k < services_; ++k) {
    if (!queues_[k]) continue;
    const QueueDepth d = queues_[k]();
    records::PlannerQueue* q = m.add_planner_queues();
    q->set_service(names_[k]);
    q->set_length(d.length);
    q->set_max_last_minute(d.max_last_minute);
  }
  return m;
}

int64_t Metrics::NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace trajlib::service
