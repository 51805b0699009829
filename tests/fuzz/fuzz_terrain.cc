// FuzzTerrainPcd and FuzzTerrainPly: point cloud files as `trajlib terrain import` reads them
// (dog::ImportPointCloud: PCL's reader, then the rasteriser). PCL reads files only, so each
// input is written to one file of this process's own in a temporary directory (/dev/shm when
// there is one, so that it stays in memory) and read from there; the file is removed at exit.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "drivers/dog/io/point_cloud_io.h"
#include "tests/fuzz/fuzz_entries.h"

namespace trajlib::fuzz {
namespace {

// The file this process's inputs are written to, with `extension`.
std::string InputPath(const char* extension) {
  std::error_code ec;
  const std::filesystem::path dir = std::filesystem::is_directory("/dev/shm", ec)
                                        ? std::filesystem::path("/dev/shm")
                                        : std::filesystem::temp_directory_path();
  return (dir / ("trajlib-fuzz-" + std::to_string(::getpid()) + extension)).string();
}

// The input file, removed when the process exits.
struct InputFile {
  explicit InputFile(const char* extension) : path(InputPath(extension)) {}
  ~InputFile() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
  const std::string path;
};

int ImportFile(const uint8_t* data, size_t size, const char* extension) {
  static const InputFile file(extension);
  const std::string& path = file.path;
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) return 0;
  }
  // The import's defaults but for the grid: at most 2^12 nodes (64 × 64). The time of
  // an input is the grid's (hole filling visits every node), and no code path depends on the
  // grid being larger: at 2^20 nodes a few far-apart points made an input take milliseconds
  // (600 executions/s) and 10 M executions would take five hours. The refusal beyond the bound
  // is the same code path as the import's.
  dog::RasterOptions options;
  options.max_nodes = 1 << 12;
  (void)dog::ImportPointCloud(path, options);
  return 0;
}

}  // namespace

int FuzzTerrainPcd(const uint8_t* data, size_t size) { return ImportFile(data, size, ".pcd"); }
int FuzzTerrainPly(const uint8_t* data, size_t size) { return ImportFile(data, size, ".ply"); }

}  // namespace trajlib::fuzz
