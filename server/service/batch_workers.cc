// The server's batch workers (see batch_workers.h).
#include "server/service/batch_workers.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>

namespace trajlib::service {

Status CheckJoinedWork(const storage::WorkBatch& open, std::string_view kind, std::string_view spec,
                       uint32_t items, std::string_view what) {
  std::string name(what);
  name.push_back(' ');
  name.append(std::to_string(open.key.client));
  name.push_back(':');
  name.append(std::to_string(open.key.request));
  if (open.kind != kind) {
    return Status::FailedPrecondition(name + " names work of another kind (" + open.kind + ")");
  }
  if (open.spec != spec || open.items != items) {
    return Status::FailedPrecondition(
        name + " names work of another request (another spec); a new request needs a new id");
  }
  return Status::Ok();
}

BatchWorkers::BatchWorkers(storage::Store* store, const BatchWorkerOptions& options, WorkRunner run)
    : store_(store), options_(options), run_(std::move(run)) {}

void BatchWorkers::Wake() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_) return;
  if (!started_) {
    started_ = true;
    for (int i = 0; i < std::max(1, options_.threads); ++i) {
      threads_.emplace_back([this] { Work(); });
    }
    threads_.emplace_back([this] { KeepLeases(); });
  }
  ++generation_;
  wake_.notify_all();
}

void BatchWorkers::HandOn(const HeldWork& held) {
  const StatusOr<bool> ended = store_->RenewWork(held.item, 0);
  if (!ended.ok())
    spdlog::warn("batch work: cannot hand an item on: {}", ended.status().ToString());
}

void BatchWorkers::StopBatch(storage::RequestKey batch) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& h : held_) {
    if (h->item.batch.client == batch.client && h->item.batch.request == batch.request) {
      h->cancelled = true;
      h->stop = true;
    }
  }
}

void BatchWorkers::Halt() {
  std::lock_guard<std::mutex> lock(mutex_);
  halted_ = true;
  for (const auto& h : held_) h->stop = true;
  wake_.notify_all();
}

void BatchWorkers::Stop() {
  std::vector<std::thread> threads;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    for (const auto& h : held_) h->stop = true;
    wake_.notify_all();
    threads.swap(threads_);
  }
  for (std::thread& t : threads) t.join();
}

std::size_t BatchWorkers::held() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return held_.size();
}

bool BatchWorkers::Holds(storage::RequestKey batch, uint32_t index) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (claiming_ > 0) return true;  // the claim in flight may be of it
  return std::any_of(held_.begin(), held_.end(), [&](const std::shared_ptr<HeldWork>& h) {
    return h->item.batch.client == batch.client && h->item.batch.request == batch.request &&
           h->item.index == index;
  });
}

uint64_t BatchWorkers::ended() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ended_;
}

void BatchWorkers::WaitEnded(uint64_t seen, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  ended_cv_.wait_for(lock, timeout, [&] { return ended_ != seen; });
}

void BatchWorkers::Work() {
  uint64_t seen = 0;
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_ || halted_) return;  // claims nothing more (Stop joins the thread)
      seen = generation_;
      if (options_.stopping != nullptr && options_.stopping->load(std::memory_order_relaxed)) {
        return;  // the server stops: its workers take nothing more
      }
      ++claiming_;
    }
    StatusOr<std::optional<storage::WorkItem>> claimed =
        store_->ClaimWork(options_.claims.owner, options_.claims.lease.count(), {}, options_.kind);
    if (!claimed.ok() || !claimed->has_value()) {
      std::lock_guard<std::mutex> lock(mutex_);
      --claiming_;
    }
    if (!claimed.ok()) {
      spdlog::warn("batch work: cannot claim: {}", claimed.status().ToString());
    } else if (claimed->has_value()) {
      auto held = std::make_shared<HeldWork>();
      held->item = std::move(**claimed);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (stopping_ || halted_) held->stop = true;
        held_.push_back(held);
        --claiming_;
      }
      if (held->item.attempts > 1) {
        spdlog::info("batch work {}:{} item {}: taken over (claim {})", held->item.batch.client,
                     held->item.batch.request, held->item.index, held->item.attempts);
      }
      run_(*held);
      std::lock_guard<std::mutex> lock(mutex_);
      held_.erase(std::find(held_.begin(), held_.end(), held));
      ++ended_;
      ended_cv_.notify_all();
      continue;  // more work, perhaps
    }
    std::unique_lock<std::mutex> lock(mutex_);
    const auto woken = [&] { return stopping_ || halted_ || generation_ != seen; };
    if (options_.claims.poll.count() > 0) {
      wake_.wait_for(lock, options_.claims.poll, woken);
    } else {
      wake_.wait(lock, woken);
    }
  }
}

void BatchWorkers::KeepLeases() {
  const auto period = std::max(std::chrono::milliseconds(1), options_.claims.lease / 4);
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    wake_.wait_for(lock, period, [&] { return stopping_; });
    if (stopping_) return;
    const std::vector<std::shared_ptr<HeldWork>> held = held_;
    lock.unlock();
    for (const auto& h : held) {
      if (h->stop) continue;
      StatusOr<bool> cancelled = store_->RenewWork(h->item, options_.claims.lease.count());
      if (cancelled.ok()) {
        if (*cancelled) {
          h->cancelled = true;
          h->stop = true;
        }
      } else if (cancelled.status().code() == StatusCode::kFailedPrecondition) {
        spdlog::warn("batch work: {}", cancelled.status().message());
        h->lost = true;
        h->stop = true;
      } else {
        // The store is away for now (a lost connection): renewed at the next turn, or lost.
        spdlog::warn("batch work: cannot renew a lease: {}", cancelled.status().ToString());
      }
    }
    lock.lock();
  }
}

}  // namespace trajlib::service
