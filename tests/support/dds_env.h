// Test support: a private DDS domain per test process, on the project's loopback profile.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <string>

namespace trajlib::testing {

/// The project source folder (ctest sets TRAJLIB_SOURCE; falls back to the compile-time path).
inline std::string SourceDir() {
  const char* s = std::getenv("TRAJLIB_SOURCE");
  return s != nullptr ? s : TRAJLIB_SOURCE_DIR;
}

/// The folder of trajlib's executables (ctest sets TRAJLIB_BIN).
inline std::string BinDir() {
  const char* s = std::getenv("TRAJLIB_BIN");
  return s != nullptr ? s : TRAJLIB_BIN_DIR;
}

/// Points Cyclone at deploy/cyclonedds-loopback.xml unless CYCLONEDDS_URI is already set.
inline void UseLoopbackProfile() {
  const std::string uri = "file://" + SourceDir() + "/deploy/cyclonedds-loopback.xml";
  setenv("CYCLONEDDS_URI", uri.c_str(), 0);
}

/// A DDS domain id of this test process's own, so that tests running in parallel never see
/// each other's servers: derived from the process id, in 1..200.
inline uint32_t PrivateDomainId() { return 1 + static_cast<uint32_t>(getpid() % 200); }

}  // namespace trajlib::testing
