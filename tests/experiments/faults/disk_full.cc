// A full disk during an import (see disk_full.h).
#include "tests/experiments/faults/disk_full.h"

#include <sys/mount.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>

#include "clients/common/client.h"
#include "records.pb.h"
#include "tests/bench/uniform_maze.h"
#include "tests/experiments/faults/server_child.h"

namespace trajlib::faults {

using bench::UniformMazeLibrary;
namespace {

/// Unmounts the tmpfs when the run ends, however it ends.
struct Mount {
  std::string path;
  ~Mount() {
    if (!path.empty()) umount2(path.c_str(), MNT_DETACH);
  }
};

}  // namespace

StatusOr<DiskFullResult> RunDiskFull(const std::string& dir, uint32_t domain,
                                     const DiskFullOptions& options) {
  DiskFullResult result;
  const std::string disk = dir + "/disk";
  std::filesystem::create_directories(disk);
  Mount mount;
  if (options.limit == DiskLimit::kTmpfs) {
    result.limit = "tmpfs";
    const std::string data = "size=" + std::to_string(options.bytes);
    if (::mount("tmpfs", disk.c_str(), "tmpfs", 0, data.c_str()) != 0) {
      return Status::FailedPrecondition(std::string("cannot mount a tmpfs for the store (") +
                                        std::strerror(errno) +
                                        "); run as root, or use --limit fsize");
    }
    mount.path = disk;
  } else {
    result.limit = "fsize";
  }
  const uint64_t fsize = options.limit == DiskLimit::kFsize ? options.bytes : 0;
  ServerChild server(disk + "/store.db", domain, dir + "/server.log");
  TRAJLIB_RETURN_IF_ERROR(server.Start(std::chrono::seconds(20), fsize).status());
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> client,
                           server.Connect(std::chrono::seconds(60)));
  std::mt19937_64 rng(1);
  // A library that fits, then one half again as large as the disk (48 bytes a pair).
  TRAJLIB_RETURN_IF_ERROR(
      client->ImportLibrary(UniformMazeLibrary("keep", 10, 100, rng), false).status());
  const int pairs = 1000;
  const int trajectories = static_cast<int>(options.bytes * 3 / 2 / (48 * pairs)) + 1;
  const records::LibraryFile big = UniformMazeLibrary("big", trajectories, pairs, rng);
  result.import_bytes = big.ByteSizeLong();
  const Status imported = client->ImportLibrary(big, false).status();
  result.import_error = imported.ok() ? "" : imported.ToString();
  auto listed = client->ListLibraries();
  if (listed.ok()) {
    for (const auto& l : *listed) result.partial_library |= l.library().name() == "big";
  }
  const double state[4] = {0.1, 0.1, 0, 0};
  result.served_after = client->Query("keep", state).ok();
  const records::LibraryFile small = UniformMazeLibrary("small", 1, 50, rng);
  const Status added = client->AddTrajectories("keep", {small.trajectories(0)}).status();
  result.small_add_after = added.ok();
  result.small_add_error = added.ok() ? "" : added.ToString();
  client.reset();
  result.exit_code = server.Terminate();
  TRAJLIB_ASSIGN_OR_RETURN(const StoreCheck check, CheckStoreFile(server.store()));
  result.integrity_ok = check.integrity_ok;
  result.damaged = check.damaged;
  if (server.Start(std::chrono::seconds(20), fsize).ok()) {
    auto again = server.Connect(std::chrono::seconds(10));
    result.restarted_serves = again.ok() && (*again)->Query("keep", state).ok();
  }
  server.Terminate();
  return result;
}

}  // namespace trajlib::faults
