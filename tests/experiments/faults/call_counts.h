// Counting calls by how they ended, and their latency (the fault experiments' tallies).
#pragma once

#include <algorithm>
#include <cstdint>
#include <mutex>
#include <vector>

#include "idl/status.h"
#include "tests/experiments/faults/loss_run.h"

namespace trajlib::faults {

/// Thread-safe tally of calls into a CallCounts.
class CallTally {
 public:
  void Add(const Status& status, double ms) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++counts_.sent;
    if (status.ok()) {
      ++counts_.answered;
      ms_.push_back(ms);
    } else if (status.code() == StatusCode::kDeadlineExceeded) {
      ++counts_.timed_out;
    } else {
      if (counts_.other++ == 0) counts_.first_other = status.ToString();
    }
  }
  CallCounts Counts() {
    std::lock_guard<std::mutex> lock(mutex_);
    CallCounts c = counts_;
    if (!ms_.empty()) {
      std::sort(ms_.begin(), ms_.end());
      auto at = [&](double q) { return ms_[static_cast<size_t>(q * (ms_.size() - 1))]; };
      c.p50_ms = at(0.5);
      c.p99_ms = at(0.99);
      c.max_ms = ms_.back();
    }
    return c;
  }

 private:
  std::mutex mutex_;
  CallCounts counts_;
  std::vector<double> ms_;
};

}  // namespace trajlib::faults
