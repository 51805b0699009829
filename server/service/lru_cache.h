// A small cache of shared, immutable objects that keeps the most recently used few.
#pragma once

#include <cstddef>
#include <list>
#include <memory>
#include <utility>

namespace trajlib::service {

/// Holds at most `capacity` values; inserting into a full cache drops the least recently used
/// one (a caller still holding it keeps it alive). Meant for planning contexts built from a
/// request's parameters (a terrain and a slope limit, a maze layout), which are large and which
/// a client could otherwise make the server build and keep without end. Linear lookup: the
/// capacity is a handful. Not thread-safe; callers lock.
template <typename Key, typename Value>
class LruCache {
 public:
  explicit LruCache(size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}

  /// The value for `key`, now the most recently used; nullptr when there is none.
  std::shared_ptr<const Value> Find(const Key& key) {
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->first == key) {
        entries_.splice(entries_.begin(), entries_, it);
        return entries_.front().second;
      }
    }
    return nullptr;
  }

  /// A value whose key satisfies `pred`, the most recently used such, left where it is in the
  /// order; nullptr when there is none.
  template <typename Pred>
  std::shared_ptr<const Value> FindIf(Pred pred) const {
    for (const auto& e : entries_) {
      if (pred(e.first)) return e.second;
    }
    return nullptr;
  }

  /// Stores `value` under `key` unless a value is there already; returns the one kept (so that
  /// two threads that built the same value at once end up sharing the first).
  std::shared_ptr<const Value> Insert(Key key, std::shared_ptr<const Value> value) {
    if (std::shared_ptr<const Value> there = Find(key)) return there;
    entries_.emplace_front(std::move(key), std::move(value));
    while (entries_.size() > capacity_) entries_.pop_back();
    return entries_.front().second;
  }

  /// Drops every value whose key satisfies `pred`.
  template <typename Pred>
  void EraseIf(Pred pred) {
    entries_.remove_if([&](const auto& e) { return pred(e.first); });
  }

  size_t size() const { return entries_.size(); }
  size_t capacity() const { return capacity_; }

 private:
  size_t capacity_;
  std::list<std::pair<Key, std::shared_ptr<const Value>>> entries_;  // most recent first
};

}  // namespace trajlib::service
