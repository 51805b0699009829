// Demonstration recordings (recording.h) as CSV files: what `trajlib-dog demo` writes and
// `trajlib demo add` reads.
#pragma once

#include <istream>
#include <ostream>
#include <string_view>

#include "drivers/dog/recording.h"
#include "idl/status.h"

namespace trajlib::dog {

// The format, one row per control period (kRecordingPeriod), SI units:
//
//   # terrain: rocks1
//   # note: alice, gap crossing 2
//   t,x,y,z,qw,qx,qy,qz,FL_roll,FL_pitch,FL_knee,FR_roll,...,HR_knee,FL_contact,...,HR_contact
//   0,0.15,0,0.1456,1,0,0,0,0.1,1,-1.55,...,1,1,1,1
//
// t in s; x y z the trunk origin in m (world frame, z up); qw qx qy qz its orientation as a
// unit quaternion; the 12 joint angles in rad in leg order FL, FR, HL, HR (roll, pitch, knee
// each, model.h's convention); 4 contact flags 0 or 1 in leg order. The column names are
// recording_check.h's RecordingColumnName. Leading lines that start with '#' are comments;
// `# terrain: NAME` and `# note: TEXT` (each at most once) give Recording::terrain and ::note,
// other comments are ignored. Blank lines are ignored; fields may have spaces around them; CRLF
// line ends are accepted.
//
// Both functions keep no state: thread-safe for distinct streams.

/// Reads a recording. The whole file is refused, kInvalidArgument "SOURCE: line N: ...", naming
/// the line (counted from 1) and the field, on: no header, a header that is not the 24 column
/// names above (its first wrong column is named), a row with another number of fields, a field
/// that is not a number (or is NaN or infinite), a contact flag other than 0 or 1, a repeated
/// `# terrain:` or `# note:` line or one that is not UTF-8, no rows, and every refusal of
/// CheckRecordingRow (time not increasing or not one period after the row before, a
/// quaternion far from unit, a joint angle outside its limits). It does not check the feet
/// against a terrain: CheckOnTerrain does, given the terrain. kIo when the stream fails.
StatusOr<Recording> ReadRecordingCsv(std::istream& in, std::string_view source);

/// Writes `recording` in the format above: the comment lines for a non-empty terrain and note,
/// the header, and each number in its shortest form that reads back to the same double (so
/// ReadRecordingCsv gives back every number to the bit). kInvalidArgument when the terrain or
/// note holds a line break; the rows are written as they are (ReadRecordingCsv checks them).
/// kIo when the stream fails.
Status WriteRecordingCsv(const Recording& recording, std::ostream& out);

}  // namespace trajlib::dog
