// Test support: a private DDS domain per test process, on the project's loopback profile.
#pragma once

#include <fcntl.h>
#include <sys/file.h>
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

namespace internal {
// The first id in 1..200 from `start` on whose lock file (/tmp/trajlib-test-domain-N.lock)
// this process can take, other than `except`; the lock is held until the process exits.
inline uint32_t LockDomainId(uint32_t start, uint32_t except) {
  for (uint32_t i = 0; i < 200; ++i) {
    const uint32_t d = 1 + (start + i) % 200;
    if (d == except) continue;
    const std::string path = "/tmp/trajlib-test-domain-" + std::to_string(d) + ".lock";
    const int fd = open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) return d;  // fd stays open: the lock is ours
    close(fd);
  }
  return 1 + (start == except ? start + 1 : start) % 200;
}
}  // namespace internal

/// A DDS domain id of this test process's own, so that tests running in parallel never see
/// each other's servers: the first id in 1..200, starting from one derived from the process id,
/// whose lock file (/tmp/trajlib-test-domain-N.lock) this process can take. The lock is held
/// until the process exits; ids from the process id alone collide when ctest runs many short
/// processes side by side.
inline uint32_t PrivateDomainId() {
  static const uint32_t domain = internal::LockDomainId(static_cast<uint32_t>(getpid()), 0);
  return domain;
}

/// A second domain id of this test process's own, other than PrivateDomainId(): for a test
/// with servers on two domains.
inline uint32_t SecondPrivateDomainId() {
  static const uint32_t domain =
      internal::LockDomainId(static_cast<uint32_t>(getpid()) + 1, PrivateDomainId());
  return domain;
}

}  // namespace trajlib::testing
