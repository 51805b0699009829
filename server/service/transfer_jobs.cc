// The transfer requests in flight (see transfer_jobs.h).
#include "server/service/transfer_jobs.h"

#include <algorithm>

namespace trajlib::service {
namespace {

int64_t UnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void TransferJob::Report(const std::string& stage, std::size_t done, std::size_t total) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stage_ != stage) stage_ = stage;
  done_ = done;
  total_ = total;
}

void TransferJob::ReportBatch(std::size_t terrains_done, std::size_t terrains_total,
                              uint64_t steps_matched) {
  std::lock_guard<std::mutex> lock(mutex_);
  terrains_done_ = terrains_done;
  terrains_total_ = terrains_total;
  steps_matched_ = steps_matched;
}

TransferJob::Snapshot TransferJob::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return Snapshot{stage_,         done_,           total_,        cancelled(),
                  terrains_done_, terrains_total_, steps_matched_};
}

std::shared_ptr<TransferJob> TransferJobs::Begin(Key key, Clock::time_point now, int op) {
  std::lock_guard<std::mutex> lock(mutex_);
  PruneLocked(now);
  auto found = jobs_.find(key);
  if (found != jobs_.end()) return found->second.job;
  auto job = std::make_shared<TransferJob>();
  if (pending_.erase(key) > 0) job->Cancel();
  jobs_.emplace(key, Running{job, op, UnixMs()});
  return job;
}

void TransferJobs::End(Key key, const std::string& status, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto found = jobs_.find(key);
  if (found == jobs_.end()) return;
  records::TransferJobEntry entry = Entry(key, *found->second.job);
  entry.set_op(found->second.op);
  entry.set_started_unix_ms(found->second.started_unix_ms);
  entry.set_finished_unix_ms(std::max(UnixMs(), found->second.started_unix_ms));
  entry.set_status(status);
  jobs_.erase(found);
  finished_.emplace_front(now, std::move(entry));
  while (finished_.size() > kMaxFinished) finished_.pop_back();
}

records::TransferJobEntry TransferJobs::Entry(Key key, const TransferJob& job) {
  const TransferJob::Snapshot s = job.snapshot();
  records::TransferJobEntry e;
  e.set_client_id(key.first);
  e.set_request_id(key.second);
  e.set_stage(s.stage);
  e.set_done(s.done);
  e.set_total(s.total);
  e.set_terrains_done(static_cast<uint32_t>(s.terrains_done));
  e.set_terrains_total(static_cast<uint32_t>(s.terrains_total));
  e.set_steps_matched(s.steps_matched);
  e.set_status("running");
  e.set_cancelled(s.cancelled);
  return e;
}

records::TransferJobList TransferJobs::List(Clock::time_point now) const {
  std::lock_guard<std::mutex> lock(mutex_);
  records::TransferJobList list;
  for (const auto& [key, running] : jobs_) {
    records::TransferJobEntry* e = list.add_jobs();
    *e = Entry(key, *running.job);
    e->set_op(running.op);
    e->set_started_unix_ms(running.started_unix_ms);
  }
  for (const auto& [when, entry] : finished_) {
    if (now - when > kFinishedFor) break;  // newest first: the rest are older
    *list.add_jobs() = entry;
  }
  return list;
}

std::shared_ptr<TransferJob> TransferJobs::Cancel(Key key, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mutex_);
  PruneLocked(now);
  auto found = jobs_.find(key);
  if (found != jobs_.end()) {
    found->second.job->Cancel();
    return found->second.job;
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
  return found == jobs_.end() ? nullptr : found->second.job;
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
