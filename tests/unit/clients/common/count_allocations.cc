// The replaced global operator new and delete behind AllocationsOnThisThread(). In a file of
// their own, so that the compiler does not inline them into the code under test.
#include "tests/unit/clients/common/count_allocations.h"

#include <cstdlib>
#include <new>

namespace {
thread_local uint64_t allocations = 0;
}  // namespace

void* operator new(std::size_t size) {
  ++allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace trajlib::testing {

uint64_t AllocationsOnThisThread() { return allocations; }

}  // namespace trajlib::testing
