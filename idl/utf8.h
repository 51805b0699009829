// UTF-8 well-formedness (RFC 3629: no overlong forms, no surrogates, nothing past U+10FFFF).
// The records' text fields are protobuf `string`s, which must be UTF-8: a record holding other
// bytes is written with a logged error and then refused when it is read back. Pictures need it
// too: Cairo stops drawing at the first string that is not UTF-8.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace trajlib {

/// The length of the well-formed UTF-8 sequence at the front of `text`, or 0 when it does not
/// begin with one (or is empty).
inline std::size_t Utf8SequenceLength(std::string_view text) {
  if (text.empty()) return 0;
  const auto* b = reinterpret_cast<const unsigned char*>(text.data());
  const unsigned char c = b[0];
  std::size_t len = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the range of the second byte
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) {
    len = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    len = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    len = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (text.size() < len) return 0;
  if (b[1] < lo || b[1] > hi) return 0;
  for (std::size_t k = 2; k < len; ++k) {
    if (b[k] < 0x80 || b[k] > 0xBF) return 0;
  }
  return len;
}

/// The offset of the first byte of `text` that does not begin a well-formed UTF-8 sequence, or
/// std::string_view::npos when all of it is UTF-8.
inline std::size_t FirstNonUtf8(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t len = Utf8SequenceLength(text.substr(i));
    if (len == 0) return i;
    i += len;
  }
  return std::string_view::npos;
}

/// `text` with each byte that does not begin a well-formed sequence replaced by `replacement`.
inline std::string ReplaceNonUtf8(std::string_view text, char replacement = '?') {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t len = Utf8SequenceLength(text.substr(i));
    if (len == 0) {
      out.push_back(replacement);
      ++i;
    } else {
      out.append(text.substr(i, len));
      i += len;
    }
  }
  return out;
}

}  // namespace trajlib
