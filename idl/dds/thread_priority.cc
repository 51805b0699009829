// Lowering one thread's priority (see thread_priority.h).
#include "idl/dds/thread_priority.h"

#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>

namespace trajlib::dds {

bool LowerThisThreadPriority(const ThreadPriority& priority) {
  const auto tid = static_cast<pid_t>(syscall(SYS_gettid));
  bool ok = true;
  if (priority.nice > 0) {
    errno = 0;
    const int now = getpriority(PRIO_PROCESS, static_cast<id_t>(tid));
    ok = !(now == -1 && errno != 0) &&
         setpriority(PRIO_PROCESS, static_cast<id_t>(tid), now + priority.nice) == 0;
  }
  if (priority.idle) {
    sched_param none{};
    ok = sched_setscheduler(tid, SCHED_IDLE, &none) == 0 && ok;
  }
  return ok;
}

}  // namespace trajlib::dds
