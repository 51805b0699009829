// Reading and writing library files for `trajlib import` / `export`: protobuf and maze CSV.
#pragma once

#include <istream>
#include <ostream>
#include <string>
#include <string_view>

#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::cli {

/// Parses a hand-made maze CSV: a header `trajectory,x,y,dx,dy,fx,fy`, then one row per
/// state/action pair; consecutive rows with the same `trajectory` value form one trajectory,
/// whose label (at most 128 bytes) it keeps as Trajectory.label. Lines starting with '#' are
/// comments, except "# note: TEXT" lines right before a trajectory's first row: they are its
/// note (several lines one note, joined by line breaks; \n, \r, \t and \\ stand for a line
/// break, a carriage return, a tab and a backslash). Without one a trajectory's note is
/// "SOURCE, trajectory LABEL" ("csv trajectory LABEL" without a source).
/// Returns kInvalidArgument "line N: reason" for the first bad line (wrong field count, a field
/// that is not a finite number, a trajectory label that comes back after another one, a note
/// line inside a trajectory or after the last, a note over 1024 bytes, no rows).
/// The library record of the result has only robot, dims and kind set.
StatusOr<records::LibraryFile> ParseMazeCsv(std::istream& in, std::string_view source = {});

/// Reads a library file: a records.LibraryFile as `trajlib export` writes it, or a maze CSV
/// (chosen by a `.csv` extension or a first line starting with "trajectory,"; a UTF-8 byte order
/// mark is skipped). kNotFound for a missing file, kIo for one that cannot be read,
/// kInvalidArgument for a directory, an empty file, a malformed one, one without a library
/// record, and one cut short (it holds fewer trajectories than Library.file_trajectories says).
StatusOr<records::LibraryFile> ReadLibraryFile(const std::string& path);

/// Writes `file`: as a maze CSV when `path` ends in .csv (labels, notes, states and actions:
/// discounts, penalties, origins and the library's settings are not kept; kInvalidArgument for
/// a dog library), otherwise as a records.LibraryFile with Library.file_trajectories set. The file
/// is written beside `path` and renamed over it, so a failed write leaves an earlier file whole.
/// kIo when it cannot be written.
Status WriteLibraryFile(const records::LibraryFile& file, const std::string& path);

/// The maze CSV of a maze library, as ParseMazeCsv reads it back: each trajectory under its
/// label (or "t<id>" when it has none, when the label would not read back as itself or when
/// an earlier trajectory has it), its note as "# note:" lines before it, numbers that read
/// back exactly.
Status WriteMazeCsv(const records::LibraryFile& file, std::ostream& out);

/// One number of a CSV field or a --state list: optional spaces and '+', then a decimal or
/// exponent form ("0.5", "-1e-3"); not hex, not "inf" or "nan". kInvalidArgument "'x' is not a
/// number", "... is out of range" (beyond a double, or below its smallest), "... is not finite".
StatusOr<double> ParseNumber(std::string_view text);

/// Whether `s` is well-formed UTF-8 (protobuf string fields must be).
bool IsValidUtf8(std::string_view s);
/// `s` with every byte that is not part of a well-formed UTF-8 sequence replaced by '?', cut
/// to at most `max_bytes` at a character boundary.
std::string SanitizedUtf8(std::string_view s, size_t max_bytes);

}  // namespace trajlib::cli
