// `trajlib demo add FILE --terrain NAME --library LIB [--note TEXT] [--whole]`: a LittleDog
// demonstration recording (drivers/dog/recording_csv.h) sent to the server, which cuts it into
// steps and stores them in a behaviour library (thesis 4.3).
#pragma once

#include "clients/cli/command.h"

namespace trajlib::cli {

/// Adds `demo` with its subcommand `add` to `app`. Before connecting, the file is read and
/// checked (ReadRecordingCsv: a refusal names the line, "demo.csv: line 7: FL_knee ...") and
/// segmented as the server will (no touchdown at all is refused here too), and the note
/// checked (UTF-8, one line, at most 1024 bytes; default: the file's `# note:`). The recording
/// goes to the server as records.Recording named after the file's base name. Prints the steps
/// stored (their count, the touchdowns, the trajectory and segment ids, the library's version;
/// with --json {"library", "terrain", "file", "trajectory", "steps", "touchdowns", "segments":
/// [{"id", "trajectory", "step"}], "rows", "lead_in_rows", "tail_rows", "created", "version"}).
/// Errors: the file's, the note's, the server's (LibraryAddDemonstration: a recording off the
/// terrain, a terrain not in the store, a library of another kind or terrain).
Command DemoCommand(CLI::App& app);

}  // namespace trajlib::cli
