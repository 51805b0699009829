// Reading and writing library files for `trajlib import` / `export`: protobuf and maze CSV.
#pragma once

#include <istream>
#include <string>

#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::cli {

/// Parses a hand-made maze CSV: a header `trajectory,x,y,dx,dy,fx,fy`, then one row per
/// state/action pair; consecutive rows with the same `trajectory` value form one trajectory.
/// Returns kInvalidArgument "line N: reason" for the first bad line (wrong field count, a field
/// that is not a finite number, a trajectory label that comes back after another one, no rows).
/// The library record of the result has only robot, dims and kind set.
StatusOr<records::LibraryFile> ParseMazeCsv(std::istream& in);

/// Reads a library file: a records.LibraryFile as `trajlib export` writes it, or a maze CSV
/// (chosen by a `.csv` extension or a first line starting with "trajectory,"). kNotFound for a
/// missing file, kInvalidArgument for a malformed one.
StatusOr<records::LibraryFile> ReadLibraryFile(const std::string& path);

/// Writes `file` as a records.LibraryFile (binary protobuf). kIo when it cannot be written.
Status WriteLibraryFile(const records::LibraryFile& file, const std::string& path);

}  // namespace trajlib::cli
