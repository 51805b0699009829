// FuzzDemoRecording: a LittleDog demonstration recording as `trajlib demo add` reads it, then
// the record it sends, as the server reads it back.
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/recording_csv.h"
#include "tests/fuzz/fuzz_entries.h"

namespace trajlib::fuzz {

int FuzzDemoRecording(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  StatusOr<dog::Recording> recording = dog::ReadRecordingCsv(in, "fuzz.csv");
  if (!recording.ok()) return 0;
  // A recording the client accepts is one the server accepts (the same checks on both sides).
  const StatusOr<dog::Recording> back =
      dog::RecordingFromRecord(dog::RecordingToRecord(*recording, "fuzz"));
  if (!back.ok()) {
    std::fprintf(stderr, "fuzz: a recording the CSV reader accepts is refused as a record: %s\n",
                 back.status().ToString().c_str());
    std::abort();
  }
  return 0;
}

}  // namespace trajlib::fuzz
