// Reading typed values off fuzz input bytes, front to back (the fuzz entries' shared helper).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace trajlib::fuzz {

/// Consumes `data` from the front. Past the end every value is 0 (or empty); never fails.
/// Not thread-safe (a value type over borrowed bytes, which must outlive it).
class FuzzInput {
 public:
  FuzzInput(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  size_t remaining() const { return size_ - pos_; }

  uint8_t Byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  bool Bool() { return (Byte() & 1) != 0; }
  uint32_t U32() { return static_cast<uint32_t>(Bits(4)); }
  uint64_t U64() { return Bits(8); }
  int32_t I32() { return static_cast<int32_t>(U32()); }
  /// A double: its 8 bytes as they come (NaN, Inf, subnormals included) when the selector byte is
  /// odd, otherwise a small decimal-looking value (-12.8 .. 12.7 in steps of 0.1), so that
  /// inputs reach the code past the number checks.
  double Double() {
    if (Bool()) {
      const uint64_t bits = U64();
      double d;
      std::memcpy(&d, &bits, sizeof d);
      return d;
    }
    return static_cast<int8_t>(Byte()) * 0.1;
  }
  /// A string of at most `max_bytes` bytes: a length byte (255: up to max_bytes), then the bytes.
  std::string String(size_t max_bytes) {
    size_t n = Byte();
    if (n == 255) n = max_bytes;
    if (n > max_bytes) n = max_bytes;
    if (n > remaining()) n = remaining();
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return s;
  }
  /// At most `max_count` doubles: a count byte, then the values.
  std::vector<double> Doubles(size_t max_count) {
    size_t n = Byte();
    if (n > max_count) n = max_count;
    std::vector<double> v;
    for (size_t i = 0; i < n && remaining() > 0; ++i) v.push_back(Double());
    return v;
  }
  /// At most `max_count` 64-bit values: a count byte, then the values.
  std::vector<uint64_t> U64s(size_t max_count) {
    size_t n = Byte();
    if (n > max_count) n = max_count;
    std::vector<uint64_t> v;
    for (size_t i = 0; i < n && remaining() > 0; ++i) v.push_back(U64());
    return v;
  }
  /// Every byte not consumed yet.
  std::string_view Rest() {
    std::string_view r(reinterpret_cast<const char*>(data_ + pos_), remaining());
    pos_ = size_;
    return r;
  }

 private:
  uint64_t Bits(int bytes) {
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= static_cast<uint64_t>(Byte()) << (8 * i);
    return v;
  }

  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

}  // namespace trajlib::fuzz
