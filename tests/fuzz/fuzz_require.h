// A property a decoder promises, checked inside a fuzz entry: when it fails, that is a bug, and
// the entry aborts (libFuzzer and fuzz_corpus_tests report it as a crash).
#pragma once

#include <cstdio>
#include <cstdlib>

#include "idl/status.h"

namespace trajlib::fuzz {

/// Aborts with "fuzz: WHAT: STATUS" on stderr unless `ok`.
inline void Require(bool ok, const char* what, const Status& status) {
  if (ok) return;
  std::fprintf(stderr, "fuzz: %s: %s\n", what, status.ToString().c_str());
  std::abort();
}

}  // namespace trajlib::fuzz
