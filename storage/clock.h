// The clock the store stamps records with. Internal to trajlib_storage.
#pragma once

#include <chrono>
#include <cstdint>

namespace trajlib::storage {

/// Wall-clock time, ms since the Unix epoch.
inline int64_t NowUnixMs() {
  using std::chrono::duration_cast;
  using std::chrono::milliseconds;
  return duration_cast<milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace trajlib::storage
