// The `trajlib` commands on libraries: ls, show, rm, import, add, export. Each prints what the
// server holds or what it changed (one JSON document with --json); errors as Command says.
#pragma once

#include "clients/cli/command.h"
#include "records.pb.h"

namespace trajlib::cli {

/// "maze", "dog" or "unknown".
const char* RobotName(records::Robot robot);

/// `trajlib ls`: the libraries (a NOT SERVED line under each that failed to load) and, without
/// JSON, the terrains.
Command ListCommand(CLI::App& app);

/// `trajlib show NAME [--trajectories]`: one library in detail; with --trajectories also every
/// stored trajectory (id, origin, pairs, creation time, note) and the count per origin, read
/// with the summary at one version. A behaviour library's demonstrated steps are listed always
/// (segment, recording and rows, seconds, the legs down at its start and the legs that move;
/// with --json "steps": [{"segment", "recording", "first_row", "end_row", "duration_s",
/// "stance", "moving"}], legs by name).
Command ShowCommand(CLI::App& app);

/// `trajlib rm NAME`: deletes a library.
Command RemoveCommand(CLI::App& app);

/// `trajlib import FILE --name NAME --robot maze|dog [--replace] [--maze LAYOUT]`: stores a
/// library file (protobuf or maze CSV, ReadLibraryFile) under NAME, with the layout of --maze
/// for a maze library and "imported from FILE" as its description when the file has none. The
/// file, its robot, the name (UTF-8) and the layout are checked before connecting.
Command ImportCommand(CLI::App& app);

/// `trajlib add NAME FILE [--origin O] [--note TEXT]`: sends the trajectories of FILE to a
/// library that exists, in one mutation. Before connecting: the file (ReadLibraryFile's errors),
/// the note (UTF-8, at most 1024 bytes) and the per-add bound (65,536 trajectories). Each gets
/// the origin and note (default: its own note, else "from FILE"); ids and creation times are
/// left to the store.
Command AddCommand(CLI::App& app);

/// `trajlib export NAME -o FILE`: writes a library to FILE (WriteLibraryFile: protobuf, or the
/// maze CSV for .csv).
Command ExportCommand(CLI::App& app);

}  // namespace trajlib::cli
