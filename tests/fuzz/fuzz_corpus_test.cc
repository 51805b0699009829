// Every seed corpus file (corpus/<target>/) and every fixed crash (crashes-fixed/<target>/)
// through its fuzz target's entry function, without libFuzzer, in the normal build: the corpora
// stay inputs the entries take, and a crash once fixed stays fixed (a crash fails the test
// program; the entry functions themselves return 0 whatever the input).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_entries.h"

namespace trajlib::fuzz {
namespace {

namespace fs = std::filesystem;

struct Target {
  const char* name;  // fuzz-NAME, corpus/NAME
  int (*entry)(const uint8_t*, size_t);
};

const Target kTargets[] = {
    {"records", FuzzRecords},
    {"maze-csv", FuzzMazeCsv},
    {"maze-board-json", FuzzMazeBoardJson},
    {"terrain-pcd", FuzzTerrainPcd},
    {"terrain-ply", FuzzTerrainPly},
    {"demo-recording", FuzzDemoRecording},
    {"json-files", FuzzJsonFiles},
    {"handlers", FuzzHandlers},
};

// The files of folder `sub` of tests/fuzz for `target`, sorted (none when it does not exist).
std::vector<fs::path> Inputs(const std::string& sub, const std::string& target) {
  const fs::path dir = fs::path(TRAJLIB_SOURCE_DIR) / "tests/fuzz" / sub / target;
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

size_t RunAll(const Target& t, const std::string& sub) {
  size_t n = 0;
  for (const fs::path& p : Inputs(sub, t.name)) {
    SCOPED_TRACE(p.string());
    const std::string bytes = Slurp(p);
    EXPECT_EQ(t.entry(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()), 0);
    ++n;
  }
  return n;
}

TEST(FuzzCorpusTest, EverySeedCorpusFileRunsThroughItsEntry) {
  for (const Target& t : kTargets) {
    SCOPED_TRACE(t.name);
    EXPECT_GT(RunAll(t, "corpus"), 0u) << "no seed corpus for fuzz-" << t.name;
  }
}

TEST(FuzzCorpusTest, EveryFixedCrashStaysFixed) {
  for (const Target& t : kTargets) {
    SCOPED_TRACE(t.name);
    RunAll(t, "crashes-fixed");
  }
}

}  // namespace
}  // namespace trajlib::fuzz
