// Lowering the scheduling priority of one thread: the server's worker threads give way to the
// DDS threads that answer policy queries inline when both want the same few cores.
#pragma once

namespace trajlib::dds {

/// How a thread runs against the others of its process. Linux keeps both per thread, and the
/// threads a thread starts later inherit them.
struct ThreadPriority {
  /// Raise the thread's nice value by this (0..19): under contention it gets a smaller share.
  int nice = 0;
  /// Linux's SCHED_IDLE class: the thread runs only when no thread of the normal class wants
  /// the CPU, and a waking normal thread preempts it at once. A busy machine can starve it.
  bool idle = false;

  bool valid() const { return nice >= 0 && nice <= 19; }
  bool lowered() const { return nice > 0 || idle; }
};

/// Applies `priority` to the calling thread (nothing for the default). Needs no privilege: a
/// thread may always lower its own priority. Returns false when the kernel refused (the
/// thread then keeps what it had: it only yields less).
bool LowerThisThreadPriority(const ThreadPriority& priority);

}  // namespace trajlib::dds
