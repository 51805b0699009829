// RAII ownership of Cyclone DDS entities, and typed samples whose contents are freed for you.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <utility>

#include "idl/status.h"

namespace trajlib::dds {

/// Owns one dds_entity_t and deletes it (with its children) on destruction.
/// Move-only. Not thread-safe: one owner at a time.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      Reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  ~Entity() { Reset(); }

  dds_entity_t get() const { return handle_; }
  bool valid() const { return handle_ > 0; }
  /// Deletes the entity now. Blocks until listeners running on it have returned.
  void Reset();

 private:
  dds_entity_t handle_ = 0;
};

/// Wraps a call that returns an entity handle or a negative error.
StatusOr<Entity> MakeEntity(dds_entity_t rc, std::string_view call);

/// A zero-initialised generated sample type T whose dynamically allocated contents (sequence
/// buffers) are released on destruction through its topic descriptor. Move-only.
template <typename T>
class Sample {
 public:
  explicit Sample(const dds_topic_descriptor_t* descriptor) : descriptor_(descriptor) {
    std::memset(&value_, 0, sizeof(value_));
  }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  Sample(Sample&& other) noexcept : descriptor_(other.descriptor_) {
    std::memcpy(&value_, &other.value_, sizeof(value_));
    std::memset(&other.value_, 0, sizeof(value_));
  }
  Sample& operator=(Sample&&) = delete;
  ~Sample() { dds_sample_free(&value_, descriptor_, DDS_FREE_CONTENTS); }

  T& operator*() { return value_; }
  const T& operator*() const { return value_; }
  T* operator->() { return &value_; }
  const T* operator->() const { return &value_; }
  T* get() { return &value_; }
  const T* get() const { return &value_; }

 private:
  const dds_topic_descriptor_t* descriptor_;
  T value_;
};

/// Copies `s` into a fixed-size char array of a generated type (a bounded IDL string),
/// truncating to N-1 bytes. Returns false if it had to truncate.
template <size_t N>
bool CopyString(char (&dst)[N], std::string_view s) {
  const size_t n = s.size() < N - 1 ? s.size() : N - 1;
  std::memcpy(dst, s.data(), n);
  dst[n] = '\0';
  return n == s.size();
}

/// The bounded string in `src` as a string_view (never reads past N bytes).
template <size_t N>
std::string_view ViewString(const char (&src)[N]) {
  return std::string_view(src, strnlen(src, N));
}

/// Sets a sequence to `n` elements copied from `data`, (re)allocating with dds_alloc only
/// when its capacity is too small. `Seq` is a generated dds_sequence_* type.
template <typename Seq, typename Elem>
void AssignSequence(Seq& seq, const Elem* data, uint32_t n) {
  if (seq._maximum < n) {
    if (seq._release && seq._buffer != nullptr) dds_free(seq._buffer);
    seq._buffer = static_cast<decltype(seq._buffer)>(dds_alloc(sizeof(Elem) * (n == 0 ? 1 : n)));
    seq._maximum = n;
    seq._release = true;
  }
  if (n > 0) std::memcpy(seq._buffer, data, sizeof(Elem) * n);
  seq._length = n;
}

}  // namespace trajlib::dds
