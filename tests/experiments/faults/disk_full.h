// A full disk during an import: the import is refused with a clear error, the store stays
// readable and the server serves on.
#pragma once

#include <cstdint>
#include <string>

#include "idl/status.h"

namespace trajlib::faults {

enum class DiskLimit {
  kTmpfs,  ///< the store on a tmpfs of `bytes` mounted for the run (needs root): ENOSPC
  kFsize,  ///< the server's RLIMIT_FSIZE at `bytes`: EFBIG, as SQLite meets a full disk
};

struct DiskFullOptions {
  DiskLimit limit = DiskLimit::kTmpfs;
  uint64_t bytes = 16ull << 20;
};

struct DiskFullResult {
  std::string limit;             ///< "tmpfs" or "fsize"
  uint64_t import_bytes = 0;     ///< the refused import's size on the wire
  std::string import_error;      ///< the refusal, as the client got it ("" if it was stored)
  bool partial_library = false;  ///< the refused library showed up, whole or in part
  bool served_after = false;     ///< a policy query on the library stored before answered
  bool small_add_after = false;  ///< a small add after the refusal was stored
  std::string small_add_error;
  bool integrity_ok = false;  ///< PRAGMA integrity_check after the server stopped
  uint64_t damaged = 0;
  bool restarted_serves = false;  ///< a new server on the same store answers from it
  int exit_code = -1;             ///< the server's at SIGTERM
};

/// Runs the case in `dir` (the store under dir/disk) on DDS domain `domain`.
StatusOr<DiskFullResult> RunDiskFull(const std::string& dir, uint32_t domain,
                                     const DiskFullOptions& options);

}  // namespace trajlib::faults
