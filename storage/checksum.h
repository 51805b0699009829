// The checksum every stored record carries (storage/README.md): internal to trajlib_storage.
#pragma once

#include <cstdint>
#include <string_view>

namespace trajlib::storage {

/// 64-bit FNV-1a of `bytes`: cheap, and enough to tell a damaged row from a good one (not an
/// adversary).
inline uint64_t Fnv1a64(std::string_view bytes) {
  uint64_t h = 0xcbf29ce484222325u;
  for (char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3u;
  }
  return h;
}

/// Fnv1a64 as the signed integer a checksum column holds.
inline int64_t Checksum(std::string_view bytes) { return static_cast<int64_t>(Fnv1a64(bytes)); }

}  // namespace trajlib::storage
