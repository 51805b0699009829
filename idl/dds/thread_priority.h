// Lowering the scheduling priority of one thread: the server's worker threads give way to the
// DDS threads that answer policy queries inline when both want the same few cores.
#pragma once

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>

namespace trajlib::dds {

/// Raises the calling thread's nice value by `increment` (0: nothing; Linux keeps a nice value
/// per thread, and threads it starts later inherit it). Needs no privilege: a thread may always
/// lower its own priority. Returns false when the kernel refused (the thread keeps its priority).
inline bool LowerThisThreadPriority(int increment) {
  if (increment <= 0) return true;
  const auto tid = static_cast<id_t>(syscall(SYS_gettid));
  errno = 0;
  const int now = getpriority(PRIO_PROCESS, tid);
  if (now == -1 && errno != 0) return false;
  return setpriority(PRIO_PROCESS, tid, now + increment) == 0;
}

}  // namespace trajlib::dds
