// The transfer requests in flight (see transfer_jobs.h).
#include "server/service/transfer_jobs.h"

namespace trajlib::service {

void TransferJob::Report(const std::string& stage, std::size_t done, std::size_t total) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stage_ != stage) stage_ = stage;
  done_ = done;
  total_ = total;
}

TransferJob::Snapshot TransferJob::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return Snapshot{stage_, done_, total_, cancelled()};
}

std::shared_ptr<TransferJob> TransferJobs::Begin(Key key, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mutex_);
  PruneLocked(now);
  auto found = jobs_.find(key);
  if (found != jobs_.end()) return found->second;
  auto job = std::make_shared<TransferJob>();
  if (pending_.erase(key) > 0) job->Cancel();
  jobs_.emplace(key, job);
  return job;
}

void TransferJobs::End(Key key) {
  std::lock_guard<std::mutex> lock(mutex_);
  jobs_.erase(key);
}

std::shared_ptr<TransferJob> TransferJobs::Cancel(Key key, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mutex_);
  PruneLocked(now);
  auto found = jobs_.find(key);
  if (found != jobs_.end()) {
    found->second->Cancel();
    return found->second;
  }
  if (pending_.emplace(key, now).second) {
    pending_order_.emplace_back(now, key);
    while (pending_.size() > kMaxPending && !pending_order_.empty()) {
      const auto [when, oldest] = pending_order_.front();
      pending_order_.pop_front();
      auto entry = pending_.find(oldest);
      if (entry != pending_.end() && entry->second == when) pending_.erase(entry);
    }
  }
  return nullptr;
}

std::shared_ptr<TransferJob> TransferJobs::Find(Key key) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto found = jobs_.find(key);
  return found == jobs_.end() ? nullptr : found->second;
}

std::size_t TransferJobs::in_flight() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return jobs_.size();
}

std::size_t TransferJobs::pending_cancels() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_.size();
}

void TransferJobs::PruneLocked(Clock::time_point now) {
  while (!pending_order_.empty() && now - pending_order_.front().first > kPendingFor) {
    const auto [when, key] = pending_order_.front();
    pending_order_.pop_front();
    // Only when the entry is that cancel's (a key used up by Begin and cancelled again later
    // has a newer entry further back).
    auto found = pending_.find(key);
    if (found != pending_.end() && found->second == when) pending_.erase(found);
  }
  // Entries of cancels used up by Begin stay in the order until they age out; bound them too.
  while (pending_order_.size() > 4 * kMaxPending) pending_order_.pop_front();
}

}  // namespace trajlib::service
