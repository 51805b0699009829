// libFuzzer's entry point for one fuzz target: TRAJLIB_FUZZ_ENTRY names its entry function
// (fuzz_entries.h; tests/fuzz/CMakeLists.txt sets it per fuzz-* program).
#include <cstddef>
#include <cstdint>

#include "tests/fuzz/fuzz_entries.h"

#ifndef TRAJLIB_FUZZ_ENTRY
#error "TRAJLIB_FUZZ_ENTRY must name an entry function of fuzz_entries.h"
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return trajlib::fuzz::TRAJLIB_FUZZ_ENTRY(data, size);
}
