// FuzzMazeCsv and FuzzMazeBoardJson: the maze's two text formats, each written back and read
// again when it parses.
#include <sstream>
#include <string>
#include <string_view>

#include "clients/cli/library_file.h"
#include "drivers/maze/layout.h"
#include "tests/fuzz/fuzz_entries.h"
#include "tests/fuzz/fuzz_require.h"

namespace trajlib::fuzz {

int FuzzMazeCsv(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  StatusOr<records::LibraryFile> file = cli::ParseMazeCsv(in, "fuzz.csv");
  if (!file.ok()) return 0;
  // What `trajlib export -o FILE.csv` writes of it reads back (ParseMazeCsv, WriteMazeCsv).
  std::ostringstream out;
  const Status written = cli::WriteMazeCsv(*file, out);
  if (!written.ok()) return 0;
  std::istringstream again(out.str());
  const StatusOr<records::LibraryFile> reread = cli::ParseMazeCsv(again, "fuzz.csv");
  Require(reread.ok(), "the written maze CSV does not parse again", reread.status());
  Require(reread->trajectories_size() == file->trajectories_size(),
          "the written maze CSV reads back another number of trajectories", Status::Ok());
  return 0;
}

int FuzzMazeBoardJson(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  StatusOr<maze::Layout> layout = maze::ParseLayout(text, "fuzz.json");
  if (!layout.ok()) return 0;
  const StatusOr<maze::Layout> again = maze::ParseLayout(maze::LayoutToJson(*layout), "again");
  Require(again.ok(), "LayoutToJson's output does not parse again", again.status());
  return 0;
}

}  // namespace trajlib::fuzz
