// Counts operator new on the calling thread, for tests of code that must not allocate.
#pragma once

#include <cstdint>

namespace trajlib::testing {

/// How many times this thread has called the global operator new so far. Linking
/// count_allocations.cc into a test replaces the global operator new and delete.
uint64_t AllocationsOnThisThread();

}  // namespace trajlib::testing
